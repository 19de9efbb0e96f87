#include "acquisition/motion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "acquisition/grid_plan.h"
#include "acquisition/kinematics.h"
#include "datasets/error.h"
#include "tests/rs274.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

constexpr double kEps = 1e-9;

struct V3 {
  double x, y, z;
};

// The brush axis a stroke needs, written out from the lean alone: θ from
// the vertical towards the direction of travel φ (docs/design.md, kinematics.h).
V3 ExpectedAxis(double theta_deg, double phi_deg) {
  const double t = theta_deg * std::numbers::pi / 180, p = phi_deg * std::numbers::pi / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

V3 AxisOf(const Pose5& p) {
  const Axis3 a = BrushAxis({p.a_deg, p.b_deg});
  return {a.x, a.y, a.z};
}

// Height of the undeformed tip: brush_length below the tool point along the axis.
double TipZ(const Pose5& p, double brush_length) { return p.z_mm - brush_length * AxisOf(p).z; }

Plan DefaultPlan() { return MakeGridPlan(GridOptions(), LayoutOptions()); }

// The waypoints of stroke s, in order.
std::vector<Waypoint> WaypointsOf(const RobotProgram& program, int s) {
  std::vector<Waypoint> out;
  for (const Waypoint& w : program.waypoints) {
    if (w.stroke == s) out.push_back(w);
  }
  return out;
}

// Stroke-local coordinates of a machine-frame point, from first principles:
// v along the direction of travel, u = v x z_up (to the right seen from above).
struct Uv {
  double u, v;
};
Uv ToUv(const PlannedStroke& s, const LayoutOptions& layout, double x, double y) {
  const double dx = std::cos(s.direction_deg * std::numbers::pi / 180);
  const double dy = std::sin(s.direction_deg * std::numbers::pi / 180);
  const double px = x - (s.x_mm + layout.sheet_origin_x_mm);
  const double py = y - (s.y_mm + layout.sheet_origin_y_mm);
  // (dx, dy, 0) x (0, 0, 1) = (dy, -dx, 0).
  return {px * dy - py * dx, px * dx + py * dy};
}

// ---------------------------------------------------------------------------
// The stroke primitive, checked stroke by stroke on the default grid.

class DefaultGrid : public ::testing::Test {
 protected:
  void SetUp() override {
    // With the registration marks, drawn like every other stroke.
    layout_.registration_marks = 1;
    plan_ = MakeGridPlan(GridOptions(), layout_);
    program_ = MakeRobotProgram(plan_);
  }
  Plan plan_;
  LayoutOptions layout_;
  RobotProgram program_;
};

TEST_F(DefaultGrid, EveryStrokeIsDrawnOnceInSheetAndStrokeOrder) {
  // The grid's 150 and the registration marks (numbered after the grid).
  EXPECT_EQ(program_.num_strokes, static_cast<int>(plan_.strokes.size()));
  EXPECT_GT(plan_.strokes.size(), 150u);
  EXPECT_EQ(program_.num_sheets, static_cast<int>(plan_.sheets.size()));
  std::vector<int> order;
  for (const ProgramBlock& b : program_.blocks) {
    if (b.kind == ProgramBlock::Kind::kStroke) order.push_back(b.stroke);
  }
  ASSERT_EQ(order.size(), plan_.strokes.size());
  std::vector<int> expected(plan_.strokes.size());
  for (std::size_t i = 0; i < expected.size(); ++i) expected[i] = static_cast<int>(i);
  std::stable_sort(expected.begin(), expected.end(),
                   [&](int a, int b) { return plan_.strokes[a].sheet < plan_.strokes[b].sheet; });
  EXPECT_EQ(order, expected);
}

TEST_F(DefaultGrid, BrushAxisOfEveryStrokeLeansAsPlanned) {
  for (const PlannedStroke& s : plan_.strokes) {
    const V3 want = ExpectedAxis(s.inclination_deg, s.direction_deg);
    int on_line = 0;
    for (const Waypoint& w : WaypointsOf(program_, s.stroke)) {
      const Uv uv = ToUv(s, layout_, w.pose.x_mm, w.pose.y_mm);
      const V3 axis = AxisOf(w.pose);
      if (std::abs(uv.u) < kEps) {
        // On the stroke's centre line (above it, touching, pressing, dwelling).
        ++on_line;
        EXPECT_NEAR(axis.x, want.x, 1e-12) << "stroke " << s.stroke << ": " << w.comment;
        EXPECT_NEAR(axis.y, want.y, 1e-12) << "stroke " << s.stroke << ": " << w.comment;
        EXPECT_NEAR(axis.z, want.z, 1e-12) << "stroke " << s.stroke << ": " << w.comment;
      } else {
        // The reference line is drawn with the brush vertical.
        EXPECT_NEAR(axis.z, 1.0, 1e-12) << "stroke " << s.stroke << ": " << w.comment;
      }
      EXPECT_EQ(w.pose.c_deg, 0.0);
    }
    EXPECT_GE(on_line, 7) << "stroke " << s.stroke;
  }
}

TEST_F(DefaultGrid, TipTouchesAtTheStartWithInsertionZeroAfterALiftedApproach) {
  const double length = layout_.brush_length_mm;
  for (const PlannedStroke& s : plan_.strokes) {
    const std::vector<Waypoint> ws = WaypointsOf(program_, s.stroke);
    // The first waypoint whose tip reaches the paper.
    std::size_t touch = 0;
    while (touch < ws.size() && TipZ(ws[touch].pose, length) > kEps) ++touch;
    ASSERT_LT(touch, ws.size()) << "stroke " << s.stroke << " never touches";
    const Waypoint& w = ws[touch];
    EXPECT_NEAR(TipZ(w.pose, length), 0.0, 1e-12) << "stroke " << s.stroke;
    EXPECT_EQ(w.kind, Waypoint::Kind::kFeed);
    EXPECT_EQ(w.feed_mm_per_min, layout_.plunge_feed_mm_per_min);
    // At the start: length_mm before the dwell point on the centre line.
    const Uv uv = ToUv(s, layout_, w.pose.x_mm, w.pose.y_mm);
    EXPECT_NEAR(uv.u, 0.0, 1e-9);
    EXPECT_NEAR(uv.v, -s.length_mm, 1e-9);
    // Everything before: lifted, inclined already, the last one straight above.
    ASSERT_GE(touch, 1u);
    for (std::size_t i = 0; i < touch; ++i) {
      EXPECT_GE(TipZ(ws[i].pose, length), layout_.safe_height_mm - 1e-9);
      EXPECT_EQ(ws[i].kind, Waypoint::Kind::kTravel);
    }
    EXPECT_NEAR(ws[touch - 1].pose.x_mm, w.pose.x_mm, 1e-12);
    EXPECT_NEAR(ws[touch - 1].pose.y_mm, w.pose.y_mm, 1e-12);
    EXPECT_NEAR(TipZ(ws[touch - 1].pose, length), layout_.safe_height_mm, 1e-9);
  }
}

TEST_F(DefaultGrid, PressureRampsOverTheFirstThirdThenHoldsToTheDwellPoint) {
  const double length = layout_.brush_length_mm;
  for (const PlannedStroke& s : plan_.strokes) {
    const std::vector<Waypoint> ws = WaypointsOf(program_, s.stroke);
    std::vector<Waypoint> contact;  // the stroke body: on the centre line, tip at or below paper
    for (const Waypoint& w : ws) {
      const Uv uv = ToUv(s, layout_, w.pose.x_mm, w.pose.y_mm);
      if (std::abs(uv.u) < kEps && TipZ(w.pose, length) < kEps) contact.push_back(w);
    }
    // touch, pressed (end of ramp), dwell point, dwell.
    ASSERT_EQ(contact.size(), 4u) << "stroke " << s.stroke;
    const double ramp_end_v = ToUv(s, layout_, contact[1].pose.x_mm, contact[1].pose.y_mm).v;
    EXPECT_NEAR(ramp_end_v, -s.length_mm * (1.0 - layout_.pressure_ramp_fraction), 1e-9);
    EXPECT_NEAR(-TipZ(contact[1].pose, length), s.pressure_mm, 1e-9);
    EXPECT_EQ(contact[1].feed_mm_per_min, layout_.draw_feed_mm_per_min);
    EXPECT_EQ(contact[2].feed_mm_per_min, layout_.draw_feed_mm_per_min);
    // Full insertion equals the planned pressure, at the plan's dwell point.
    for (int k : {2, 3}) {
      EXPECT_NEAR(-TipZ(contact[k].pose, length), s.pressure_mm, 1e-9) << "stroke " << s.stroke;
      EXPECT_NEAR(contact[k].pose.x_mm, s.x_mm + layout_.sheet_origin_x_mm, 1e-9);
      EXPECT_NEAR(contact[k].pose.y_mm, s.y_mm + layout_.sheet_origin_y_mm, 1e-9);
    }
    EXPECT_EQ(contact[3].kind, Waypoint::Kind::kDwell);
    EXPECT_EQ(contact[3].dwell_s, layout_.dwell_s);
    // Then straight up.
    const auto after = std::find_if(ws.begin(), ws.end(), [](const Waypoint& w) {
      return w.kind == Waypoint::Kind::kDwell;
    });
    ASSERT_NE(after + 1, ws.end());
    EXPECT_NEAR((after + 1)->pose.x_mm, after->pose.x_mm, 1e-12);
    EXPECT_NEAR((after + 1)->pose.y_mm, after->pose.y_mm, 1e-12);
    EXPECT_GT((after + 1)->pose.z_mm, after->pose.z_mm);
  }
}

TEST_F(DefaultGrid, ReferenceLineIsPerpendicularToTheRightAtTheDwellPoint) {
  const double length = layout_.brush_length_mm;
  for (const PlannedStroke& s : plan_.strokes) {
    std::vector<Uv> marks;
    std::vector<double> insertion;
    for (const Waypoint& w : WaypointsOf(program_, s.stroke)) {
      const Uv uv = ToUv(s, layout_, w.pose.x_mm, w.pose.y_mm);
      if (std::abs(uv.u) > kEps && TipZ(w.pose, length) < kEps) {
        marks.push_back(uv);
        insertion.push_back(-TipZ(w.pose, length));
      }
    }
    ASSERT_EQ(marks.size(), 3u) << "stroke " << s.stroke;  // touch, pressed, end
    for (const Uv& uv : marks) EXPECT_NEAR(uv.v, 0.0, 1e-9) << "stroke " << s.stroke;
    EXPECT_NEAR(marks.front().u, layout_.reference_offset_mm, 1e-9);
    EXPECT_NEAR(marks.back().u, layout_.reference_offset_mm + layout_.reference_length_mm, 1e-9);
    EXPECT_NEAR(insertion[0], 0.0, 1e-9);
    EXPECT_NEAR(insertion[1], layout_.reference_pressure_mm, 1e-9);
    EXPECT_NEAR(insertion[2], layout_.reference_pressure_mm, 1e-9);
  }
}

TEST_F(DefaultGrid, InkingBeforeTheFirstStrokeOfEachSheetAndEveryNStrokes) {
  const LayoutOptions& l = layout_;
  const double length = l.brush_length_mm;
  // Strokes are drawn sheet by sheet: count them in that order.
  std::map<int, int> drawn_on_sheet;
  // Walk the waypoints: a dip (tip below the ink at the well), then a blot
  // with the C turn, must come before exactly the strokes expected.
  bool dipped = false, blotted = false, turned = false;
  int current = -1, inkings = 0;
  for (const Waypoint& w : program_.waypoints) {
    const bool at_well = std::abs(w.pose.x_mm - l.ink_well_x_mm) < kEps &&
                         std::abs(w.pose.y_mm - l.ink_well_y_mm) < kEps;
    const bool at_pad =
        std::abs(w.pose.x_mm - l.blot_x_mm) < kEps && std::abs(w.pose.y_mm - l.blot_y_mm) < kEps;
    if (at_well && TipZ(w.pose, length) < l.ink_surface_z_mm - l.ink_dip_depth_mm + 1e-9) {
      EXPECT_EQ(w.stroke, -1);
      dipped = true;
      blotted = turned = false;
    }
    if (at_pad && dipped &&
        std::abs(TipZ(w.pose, length) - (l.blot_surface_z_mm - l.blot_pressure_mm)) < 1e-9) {
      blotted = true;
      if (std::abs(w.pose.c_deg - l.hair_turn_deg) < kEps) turned = true;
    }
    if (w.stroke >= 0 && w.stroke != current) {
      current = w.stroke;
      const PlannedStroke& s = plan_.strokes[current];
      const int since_sheet_start = drawn_on_sheet[s.sheet]++;
      const bool want = since_sheet_start % l.reink_every_strokes == 0;
      EXPECT_EQ(dipped && blotted && turned, want) << "stroke " << current;
      if (want) ++inkings;
      dipped = blotted = turned = false;
    }
  }
  EXPECT_EQ(inkings, program_.NumInkings());
  EXPECT_GE(program_.NumInkings(), 150 / l.reink_every_strokes);
  // The servo is back home before drawing.
  for (const Waypoint& w : program_.waypoints) {
    if (w.stroke >= 0) {
      EXPECT_EQ(w.pose.c_deg, 0.0);
    }
  }
}

TEST_F(DefaultGrid, EveryPoseIsInsideTheWorkspace) {
  for (const Waypoint& w : program_.waypoints) {
    EXPECT_GE(w.pose.x_mm, layout_.workspace_min_x_mm);
    EXPECT_LE(w.pose.x_mm, layout_.workspace_max_x_mm);
    EXPECT_GE(w.pose.y_mm, layout_.workspace_min_y_mm);
    EXPECT_LE(w.pose.y_mm, layout_.workspace_max_y_mm);
    EXPECT_GE(w.pose.z_mm, layout_.workspace_min_z_mm);
    EXPECT_LE(w.pose.z_mm, layout_.workspace_max_z_mm);
    EXPECT_LE(std::abs(w.pose.a_deg), layout_.workspace_max_tilt_deg);
    EXPECT_LE(std::abs(w.pose.b_deg), layout_.workspace_max_tilt_deg);
  }
}

// Along every rapid move (sampled as the controller interpolates: linearly in
// all six axes) the tip stays at least safe_height above the paper, and the
// brush only turns while it is lifted or standing still.
TEST_F(DefaultGrid, TravelNeverTouchesAndTurnsHappenOnlyLiftedOrStill) {
  const double length = layout_.brush_length_mm;
  for (std::size_t i = 1; i < program_.waypoints.size(); ++i) {
    const Pose5& a = program_.waypoints[i - 1].pose;
    const Pose5& b = program_.waypoints[i].pose;
    const Waypoint& w = program_.waypoints[i];
    const bool turns = std::abs(a.a_deg - b.a_deg) + std::abs(a.b_deg - b.b_deg) +
                           std::abs(a.c_deg - b.c_deg) > kEps;
    const bool translates = std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm, a.z_mm - b.z_mm) > kEps;
    if (w.kind == Waypoint::Kind::kFeed) {
      EXPECT_FALSE(turns && translates) << "waypoint " << i << ": " << w.comment;
    }
    if (w.kind != Waypoint::Kind::kTravel) continue;
    for (int k = 0; k <= 50; ++k) {
      const double t = k / 50.0;
      const Pose5 p{a.x_mm + t * (b.x_mm - a.x_mm), a.y_mm + t * (b.y_mm - a.y_mm),
                    a.z_mm + t * (b.z_mm - a.z_mm), a.a_deg + t * (b.a_deg - a.a_deg),
                    a.b_deg + t * (b.b_deg - a.b_deg), a.c_deg + t * (b.c_deg - a.c_deg)};
      ASSERT_GE(TipZ(p, length), layout_.safe_height_mm - 1e-9)
          << "waypoint " << i << " (" << w.comment << ") at t = " << t;
    }
  }
}

