#pragma once

// The stroke motion primitive, inking, and the robot program of a session as
// 5-DOF waypoints and as RS-274 G-code (grblHAL, LinuxCNC).
//
// Poses are in the machine frame of kinematics.h: X Y Z of the tool point
// (sheet frame + sheet origin, paper at z = 0), A roll about +x, B pitch
// about +y, C the axial servo, degrees. All numbers come from the plan's
// LayoutOptions (grid_plan.h), stored in /plan/layout.
//
// One test stroke (paper section III.B, Fig. 3), direction of travel φ,
// inclination θ, pressure d, length ℓ, dwell point D (the plan's x_mm, y_mm),
// start S = D - ℓ·(cos φ, sin φ), travel height Zt = L + safe_height_mm:
//   1. G0 above S at Zt with A/B already those of (θ, φ): the brush turns
//      only while lifted, never near the paper;
//   2. G0 down to the tip safe_height_mm above the paper;
//   3. G1 (plunge feed) down at the stroke's inclination until the tip just
//      touches: insertion 0, z = ToolPointZ(0, θ, L), at S;
//   4. G1 (draw feed) along φ while pressing down: the insertion rises
//      linearly from 0 to d over the first pressure_ramp_fraction of the
//      stroke (default 1/3), so the hairs are dragged straight before they
//      are loaded (the paper: a brush pressed vertically bends irregularly);
//   5. G1 on at full pressure to D (the rest of the stroke, so the footprint
//      reaches its steady shape before the dwell);
//   6. G4 dwell_s: the ink condenses and the footprint shows darker;
//   7. G1 straight up until the tip is safe_height_mm above the paper, G0 up
//      to Zt;
//   8. the reference line, beside the stroke, perpendicular to it, to the
//      right of travel, at the dwell point: from reference_offset_mm to
//      reference_offset_mm + reference_length_mm along +u, drawn with the
//      brush vertical (A = B = 0) so that its tip marks the line right below
//      the tool point (an inclined tip would trail L·sin θ behind, onto the
//      stroke), pressed to reference_pressure_mm over the same ramp
//      fraction, then lifted to Zt;
//   9. G4 P0.01, the stroke's completion marker: a G4 makes the controller
//      finish every motion before it, so its `ok` means the stroke, its
//      dwell and its reference line are drawn and the brush is up.
//
// Inking (before the first stroke of every sheet and then every
// reink_every_strokes strokes of that sheet, vertical brush): over the ink
// well, dip the tip ink_dip_depth_mm below the ink's surface for ink_dip_s,
// lift, over the blotting pad, press the tip blot_pressure_mm into it, turn
// C by hair_turn_deg and back (straightens the hairs), lift.
//
// Sheets are drawn one at a time at the same place on the bed: after the
// last stroke of a sheet the brush parks (lifted, off the sheet) and the
// program pauses with M0; the operator puts the next sheet on and presses
// cycle start (`~` on grblHAL, resume on LinuxCNC).
//
// Every waypoint lies inside the workspace, and since it is a box every
// straight move between two of them does too; the brush tip touches down on
// the sheet. Otherwise MakeRobotProgram throws brushlab::Error naming the
// stroke (or inking) and the waypoint.

#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "datasets/session.h"

