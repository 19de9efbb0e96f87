#pragma once

// Where a sheet really lies on the robot's bed: laid by hand, it is a little
// off and turned from where the plan puts it. The robot draws where its
// machine frame says; the paper, with its printed markers, lies displaced,
// so a photo shows the strokes displaced and turned against the markers.
//
// Frames. The robot frame is the sheet frame as the robot believes it: the
// machine frame less the plan's sheet origin (what the program's
// coordinates mean on the sheet). The sheet frame is the paper's own
// (docs/design.md). A placement (dx, dy, turn) says that the sheet's centre
// lies (dx, dy) mm from where the plan puts it and that the sheet is turned
// by `turn` degrees counter-clockwise, seen from above, about that centre:
//   p_in_robot = c + (dx, dy) + R(turn) (p_in_sheet - c),  c = sheet centre.
// sheet_from_robot is its inverse, a rigid transform of the plane.

#include <string>
#include <vector>

#include "acquisition/virtual/sheet_renderer.h"

namespace brushlab {

struct SheetPlacement {
  // The sheet centre's offset from the plan's, robot frame, mm.
  double dx_mm = 0.0;
  double dy_mm = 0.0;
  // The sheet's turn, counter-clockwise seen from above, deg, in [-10, 10].
  double turn_deg = 0.0;

  // Exactly where the plan puts it (the robot frame is the sheet frame).
  bool IsExact() const { return dx_mm == 0.0 && dy_mm == 0.0 && turn_deg == 0.0; }
  // "1.2,-0.8,0.4"
  std::string ToString() const;
  // Throws brushlab::Error naming the field that is not finite or the turn
  // out of range.
  void Check() const;
};

// "DX,DY,DEG" (mm, mm, deg). Throws brushlab::Error quoting the text for
// anything else.
SheetPlacement ParseSheetPlacement(const std::string& text);

// The placement of sheet `sheet` among `placements`: none = every sheet
// exact, one = every sheet the same, else one per sheet. Throws
// brushlab::Error when the list has neither one entry nor one for `sheet`.
SheetPlacement PlacementOfSheet(const std::vector<SheetPlacement>& placements, int sheet);

// Throws brushlab::Error unless `placements` has none, one, or one per
// sheet of `num_sheets`.
void CheckPlacementsForSheets(const std::vector<SheetPlacement>& placements, int num_sheets);

// The placements given as "DX,DY,DEG" texts (ParseSheetPlacement), checked
// against `num_sheets` (CheckPlacementsForSheets).
std::vector<SheetPlacement> ParseSheetPlacements(const std::vector<std::string>& texts, int num_sheets);

// A rigid transform of the plane: p_in_target = R(angle) p_in_source + t.
struct Rigid2 {
  double angle_deg = 0.0;
  double tx_mm = 0.0;
  double ty_mm = 0.0;

  void Apply(double x, double y, double* out_x, double* out_y) const;
  // Turns a direction (0 = +x, counter-clockwise, deg) from source to target.
  double ApplyToHeading(double heading_deg) const { return heading_deg + angle_deg; }
  Rigid2 Inverse() const;
};

// sheet_from_robot of a sheet of width_mm x height_mm laid with `placement`.
Rigid2 SheetFromRobot(const SheetPlacement& placement, double width_mm, double height_mm);

// Moves traces drawn in the robot frame onto the sheet: every sample's
// position and heading through sheet_from_robot. An identity leaves them bit
// for bit.
void PlaceTracesOnSheet(const Rigid2& sheet_from_robot, std::vector<InkTrace>* traces);

}  // namespace brushlab