TEST_F(DefaultGrid, SheetsAreSeparatedByAParkAndAnM0) {
  const std::vector<ProgramLine> lines = ToProgramLines(program_);
  std::vector<int> pauses;
  int last_stroke = -1;
  for (const ProgramLine& line : lines) {
    if (line.stroke >= 0) last_stroke = line.stroke;
    if (line.pause_for_sheet >= 0) {
      EXPECT_EQ(line.text.rfind("M0", 0), 0u) << line.text;
      pauses.push_back(line.pause_for_sheet);
      // The stroke before is the last of the previous sheet.
      ASSERT_GE(last_stroke, 0);
      EXPECT_EQ(plan_.strokes[last_stroke].sheet, line.pause_for_sheet - 1);
      EXPECT_EQ(plan_.strokes[last_stroke + 1].sheet, line.pause_for_sheet);
    }
  }
  ASSERT_EQ(pauses.size(), plan_.sheets.size() - 1);
  for (std::size_t k = 0; k < pauses.size(); ++k) EXPECT_EQ(pauses[k], static_cast<int>(k) + 1);
  EXPECT_EQ(lines.back().text, "M2");
}

// ---------------------------------------------------------------------------
// The G-code lines.

TEST_F(DefaultGrid, EachStrokeIsOneBlockEndedByAG4ThatCompletesIt) {
  const std::vector<ProgramLine> lines = ToProgramLines(program_);
  std::map<int, int> ends;
  std::map<int, std::pair<int, int>> span;  // first, last line of each stroke
  for (int i = 0; i < static_cast<int>(lines.size()); ++i) {
    const ProgramLine& line = lines[i];
    if (line.stroke < 0) continue;
    if (!span.count(line.stroke)) span[line.stroke] = {i, i};
    span[line.stroke].second = i;
    if (line.ends_stroke) {
      ++ends[line.stroke];
      EXPECT_EQ(line.text.rfind("G4 P0.01", 0), 0u) << line.text;
    }
  }
  ASSERT_EQ(span.size(), plan_.strokes.size());
  for (const PlannedStroke& s : plan_.strokes) {
    EXPECT_EQ(ends[s.stroke], 1) << "stroke " << s.stroke;
    const auto [first, last] = span[s.stroke];
    EXPECT_TRUE(lines[last].ends_stroke) << "stroke " << s.stroke << " does not end with its G4";
    for (int i = first; i <= last; ++i) {
      EXPECT_EQ(lines[i].stroke, s.stroke) << "stroke " << s.stroke << " is not contiguous";
    }
    // The block opens with the comment naming the stroke.
    std::ostringstream title;
    title << "(stroke " << s.stroke << ": inclination " << s.inclination_deg
          << " deg, pressure " << s.pressure_mm << " mm, sheet " << s.sheet << ")";
    EXPECT_EQ(lines[first].text, title.str());
  }
}