namespace brushlab {

// A pose of the robot in the machine frame: mm and degrees.
struct Pose5 {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double z_mm = 0.0;
  double a_deg = 0.0;  // roll about +x
  double b_deg = 0.0;  // pitch about +y
  double c_deg = 0.0;  // axial servo
};

struct Waypoint {
  enum class Kind {
    kTravel,  // G0: rapid, lifted; feed_mm_per_min is 0 (the controller's rapid rate)
    kFeed,    // G1 at feed_mm_per_min
    kDwell,   // G4 for dwell_s; the pose does not change
  };
  // Where the move ends (or where the robot dwells).
  Pose5 pose;
  Kind kind = Kind::kTravel;
  // Speed of the tool point, mm/min; deg/min for a move that only turns.
  double feed_mm_per_min = 0.0;
  double dwell_s = 0.0;
  // The stroke the waypoint draws, -1 for none (start, inking, parking).
  int stroke = -1;
  // What the waypoint does, e.g. "touch: insertion 0".
  std::string comment;
};

// "travel", "feed", "dwell" and back; throws brushlab::Error for others.
std::string WaypointKindToString(Waypoint::Kind kind);
Waypoint::Kind StringToWaypointKind(const std::string& text);

// The completion marker that ends every stroke's block, s.
inline constexpr double kStrokeEndDwellS = 0.01;

// The tool point's height for travelling: the tip of a vertical brush is
// safe_height_mm above z = 0, and of an inclined one higher.
double TravelZ(const LayoutOptions& layout);

// The waypoints of one stroke, steps 1-9 above, from lifted (anywhere at
// TravelZ) to lifted, the last one the completion marker. `stroke` is in the
// sheet frame; `sheet` is its sheet's plan. Throws brushlab::Error naming the
// stroke if a waypoint leaves the workspace or the tip lands off the sheet.
std::vector<Waypoint> StrokeWaypoints(const PlannedStroke& stroke, const SheetPlan& sheet,
                                      const LayoutOptions& layout);

// Ink, blot and straighten the hairs, from lifted to lifted (over the pad).
std::vector<Waypoint> InkingWaypoints(const LayoutOptions& layout);

// A run of waypoints with one purpose, in program order.
struct ProgramBlock {
  enum class Kind {
    kInking,       // before `stroke`
    kStroke,       // draws `stroke`
    kSheetChange,  // park, then M0: the operator puts sheet `sheet` on
    kEnd,          // park, then M2
  };
  Kind kind = Kind::kStroke;
  int stroke = -1;
  int sheet = -1;
  // A one-line title, written as a comment before the block's moves.
  std::string title;
  // The block's waypoints: [first_waypoint, end_waypoint).
  int first_waypoint = 0;
  int end_waypoint = 0;
};

struct RobotProgram {
  std::vector<Waypoint> waypoints;
  std::vector<ProgramBlock> blocks;
  // The height every block starts and ends at (TravelZ); the program's first
  // line lifts the brush to it before any other move.
  double travel_z_mm = 0.0;
  // Copied from the layout, for the header.
  double brush_length_mm = 0.0;
  double sheet_origin_x_mm = 0.0;
  double sheet_origin_y_mm = 0.0;
  int num_strokes = 0;
  int num_sheets = 0;
  // A free line for the header (e.g. the session's id), may be empty.
  std::string description;

  int NumInkings() const;
  // Time of the feed moves and dwells, s; rapid travel is not counted (it
  // depends on the controller's rapid rates).
  double FeedAndDwellTimeS() const;
  // "150 strokes on 3 sheets, 17 inkings, 2 sheet changes, 2411 waypoints; ..."
  std::string BriefReport() const;
};

// The whole session: sheet by sheet, strokes in stroke order, with inking
// and the sheet changes. Throws brushlab::Error for a plan whose layout is
// invalid, a stroke on a sheet the plan does not have, or a move outside the
// workspace (naming the stroke).
RobotProgram MakeRobotProgram(const Plan& plan);

// One line of the G-code program.
struct ProgramLine {
  std::string text;
  // The stroke the line belongs to, -1 for none (header, inking, parking).
  int stroke = -1;
  // The line's `ok` means `stroke` is completed (its G4 P0.01 marker).
  bool ends_stroke = false;
  // The waypoint the line moves to or dwells at, -1 for none (comments,
  // modal codes, the initial lift, M0, M2).
  int waypoint = -1;
  // An M0 at which the operator puts sheet `pause_for_sheet` on; -1 otherwise.
  int pause_for_sheet = -1;
};

// The program as G-code lines: a header of comments documenting the axes,
// units, feed and dwell conventions; G21 G90 G94; a lift to the travel
// height; then every block, each opened by a comment naming it (a stroke's:
// "(stroke 12: inclination 10 deg, pressure 3 mm, sheet 0)"), every move
// with all six axes and every G1 with its F, so that any line can be sent
// on its own; numbers to 4 decimals. A feed move that both translates and
// turns the brush (none in the grid) is written in inverse time (G93, F =
// 1/minutes for the tool point at feed_mm_per_min), then G94 is restored.
std::vector<ProgramLine> ToProgramLines(const RobotProgram& program);
// The lines joined, each ended by "\n".
std::string ToGcode(const RobotProgram& program);
// The lines as a run records and streams them (acquisition_run.h): text,
// stroke, whether the line's ok completes the stroke.
std::vector<ProgramLineRecord> ToProgramRecords(const RobotProgram& program);

// The waypoints as CSV, header
// index,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,feed_mm_per_min,dwell_s,stroke,comment
// (comment quoted as RFC 4180 when needed), and as a JSON document
// {"schema": "brushlab.waypoints", "schema_version": 1, ..., "waypoints": [...]}.
std::string WaypointsToCsv(const RobotProgram& program);
std::string WaypointsToJson(const RobotProgram& program);

}  // namespace brushlab
