#include "calibration/stored_calibration.h"

#include <cmath>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

std::vector<int> ParseIds(const std::string& text, const std::string& where) {
  std::vector<int> ids;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty()) continue;
    try {
      ids.push_back(std::stoi(item));
    } catch (const std::exception&) {
      throw Error(where + ": '" + item + "' is not a marker id");
    }
  }
  return ids;
}

}  // namespace

CornerResidualRecord CornerRecord(const CornerResidual& c) {
  CornerResidualRecord r;
  r.marker_id = c.marker_id;
  r.corner = c.corner;
  r.image_x_px = c.image_x_px;
  r.image_y_px = c.image_y_px;
  r.sheet_x_mm = c.sheet_x_mm;
  r.sheet_y_mm = c.sheet_y_mm;
  r.residual_px = c.residual_px;
  r.inlier = c.inlier;
  r.residual_x_px = c.residual_x_px;
  r.residual_y_px = c.residual_y_px;
  r.residual_before_distortion_px = c.residual_before_distortion_px;
  return r;
}

StoredCorner StoredCornerFromRecord(const CornerResidualRecord& r) {
  StoredCorner c;
  c.corner.marker_id = r.marker_id;
  c.corner.corner = r.corner;
  c.corner.image_x_px = r.image_x_px;
  c.corner.image_y_px = r.image_y_px;
  c.corner.sheet_x_mm = r.sheet_x_mm;
  c.corner.sheet_y_mm = r.sheet_y_mm;
  c.corner.residual_px = r.residual_px;
  c.corner.inlier = r.inlier;
  c.residual_x_px = r.residual_x_px;
  c.residual_y_px = r.residual_y_px;
  c.residual_before_distortion_px = r.residual_before_distortion_px;
  return c;
}

bool StoredSheetCalibration::HasLensModel() const { return std::isfinite(rms_before_distortion_px); }

std::optional<StoredSheetCalibration> ReadSheetCalibration(const h5::Group& root, int sheet) {
  const std::string path = "/calibration/sheets/" + std::to_string(sheet);
  if (!root.IsGroup(path)) return std::nullopt;
  const h5::Group group = root.OpenGroup(path);
  if (!group.HasAttribute("rms_px") || !root.IsDataset(path + "/sheet_from_image")) return std::nullopt;
  StoredSheetCalibration s;
  s.sheet = sheet;
  s.photo = group.HasAttribute("photo") ? static_cast<int>(group.GetIntAttribute("photo")) : -1;
  s.rms_px = group.GetDoubleAttribute("rms_px");
  if (group.HasAttribute("rms_before_distortion_px")) {
    s.rms_before_distortion_px = group.GetDoubleAttribute("rms_before_distortion_px");
  }
  if (group.HasAttribute("markers_found")) {
    s.markers_found = ParseIds(group.GetStringAttribute("markers_found"), group.Where() + "@markers_found");
  }
  if (group.HasAttribute("calibrated_utc")) s.calibrated_utc = group.GetStringAttribute("calibrated_utc");
  const h5::Dataset h = root.OpenDataset(path + "/sheet_from_image");
  const std::vector<double> values = h.Read<double>();
  if (values.size() != 9) throw Error(h.Where() + ": expected a 3x3 homography");
  std::copy(values.begin(), values.end(), s.sheet_from_image.begin());
  if (root.IsDataset(path + "/corner_residuals")) {
    for (const CornerResidualRecord& r : CornerResidualTable().Read(root.OpenDataset(path + "/corner_residuals"))) {
      s.corners.push_back(StoredCornerFromRecord(r));
    }
  }
  s.has_top_view = root.IsDataset(path + "/top_view");
  return s;
}

std::vector<StrokeFiguresRecord> ReadStoredStrokeFigures(const h5::Group& root, std::size_t n) {
  const std::string path = "/footprints/auto/strokes";
  if (!root.IsDataset(path)) {
    std::vector<StrokeFiguresRecord> none(n);
    for (std::size_t i = 0; i < n; ++i) none[i].stroke = static_cast<std::int32_t>(i);
    return none;
  }
  const h5::Dataset dataset = root.OpenDataset(path);
  std::vector<StrokeFiguresRecord> figures = StrokeFiguresTable().Read(dataset);
  if (figures.size() != n) {
    throw Error(dataset.Where() + ": " + std::to_string(figures.size()) + " rows for a plan of " +
                std::to_string(n) + " strokes");
  }
  return figures;
}

}  // namespace brushlab