// What a run streams and records is the exported G-code line for line, each
// stroke completed by the ok of its own G4 and by nothing else.
TEST_F(DefaultGrid, RecordsAreTheGcodeLinesWithTheirStrokesEnds) {
  const std::vector<ProgramLineRecord> records = ToProgramRecords(program_);
  std::string joined;
  std::map<int, int> ends;
  for (const ProgramLineRecord& r : records) {
    joined += r.text + "\n";
    if (r.ends_stroke) {
      ++ends[r.stroke];
      EXPECT_EQ(r.text.rfind("G4 P0.01", 0), 0u) << r.text;
    }
  }
  EXPECT_EQ(joined, ToGcode(program_));
  ASSERT_EQ(ends.size(), plan_.strokes.size());
  for (const PlannedStroke& s : plan_.strokes) EXPECT_EQ(ends[s.stroke], 1) << "stroke " << s.stroke;
}

TEST_F(DefaultGrid, HeaderDocumentsTheConventionsAndLinesFitTheControllers) {
  const std::string gcode = ToGcode(program_);
  EXPECT_NE(gcode.find("G4 P is the dwell in seconds, on LinuxCNC and Grbl alike"),
            std::string::npos);
  EXPECT_NE(gcode.find("A: roll about +X, B: pitch about +Y"), std::string::npos);
  EXPECT_NE(gcode.find("\nG21 G90 G94\n"), std::string::npos);
  EXPECT_EQ(gcode.find("G93"), gcode.find("G93 with F = 1/minutes"))
      << "the grid needs no inverse-time move";
  for (const ProgramLine& line : ToProgramLines(program_)) {
    // grblHAL takes 256 characters; classic Grbl 80, comments stripped.
    EXPECT_LE(line.text.size(), 256u) << line.text;
    EXPECT_LE(line.text.substr(0, line.text.find('(')).size(), 80u) << line.text;
    // Comments do not nest.
    int depth = 0;
    for (char c : line.text) {
      if (c == '(') {
        EXPECT_EQ(depth++, 0) << line.text;
      } else if (c == ')') {
        EXPECT_EQ(--depth, 0) << line.text;
      }
    }
    EXPECT_EQ(depth, 0) << line.text;
    if (line.text.rfind("G1 ", 0) == 0) {
      EXPECT_NE(line.text.find(" F"), std::string::npos) << line.text;
    }
  }
}

