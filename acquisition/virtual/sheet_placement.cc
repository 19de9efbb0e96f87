#include "acquisition/virtual/sheet_placement.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;
// A sheet laid by hand is turned by a degree or two; more is another
// setup (the plan would lay the sheet so).
constexpr double kMaxTurnDeg = 10.0;

}  // namespace

std::string SheetPlacement::ToString() const {
  std::ostringstream out;
  out << dx_mm << "," << dy_mm << "," << turn_deg;
  return out.str();
}

void SheetPlacement::Check() const {
  if (!std::isfinite(dx_mm) || !std::isfinite(dy_mm) || !std::isfinite(turn_deg)) {
    throw Error("sheet placement " + ToString() + ": dx, dy and the turn must be finite");
  }
  if (std::abs(turn_deg) > kMaxTurnDeg) {
    throw Error("sheet placement " + ToString() + ": the turn must be in [-10, 10] deg");
  }
}

SheetPlacement ParseSheetPlacement(const std::string& text) {
  const std::string what = "sheet placement '" + text + "'";
  std::istringstream in(text);
  double values[3];
  for (int k = 0; k < 3; ++k) {
    std::string field;
    if (!std::getline(in, field, ',')) {
      throw Error(what + ": expected DX,DY,DEG (mm, mm, deg), e.g. 1.2,-0.8,0.4");
    }
    std::size_t used = 0;
    try {
      values[k] = std::stod(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || field.find_first_not_of(" ", used) != std::string::npos) {
      throw Error(what + ": '" + field + "' is not a number (expected DX,DY,DEG)");
    }
  }
  std::string rest;
  if (std::getline(in, rest)) throw Error(what + ": expected three numbers DX,DY,DEG");
  const SheetPlacement placement{values[0], values[1], values[2]};
  placement.Check();
  return placement;
}

SheetPlacement PlacementOfSheet(const std::vector<SheetPlacement>& placements, int sheet) {
  if (placements.empty()) return {};
  if (placements.size() == 1) return placements.front();
  if (sheet < 0 || static_cast<std::size_t>(sheet) >= placements.size()) {
    throw Error("sheet placement: sheet " + std::to_string(sheet) + " has none (" +
                std::to_string(placements.size()) +
                " were given: give one for every sheet, or one for all)");
  }
  return placements[static_cast<std::size_t>(sheet)];
}

void CheckPlacementsForSheets(const std::vector<SheetPlacement>& placements, int num_sheets) {
  if (placements.size() <= 1 || placements.size() == static_cast<std::size_t>(num_sheets)) return;
  throw Error("sheet placement given " + std::to_string(placements.size()) + " times for " +
              std::to_string(num_sheets) + " sheets: give it once for every sheet, or once for all");
}

std::vector<SheetPlacement> ParseSheetPlacements(const std::vector<std::string>& texts, int num_sheets) {
  std::vector<SheetPlacement> placements;
  for (const std::string& text : texts) placements.push_back(ParseSheetPlacement(text));
  CheckPlacementsForSheets(placements, num_sheets);
  return placements;
}

void Rigid2::Apply(double x, double y, double* out_x, double* out_y) const {
  const double c = std::cos(angle_deg * kRad), s = std::sin(angle_deg * kRad);
  *out_x = c * x - s * y + tx_mm;
  *out_y = s * x + c * y + ty_mm;
}

Rigid2 Rigid2::Inverse() const {
  // p = R^T (q - t).
  const double c = std::cos(angle_deg * kRad), s = std::sin(angle_deg * kRad);
  return Rigid2{-angle_deg, -(c * tx_mm + s * ty_mm), -(-s * tx_mm + c * ty_mm)};
}

Rigid2 SheetFromRobot(const SheetPlacement& placement, double width_mm, double height_mm) {
  if (placement.IsExact()) return {};
  // robot_from_sheet: q = R p + (c + d - R c).
  const double cx = 0.5 * width_mm, cy = 0.5 * height_mm;
  Rigid2 robot_from_sheet{placement.turn_deg, 0.0, 0.0};
  double rx = 0.0, ry = 0.0;
  robot_from_sheet.Apply(cx, cy, &rx, &ry);
  robot_from_sheet.tx_mm = cx + placement.dx_mm - rx;
  robot_from_sheet.ty_mm = cy + placement.dy_mm - ry;
  return robot_from_sheet.Inverse();
}

void PlaceTracesOnSheet(const Rigid2& sheet_from_robot, std::vector<InkTrace>* traces) {
  if (sheet_from_robot.angle_deg == 0.0 && sheet_from_robot.tx_mm == 0.0 &&
      sheet_from_robot.ty_mm == 0.0) {
    return;
  }
  for (InkTrace& trace : *traces) {
    for (ContactSample& s : trace.samples) {
      sheet_from_robot.Apply(s.x_mm, s.y_mm, &s.x_mm, &s.y_mm);
      s.heading_deg = sheet_from_robot.ApplyToHeading(s.heading_deg);
    }
  }
}

}  // namespace brushlab
