#include "calibration/registration_storage.h"

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "datasets/calibration_records.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr const char* kTransform = "sheet_from_robot";
constexpr const char* kResiduals = "mark_residuals";

// The transform's figures, as attributes of the dataset: name, member, unit.
struct Figure {
  const char* name;
  double SheetRegistration::*member;
};
constexpr Figure kFigures[] = {
    {"tx_mm", &SheetRegistration::tx_mm},
    {"ty_mm", &SheetRegistration::ty_mm},
    {"angle_deg", &SheetRegistration::angle_deg},
    {"scale_x", &SheetRegistration::scale_x},
    {"scale_y", &SheetRegistration::scale_y},
    {"sigma_tx_mm", &SheetRegistration::sigma_tx_mm},
    {"sigma_ty_mm", &SheetRegistration::sigma_ty_mm},
    {"sigma_angle_deg", &SheetRegistration::sigma_angle_deg},
    {"sigma_scale_x", &SheetRegistration::sigma_scale_x},
    {"sigma_scale_y", &SheetRegistration::sigma_scale_y},
    {"centre_x_mm", &SheetRegistration::centre_x_mm},
    {"centre_y_mm", &SheetRegistration::centre_y_mm},
    {"mark_offset_mm", &SheetRegistration::mark_offset_mm},
    {"sigma_mark_offset_mm", &SheetRegistration::sigma_mark_offset_mm},
    {"rms_mm", &SheetRegistration::rms_mm},
};
// Figures added with the robot's scatter: a sheet calibrated before them
// reads NaN.
constexpr Figure kScatterFigures[] = {
    {"expected_rms_mm", &SheetRegistration::expected_rms_mm},
    {"robot_scatter_mm", &SheetRegistration::robot_scatter_mm},
    {"marks_scatter_mm", &SheetRegistration::marks_scatter_mm},
    {"measurement_scatter_mm", &SheetRegistration::measurement_scatter_mm},
    {"path_error_mm", &SheetRegistration::path_error_mm},
    {"centre_line_error_mm", &SheetRegistration::centre_line_error_mm},
    {"along_scatter_mm", &SheetRegistration::along_scatter_mm},
};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

void WriteSheetRegistration(const h5::Group& group, const SheetRegistration& r) {
  if (group.Exists(kTransform)) group.Remove(kTransform);
  if (group.Exists(kResiduals)) group.Remove(kResiduals);
  const std::array<double, 9> m = r.Matrix();
  const h5::Dataset transform =
      group.Write<double>(kTransform, {3, 3}, std::vector<double>(m.begin(), m.end()), "mm");
  transform.SetAttribute("status", RegistrationStatusToString(r.status));
  transform.SetAttribute("reason", r.reason);
  for (const Figure& f : kFigures) transform.SetAttribute(f.name, r.*f.member);
  for (const Figure& f : kScatterFigures) transform.SetAttribute(f.name, r.*f.member);
  transform.SetAttribute("robot_scatter_source", r.robot_scatter_source);
  transform.SetAttribute("along_origin", std::string(r.along_from_reference ? "reference_line" : "registered"));
  transform.SetAttribute("marks_planned", static_cast<std::int64_t>(r.marks_planned));
  transform.SetAttribute("marks_found", static_cast<std::int64_t>(r.marks_found));
  transform.SetAttribute("marks_used", static_cast<std::int64_t>(r.marks_used));
  if (!r.marks.empty()) {
    MarkResidualTable().Write(group, kResiduals, std::vector<MarkResidualRecord>(r.marks.begin(), r.marks.end()));
  }
}

std::optional<SheetRegistration> ReadSheetRegistration(const h5::Group& group) {
  if (!group.IsDataset(kTransform)) return std::nullopt;
  const h5::Dataset transform = group.OpenDataset(kTransform);
  SheetRegistration r;
  try {
    r.status = StringToRegistrationStatus(transform.GetStringAttribute("status"));
  } catch (const Error& e) {
    throw Error(transform.Where() + ": " + e.what());
  }
  r.reason = transform.GetStringAttribute("reason");
  for (const Figure& f : kFigures) r.*f.member = transform.GetDoubleAttribute(f.name);
  for (const Figure& f : kScatterFigures) {
    r.*f.member = transform.HasAttribute(f.name) ? transform.GetDoubleAttribute(f.name) : kNaN;
  }
  if (transform.HasAttribute("along_origin")) {
    r.along_from_reference = transform.GetStringAttribute("along_origin") == "reference_line";
  }
  if (transform.HasAttribute("robot_scatter_source")) {
    r.robot_scatter_source = transform.GetStringAttribute("robot_scatter_source");
  }
  r.marks_planned = static_cast<int>(transform.GetIntAttribute("marks_planned"));
  r.marks_found = static_cast<int>(transform.GetIntAttribute("marks_found"));
  r.marks_used = static_cast<int>(transform.GetIntAttribute("marks_used"));
  if (group.IsDataset(kResiduals)) {
    for (MarkResidualRecord& stored : MarkResidualTable().Read(group.OpenDataset(kResiduals))) {
      MarkMeasurement m;
      static_cast<MarkResidualRecord&>(m) = std::move(stored);
      r.marks.push_back(std::move(m));
    }
  }
  return r;
}

}  // namespace brushlab