// ---------------------------------------------------------------------------
// LinuxCNC's rs274: every line accepted, its canonical moves equal the
// waypoints.

using Canonical = test::Rs274Call;
using test::RunRs274;

void ExpectPose(const Canonical& call, const Pose5& pose, const std::string& what) {
  ASSERT_EQ(call.args.size(), 6u) << what;
  const double want[6] = {pose.x_mm, pose.y_mm, pose.z_mm, pose.a_deg, pose.b_deg, pose.c_deg};
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(call.args[k], want[k], 1e-4) << what << ", axis " << "XYZABC"[k];
  }
}

// The moves and dwells rs274 printed, in order, match `program`'s waypoints
// after the initial lift; feed rates match; M0 / M2 where expected.
void ExpectRs274MatchesWaypoints(const RobotProgram& program, const std::vector<Canonical>& calls) {
  std::vector<const Canonical*> events;
  double feed = -1.0;
  std::vector<double> feed_at_event;
  for (const Canonical& c : calls) {
    if (c.name == "SET_FEED_RATE" && !c.args.empty()) feed = c.args[0];
    if (c.name == "STRAIGHT_TRAVERSE" || c.name == "STRAIGHT_FEED" || c.name == "DWELL" ||
        c.name == "PROGRAM_STOP" || c.name == "PROGRAM_END") {
      events.push_back(&c);
      feed_at_event.push_back(feed);
    }
    EXPECT_NE(c.name, "ARC_FEED");
  }
  // The lift where the machine is (rs274 starts at 0), then every waypoint,
  // an M0 after each sheet-change park, M2 at the end.
  ASSERT_GE(events.size(), 1u);
  EXPECT_EQ(events[0]->name, "STRAIGHT_TRAVERSE");
  ExpectPose(*events[0], {0, 0, program.travel_z_mm, 0, 0, 0}, "initial lift");
  std::size_t e = 1;
  for (const ProgramBlock& block : program.blocks) {
    for (int i = block.first_waypoint; i < block.end_waypoint; ++i, ++e) {
      const Waypoint& w = program.waypoints[i];
      const std::string what = "waypoint " + std::to_string(i) + " (" + w.comment + ")";
      ASSERT_LT(e, events.size()) << what << ": rs274 printed fewer moves";
      const Canonical& c = *events[e];
      switch (w.kind) {
        case Waypoint::Kind::kTravel:
          EXPECT_EQ(c.name, "STRAIGHT_TRAVERSE") << what;
          ExpectPose(c, w.pose, what);
          break;
        case Waypoint::Kind::kFeed:
          EXPECT_EQ(c.name, "STRAIGHT_FEED") << what;
          ExpectPose(c, w.pose, what);
          // rs274 reports inverse-time F as the equivalent mm/min.
          EXPECT_NEAR(feed_at_event[e], w.feed_mm_per_min, 1e-4 * w.feed_mm_per_min + 1e-4)
              << what;
          break;
        case Waypoint::Kind::kDwell:
          EXPECT_EQ(c.name, "DWELL") << what;
          ASSERT_EQ(c.args.size(), 1u) << what;
          EXPECT_NEAR(c.args[0], w.dwell_s, 1e-4) << what;
          break;
      }
    }
    if (block.kind == ProgramBlock::Kind::kSheetChange) {
      ASSERT_LT(e, events.size());
      EXPECT_EQ(events[e++]->name, "PROGRAM_STOP") << "sheet change to " << block.sheet;
    }
    if (block.kind == ProgramBlock::Kind::kEnd) {
      ASSERT_LT(e, events.size());
      EXPECT_EQ(events[e++]->name, "PROGRAM_END");
    }
  }
  EXPECT_EQ(e, events.size()) << "rs274 printed more moves than there are waypoints";
}

TEST(Rs274, AcceptsTheDefaultGridsProgramAndItsMovesAreTheWaypoints) {
  const RobotProgram program = MakeRobotProgram(DefaultPlan());
  const std::vector<Canonical> calls = RunRs274(ToGcode(program));
  ASSERT_FALSE(calls.empty());
  ExpectRs274MatchesWaypoints(program, calls);
  // Millimetres throughout.
  for (const Canonical& c : calls) EXPECT_NE(c.name, "USE_LENGTH_UNITS(CANON_UNITS_INCHES)");
}

TEST(Rs274, AcceptsASmallRotatedGridAndAnInverseTimeMove) {
  GridOptions grid;
  grid.inclinations_deg = {0, 20, 45};
  grid.pressures_mm = {0, 2.5};
  Plan plan = MakeGridPlan(grid, LayoutOptions());
  // A diagonal stroke and one travelling in -x: A and B both non-zero.
  plan.strokes[1].direction_deg = 45.0;
  plan.strokes[2].direction_deg = 180.0;
  plan.strokes[2].x_mm += 30.0;
  RobotProgram program = MakeRobotProgram(plan);
  // A feed move that translates and turns: written in inverse time.
  Waypoint turn = program.waypoints[program.blocks.back().first_waypoint - 1];
  turn.kind = Waypoint::Kind::kFeed;
  turn.pose.z_mm += 5.0;
  turn.pose.b_deg += 10.0;
  turn.feed_mm_per_min = 120.0;
  turn.comment = "move and turn";
  const int at = program.blocks.back().first_waypoint;
  program.waypoints.insert(program.waypoints.begin() + at, turn);
  ++program.blocks[program.blocks.size() - 2].end_waypoint;
  ++program.blocks.back().first_waypoint;
  ++program.blocks.back().end_waypoint;

  const std::string gcode = ToGcode(program);
  EXPECT_NE(gcode.find("G93 G1 "), std::string::npos);
  ExpectRs274MatchesWaypoints(program, RunRs274(gcode));
}

// ---------------------------------------------------------------------------
// Errors name the stroke.

TEST(MakeRobotProgram, AMoveBelowTheWorkspaceNamesTheStroke) {
  LayoutOptions layout;
  layout.workspace_min_z_mm = 15.0;
  const Plan plan = MakeGridPlan(GridOptions(), layout);
  int first_bad = -1;
  for (const PlannedStroke& s : plan.strokes) {
    if (ToolPointZ(s.pressure_mm, s.inclination_deg, layout.brush_length_mm) < 15.0) {
      first_bad = s.stroke;
      break;
    }
  }
  ASSERT_GE(first_bad, 0);
  try {
    MakeRobotProgram(plan);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("stroke " + std::to_string(first_bad) + ":", 0), 0u) << message;
    EXPECT_NE(message.find("workspace_min_z_mm"), std::string::npos) << message;
  }
}

TEST(MakeRobotProgram, ATipLandingOffTheSheetNamesTheStroke) {
  LayoutOptions layout;
  layout.brush_length_mm = 120.0;
  layout.workspace_max_z_mm = 400.0;
  layout.workspace_max_tilt_deg = 80.0;
  const Plan plan = MakeGridPlan(GridOptions(), layout);
  try {
    MakeRobotProgram(plan);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("stroke ", 0), 0u) << message;
    EXPECT_NE(message.find("off the sheet"), std::string::npos) << message;
  }
}

TEST(MakeRobotProgram, AnInkWellOutsideTheTiltOrHeightRangeIsRefused) {
  LayoutOptions layout;
  Plan plan = MakeGridPlan(GridOptions(), layout);
  layout.ink_surface_z_mm = -5.0;
  layout.ink_dip_depth_mm = 60.0;  // tool point at -25 mm
  plan.layout = layout.ToNamedValues();
  try {
    MakeRobotProgram(plan);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("inking:", 0), 0u) << e.what();
  }
}

TEST(LayoutOptions, MotionNumbersAreCheckedAndStoredByName) {
  LayoutOptions layout;
  layout.pressure_ramp_fraction = 0.0;
  EXPECT_THROW(layout.Check(), Error);
  layout = LayoutOptions();
  layout.draw_feed_mm_per_min = -1;
  EXPECT_THROW(layout.Check(), Error);
  layout = LayoutOptions();
  layout.safe_height_mm = 2;
  layout.ink_surface_z_mm = 5;
  EXPECT_THROW(layout.Check(), Error);
  layout = LayoutOptions();
  layout.workspace_max_tilt_deg = 95;
  EXPECT_THROW(layout.Check(), Error);

  layout = LayoutOptions();
  layout.brush_length_mm = 35.5;
  layout.blot_x_mm = 12.25;
  layout.hair_turn_deg = 90;
  const LayoutOptions back = LayoutOptions::FromNamedValues(layout.ToNamedValues());
  EXPECT_EQ(back.brush_length_mm, 35.5);
  EXPECT_EQ(back.blot_x_mm, 12.25);
  EXPECT_EQ(back.hair_turn_deg, 90);
  // Sessions made before these options existed get the defaults.
  const LayoutOptions old = LayoutOptions::FromNamedValues({{"dwell_s", 3.0}});
  EXPECT_EQ(old.brush_length_mm, LayoutOptions().brush_length_mm);
}

// ---------------------------------------------------------------------------
// Waypoint files.

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

TEST_F(DefaultGrid, CsvHoldsEveryWaypoint) {
  program_.waypoints[0].comment = "a comment, with \"quotes\"";
  const std::string csv = WaypointsToCsv(program_);
  std::stringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "index,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,feed_mm_per_min,dwell_s,stroke,comment");
  std::size_t i = 0;
  for (; std::getline(in, line); ++i) {
    ASSERT_LT(i, program_.waypoints.size());
    const std::vector<std::string> f = SplitCsvLine(line);
    ASSERT_EQ(f.size(), 12u) << line;
    const Waypoint& w = program_.waypoints[i];
    EXPECT_EQ(std::stoul(f[0]), i);
    EXPECT_EQ(StringToWaypointKind(f[1]), w.kind);
    const double want[8] = {w.pose.x_mm, w.pose.y_mm, w.pose.z_mm, w.pose.a_deg,
                            w.pose.b_deg, w.pose.c_deg, w.feed_mm_per_min, w.dwell_s};
    for (int k = 0; k < 8; ++k) EXPECT_NEAR(std::stod(f[2 + k]), want[k], 1e-6) << line;
    EXPECT_EQ(std::stoi(f[10]), w.stroke);
    EXPECT_EQ(f[11], w.comment);
  }
  EXPECT_EQ(i, program_.waypoints.size());
}

// The JSON is read back by Python's json module: no brushlab code.
TEST_F(DefaultGrid, JsonIsReadByAnIndependentParser) {
  program_.description = "session \"x\"\\y";
  test::TempDir dir;
  const std::string file = dir.File("waypoints.json");
  std::ofstream(file) << WaypointsToJson(program_);
  const Waypoint& w = program_.waypoints[5];
  std::ostringstream script;
  script.precision(17);
  script << "import json,sys\n"
         << "d = json.load(open(sys.argv[1]))\n"
         << "assert d['schema'] == 'brushlab.waypoints', d['schema']\n"
         << "assert d['description'] == 'session \"x\"\\\\y', d['description']\n"
         << "ws = d['waypoints']\n"
         << "assert len(ws) == " << program_.waypoints.size() << ", len(ws)\n"
         << "w = ws[5]\n"
         << "assert w['kind'] == '" << WaypointKindToString(w.kind) << "'\n"
         << "assert abs(w['x_mm'] - " << w.pose.x_mm << ") < 1e-6\n"
         << "assert abs(w['z_mm'] - " << w.pose.z_mm << ") < 1e-6\n"
         << "assert abs(w['a_deg'] - " << w.pose.a_deg << ") < 1e-6\n"
         << "assert w['stroke'] == " << w.stroke << "\n"
         << "assert [x['index'] for x in ws] == list(range(len(ws)))\n"
         << "assert sum(1 for x in ws if x['kind'] == 'dwell' and x['stroke'] >= 0) == "
         << 2 * program_.num_strokes << "\n";
  std::ofstream(dir.File("check.py")) << script.str();
  std::string output;
  EXPECT_EQ(test::RunCommand("python3 '" + dir.File("check.py") + "' '" + file + "'", &output), 0)
      << output;
}

}  // namespace
}  // namespace brushlab
