#include "acquisition/motion.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <numbers>
#include <sstream>

#include "acquisition/kinematics.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;
// Poses closer than this are the same (a move to them is dropped).
constexpr double kSamePoseTolerance = 1e-9;

// Fixed-point with `decimals` digits, trailing zeros removed, no "-0";
// independent of the C locale.
std::string Num(double value, int decimals) {
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed, decimals);
  std::string text(buffer, result.ptr);
  if (text.find('.') != std::string::npos) {
    while (text.back() == '0') text.pop_back();
    if (text.back() == '.') text.pop_back();
  }
  if (text == "-0") text = "0";
  return text;
}

std::string Mm(double value) { return Num(value, 3) + " mm"; }

bool SamePose(const Pose5& a, const Pose5& b) {
  return std::abs(a.x_mm - b.x_mm) < kSamePoseTolerance &&
         std::abs(a.y_mm - b.y_mm) < kSamePoseTolerance &&
         std::abs(a.z_mm - b.z_mm) < kSamePoseTolerance &&
         std::abs(a.a_deg - b.a_deg) < kSamePoseTolerance &&
         std::abs(a.b_deg - b.b_deg) < kSamePoseTolerance &&
         std::abs(a.c_deg - b.c_deg) < kSamePoseTolerance;
}

double Translation(const Pose5& a, const Pose5& b) {
  return std::sqrt((a.x_mm - b.x_mm) * (a.x_mm - b.x_mm) + (a.y_mm - b.y_mm) * (a.y_mm - b.y_mm) +
                   (a.z_mm - b.z_mm) * (a.z_mm - b.z_mm));
}

double LargestTurn(const Pose5& a, const Pose5& b) {
  return std::max({std::abs(a.a_deg - b.a_deg), std::abs(a.b_deg - b.b_deg),
                   std::abs(a.c_deg - b.c_deg)});
}

// Collects the waypoints of one block; a move to where the block already is
// is dropped (e.g. the descent to safe height of a vertical brush).
class BlockBuilder {
 public:
  explicit BlockBuilder(int stroke) : stroke_(stroke) {}

  void Travel(const Pose5& pose, const std::string& comment) {
    Move(Waypoint::Kind::kTravel, pose, 0.0, comment);
  }
  void Feed(const Pose5& pose, double feed, const std::string& comment) {
    Move(Waypoint::Kind::kFeed, pose, feed, comment);
  }
  void Dwell(double seconds, const std::string& comment) {
    THROW_CHECK(!waypoints_.empty());
    Waypoint w;
    w.kind = Waypoint::Kind::kDwell;
    w.pose = waypoints_.back().pose;
    w.dwell_s = seconds;
    w.stroke = stroke_;
    w.comment = comment;
    waypoints_.push_back(std::move(w));
  }
  std::vector<Waypoint> Take() { return std::move(waypoints_); }

 private:
  void Move(Waypoint::Kind kind, const Pose5& pose, double feed, const std::string& comment) {
    if (!waypoints_.empty() && SamePose(waypoints_.back().pose, pose)) return;
    Waypoint w;
    w.kind = kind;
    w.pose = pose;
    w.feed_mm_per_min = feed;
    w.stroke = stroke_;
    w.comment = comment;
    waypoints_.push_back(std::move(w));
  }

  int stroke_;
  std::vector<Waypoint> waypoints_;
};

// Throws, naming `where` and the waypoint, if it leaves the workspace.
void CheckInsideWorkspace(const Waypoint& w, const LayoutOptions& layout,
                          const std::string& where) {
  const Pose5& p = w.pose;
  std::string problem;
  const auto range = [&](double v, double lo, double hi, const char* axis, const char* lo_name,
                         const char* hi_name) {
    if (!problem.empty()) return;
    if (v < lo - 1e-9) {
      problem = std::string(axis) + " " + Mm(v) + " is " + Mm(lo - v) + " below " + lo_name +
                " = " + Mm(lo);
    } else if (v > hi + 1e-9) {
      problem = std::string(axis) + " " + Mm(v) + " is " + Mm(v - hi) + " above " + hi_name +
                " = " + Mm(hi);
    }
  };
  range(p.x_mm, layout.workspace_min_x_mm, layout.workspace_max_x_mm, "x", "workspace_min_x_mm",
        "workspace_max_x_mm");
  range(p.y_mm, layout.workspace_min_y_mm, layout.workspace_max_y_mm, "y", "workspace_min_y_mm",
        "workspace_max_y_mm");
  range(p.z_mm, layout.workspace_min_z_mm, layout.workspace_max_z_mm, "z", "workspace_min_z_mm",
        "workspace_max_z_mm");
  if (problem.empty()) {
    const double tilt = std::max(std::abs(p.a_deg), std::abs(p.b_deg));
    if (tilt > layout.workspace_max_tilt_deg + 1e-9) {
      problem = "|A| or |B| " + Num(tilt, 3) + " deg is above workspace_max_tilt_deg = " +
                Num(layout.workspace_max_tilt_deg, 3) + " deg";
    }
  }
  if (!problem.empty()) {
    throw Error(where + ": waypoint '" + w.comment + "' is outside the robot's workspace: " +
                problem);
  }
}

std::string StrokeName(const PlannedStroke& s) {
  return "stroke " + std::to_string(s.stroke) + ": inclination " + Num(s.inclination_deg, 4) +
         " deg, pressure " + Num(s.pressure_mm, 4) + " mm, sheet " + std::to_string(s.sheet);
}

}  // namespace

std::string WaypointKindToString(Waypoint::Kind kind) {
  switch (kind) {
    case Waypoint::Kind::kTravel:
      return "travel";
    case Waypoint::Kind::kFeed:
      return "feed";
    case Waypoint::Kind::kDwell:
      return "dwell";
  }
  THROW_CHECK_MSG(false, "unknown waypoint kind");
}

Waypoint::Kind StringToWaypointKind(const std::string& text) {
  if (text == "travel") return Waypoint::Kind::kTravel;
  if (text == "feed") return Waypoint::Kind::kFeed;
  if (text == "dwell") return Waypoint::Kind::kDwell;
  throw Error("unknown waypoint kind '" + text + "' (travel, feed or dwell)");
}

double TravelZ(const LayoutOptions& layout) {
  return layout.brush_length_mm + layout.safe_height_mm;
}

std::vector<Waypoint> StrokeWaypoints(const PlannedStroke& stroke, const SheetPlan& sheet,
                                      const LayoutOptions& layout) {
  const std::string where = "stroke " + std::to_string(stroke.stroke);
  if (!(stroke.inclination_deg >= 0.0 && stroke.inclination_deg < 90.0) ||
      !(stroke.pressure_mm >= 0.0) || !(stroke.length_mm > 0.0) ||
      !std::isfinite(stroke.x_mm) || !std::isfinite(stroke.y_mm) ||
      !std::isfinite(stroke.direction_deg)) {
    throw Error(where + ": needs an inclination in [0, 90) deg, a pressure >= 0 mm, a length > 0 "
                "mm and a finite position and direction");
  }
  const double length = layout.brush_length_mm;
  const double phi = stroke.direction_deg * kRad;
  // Direction of travel (+v) and its right (+u), seen from above.
  const double vx = std::cos(phi), vy = std::sin(phi);
  const double ux = std::sin(phi), uy = -std::cos(phi);
  const double dwell_x = stroke.x_mm + layout.sheet_origin_x_mm;
  const double dwell_y = stroke.y_mm + layout.sheet_origin_y_mm;
  const double start_x = dwell_x - stroke.length_mm * vx;
  const double start_y = dwell_y - stroke.length_mm * vy;
  const double ramp = layout.pressure_ramp_fraction * stroke.length_mm;
  const RollPitch ab = RollPitchFor(stroke.inclination_deg, stroke.direction_deg);
  const double touch_z = ToolPointZ(0.0, stroke.inclination_deg, length);
  const double press_z = ToolPointZ(stroke.pressure_mm, stroke.inclination_deg, length);
  const double travel_z = TravelZ(layout);
  const double clear_z = touch_z + layout.safe_height_mm;
  const auto at = [&](double x, double y, double z, const RollPitch& angles) {
    return Pose5{x, y, z, angles.roll_deg, angles.pitch_deg, 0.0};
  };

  // The undeformed tip lands L sin θ behind the tool point's projection; it
  // and the reference line must be on the sheet.
  const double trail = length * std::sin(stroke.inclination_deg * kRad);
  const auto check_on_sheet = [&](double x, double y, const std::string& what) {
    const double off = std::max({-x, x - sheet.width_mm, -y, y - sheet.height_mm});
    if (off > 1e-9) {
      throw Error(where + ": " + what + " (" + Mm(x) + ", " + Mm(y) +
                  " in the sheet frame) is " + Mm(off) + " off the sheet");
    }
  };
  check_on_sheet(stroke.x_mm - stroke.length_mm * vx - trail * vx,
                 stroke.y_mm - stroke.length_mm * vy - trail * vy,
                 "the brush tip touches down at");
  check_on_sheet(stroke.x_mm - trail * vx, stroke.y_mm - trail * vy, "the tip's dwell position");
  const double ref_near = layout.reference_offset_mm;
  const double ref_far = layout.reference_offset_mm + layout.reference_length_mm;
  check_on_sheet(stroke.x_mm + ref_far * ux, stroke.y_mm + ref_far * uy,
                 "the reference line's far end");

  BlockBuilder b(stroke.stroke);
  const double draw = layout.draw_feed_mm_per_min;
  const double plunge = layout.plunge_feed_mm_per_min;
  b.Travel(at(start_x, start_y, travel_z, ab), "above the start, brush inclined");
  b.Travel(at(start_x, start_y, clear_z, ab), "tip at safe height");
  b.Feed(at(start_x, start_y, touch_z, ab), plunge, "touch: insertion 0");
  b.Feed(at(start_x + ramp * vx, start_y + ramp * vy, press_z, ab), draw,
         "pressed to " + Num(stroke.pressure_mm, 4) + " mm");
  b.Feed(at(dwell_x, dwell_y, press_z, ab), draw, "at the dwell point");
  b.Dwell(layout.dwell_s, "dwell");
  b.Feed(at(dwell_x, dwell_y, clear_z, ab), plunge, "lift off");
  b.Travel(at(dwell_x, dwell_y, travel_z, ab), "up to travel height");

  const RollPitch vertical{0.0, 0.0};
  const double ref_touch_z = ToolPointZ(0.0, 0.0, length);
  const double ref_press_z = ToolPointZ(layout.reference_pressure_mm, 0.0, length);
  const double ref_ramp = layout.pressure_ramp_fraction * layout.reference_length_mm;
  const double r0x = dwell_x + ref_near * ux, r0y = dwell_y + ref_near * uy;
  const double r1x = dwell_x + ref_far * ux, r1y = dwell_y + ref_far * uy;
  b.Travel(at(r0x, r0y, travel_z, vertical), "above the reference line, brush vertical");
  b.Travel(at(r0x, r0y, ref_touch_z + layout.safe_height_mm, vertical), "tip at safe height");
  b.Feed(at(r0x, r0y, ref_touch_z, vertical), plunge, "reference line: touch");
  b.Feed(at(r0x + ref_ramp * ux, r0y + ref_ramp * uy, ref_press_z, vertical), draw,
         "reference line: pressed to " + Num(layout.reference_pressure_mm, 4) + " mm");
  b.Feed(at(r1x, r1y, ref_press_z, vertical), draw, "reference line: end");
  b.Feed(at(r1x, r1y, ref_touch_z + layout.safe_height_mm, vertical), plunge,
         "reference line: lift off");
  b.Travel(at(r1x, r1y, travel_z, vertical), "up to travel height");
  b.Dwell(kStrokeEndDwellS, "stroke " + std::to_string(stroke.stroke) + " done");

  std::vector<Waypoint> waypoints = b.Take();
  for (const Waypoint& w : waypoints) CheckInsideWorkspace(w, layout, where);
  return waypoints;
}

std::vector<Waypoint> InkingWaypoints(const LayoutOptions& layout) {
  const double length = layout.brush_length_mm;
  const double travel_z = TravelZ(layout);
  const double plunge = layout.plunge_feed_mm_per_min;
  const double wx = layout.ink_well_x_mm, wy = layout.ink_well_y_mm;
  const double px = layout.blot_x_mm, py = layout.blot_y_mm;
  // Vertical brush: the tip is L below the tool point.
  const double dip_z = layout.ink_surface_z_mm - layout.ink_dip_depth_mm + length;
  const double blot_z = layout.blot_surface_z_mm - layout.blot_pressure_mm + length;

  BlockBuilder b(-1);
  b.Travel({wx, wy, travel_z, 0, 0, 0}, "above the ink well, brush vertical");
  b.Feed({wx, wy, dip_z, 0, 0, 0}, plunge,
         "dip " + Num(layout.ink_dip_depth_mm, 4) + " mm into the ink");
  b.Dwell(layout.ink_dip_s, "soak");
  b.Feed({wx, wy, travel_z, 0, 0, 0}, plunge, "out of the ink");
  b.Travel({px, py, travel_z, 0, 0, 0}, "above the blotting pad");
  b.Feed({px, py, blot_z, 0, 0, 0}, plunge,
         "blot: pressed " + Num(layout.blot_pressure_mm, 4) + " mm into the pad");
  b.Feed({px, py, blot_z, 0, 0, layout.hair_turn_deg}, layout.hair_turn_feed_deg_per_min,
         "straighten the hairs: turn");
  b.Feed({px, py, blot_z, 0, 0, 0}, layout.hair_turn_feed_deg_per_min,
         "straighten the hairs: turn back");
  b.Feed({px, py, travel_z, 0, 0, 0}, plunge, "lift off the pad");
  std::vector<Waypoint> waypoints = b.Take();
  for (const Waypoint& w : waypoints) CheckInsideWorkspace(w, layout, "inking");
  return waypoints;
}

int RobotProgram::NumInkings() const {
  return static_cast<int>(std::count_if(blocks.begin(), blocks.end(), [](const ProgramBlock& b) {
    return b.kind == ProgramBlock::Kind::kInking;
  }));
}

double RobotProgram::FeedAndDwellTimeS() const {
  double seconds = 0.0;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (w.kind == Waypoint::Kind::kDwell) {
      seconds += w.dwell_s;
    } else if (w.kind == Waypoint::Kind::kFeed && i > 0 && w.feed_mm_per_min > 0.0) {
      const double distance = Translation(waypoints[i - 1].pose, w.pose);
      const double amount = distance > 1e-9 ? distance : LargestTurn(waypoints[i - 1].pose, w.pose);
      seconds += amount / w.feed_mm_per_min * 60.0;
    }
  }
  return seconds;
}

std::string RobotProgram::BriefReport() const {
  const int changes = static_cast<int>(std::count_if(
      blocks.begin(), blocks.end(),
      [](const ProgramBlock& b) { return b.kind == ProgramBlock::Kind::kSheetChange; }));
  std::ostringstream out;
  out << num_strokes << " stroke" << (num_strokes == 1 ? "" : "s") << " on " << num_sheets
      << " sheet" << (num_sheets == 1 ? "" : "s") << ", " << NumInkings() << " inking"
      << (NumInkings() == 1 ? "" : "s") << ", "
      << changes << " sheet change" << (changes == 1 ? "" : "s") << ", " << waypoints.size()
      << " waypoints; feed moves and dwells take " << Num(FeedAndDwellTimeS() / 60.0, 1)
      << " min (rapid travel not counted)";
  return out.str();
}

RobotProgram MakeRobotProgram(const Plan& plan) {
  const LayoutOptions layout = LayoutOptions::FromNamedValues(plan.layout);
  layout.Check();
  RobotProgram program;
  program.travel_z_mm = TravelZ(layout);
  program.brush_length_mm = layout.brush_length_mm;
  program.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  program.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  program.num_strokes = static_cast<int>(plan.strokes.size());
  program.num_sheets = static_cast<int>(plan.sheets.size());
  if (plan.strokes.empty()) throw Error("the plan has no strokes: nothing to draw");

  std::vector<const PlannedStroke*> order;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.sheet < 0 || s.sheet >= program.num_sheets) {
      throw Error("stroke " + std::to_string(s.stroke) + " is on sheet " +
                  std::to_string(s.sheet) + " but the plan has " +
                  std::to_string(program.num_sheets) + " sheet(s)");
    }
    order.push_back(&s);
  }
  std::stable_sort(order.begin(), order.end(), [](const PlannedStroke* a, const PlannedStroke* b) {
    return a->sheet != b->sheet ? a->sheet < b->sheet : a->stroke < b->stroke;
  });

  const auto add_block = [&](ProgramBlock block, std::vector<Waypoint> waypoints) {
    block.first_waypoint = static_cast<int>(program.waypoints.size());
    for (Waypoint& w : waypoints) program.waypoints.push_back(std::move(w));
    block.end_waypoint = static_cast<int>(program.waypoints.size());
    program.blocks.push_back(std::move(block));
  };
  const Pose5 park{layout.park_x_mm, layout.park_y_mm, program.travel_z_mm, 0, 0, 0};
  const auto park_waypoints = [&](const std::string& comment) {
    Waypoint w;
    w.kind = Waypoint::Kind::kTravel;
    w.pose = park;
    w.comment = comment;
    CheckInsideWorkspace(w, layout, "parking");
    return std::vector<Waypoint>{w};
  };

  const std::vector<Waypoint> inking = InkingWaypoints(layout);
  int since_inking = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const PlannedStroke& s = *order[i];
    const bool first_of_sheet = i == 0 || order[i - 1]->sheet != s.sheet;
    if (first_of_sheet && i > 0) {
      ProgramBlock change;
      change.kind = ProgramBlock::Kind::kSheetChange;
      change.sheet = s.sheet;
      change.title = "sheet change: take sheet " + std::to_string(order[i - 1]->sheet) +
                     " off, put sheet " + std::to_string(s.sheet) +
                     " on at the same place, then cycle start";
      add_block(change, park_waypoints("park for the sheet change"));
    }
    if (first_of_sheet) since_inking = 0;
    if (since_inking % layout.reink_every_strokes == 0) {
      ProgramBlock ink;
      ink.kind = ProgramBlock::Kind::kInking;
      ink.stroke = s.stroke;
      ink.sheet = s.sheet;
      ink.title = "inking before stroke " + std::to_string(s.stroke) +
                  ": ink well, blotting pad, straighten the hairs";
      add_block(ink, inking);
    }
    ++since_inking;
    ProgramBlock block;
    block.kind = ProgramBlock::Kind::kStroke;
    block.stroke = s.stroke;
    block.sheet = s.sheet;
    block.title = StrokeName(s);
    add_block(block, StrokeWaypoints(s, plan.sheets[s.sheet], layout));
  }
  ProgramBlock end;
  end.kind = ProgramBlock::Kind::kEnd;
  end.title = "end: park, program end";
  add_block(end, park_waypoints("park at the end"));
  return program;
}

namespace {

std::string Axes(const Pose5& p) {
  return "X" + Num(p.x_mm, 4) + " Y" + Num(p.y_mm, 4) + " Z" + Num(p.z_mm, 4) + " A" +
         Num(p.a_deg, 4) + " B" + Num(p.b_deg, 4) + " C" + Num(p.c_deg, 4);
}

// Parentheses cannot nest in RS-274 comments.
std::string Comment(const std::string& text) {
  std::string clean = text;
  for (char& c : clean) {
    if (c == '(') c = '[';
    if (c == ')') c = ']';
    if (c == '\n' || c == '\r') c = ' ';
  }
  return "(" + clean + ")";
}

std::vector<std::string> Header(const RobotProgram& p) {
  const std::string origin = "X" + Num(p.sheet_origin_x_mm, 4) + " Y" + Num(p.sheet_origin_y_mm, 4);
  std::vector<std::string> lines = {
      "brushlab robot program: RS-274 for grblHAL and LinuxCNC",
  };
  if (!p.description.empty()) lines.push_back(p.description);
  lines.insert(lines.end(), {
      p.BriefReport(),
      "units: G21 mm, G90 absolute, G94 F in mm/min; angles in deg",
      "X Y Z: the tool point = centre of the roll/pitch head, on the brush axis,",
      "  " + Num(p.brush_length_mm, 4) + " mm above the tip of the undeformed brush",
      "Z0 is the paper surface; each sheet lies with its lower-left corner at " + origin + ",",
      "  X to the right, Y away from the operator, Z up",
      "A: roll about +X, B: pitch about +Y, right-handed; A0 B0: brush vertical;",
      "  brush axis tip to tool point = [cos A sin B, -sin A, cos A cos B]",
      "C: the axial servo turning the brush in its holder",
      "F: every G1 that moves X Y Z keeps A B C fixed, so F is the tool point's",
      "  speed in mm/min on grblHAL and LinuxCNC alike; a G1 that only turns has",
      "  F in deg/min; a G1 that moves and turns at once is written in inverse",
      "  time, G93 with F = 1/minutes, followed by G94",
      "G4 P is the dwell in seconds, on LinuxCNC and Grbl alike",
      "each stroke ends with G4 P" + Num(kStrokeEndDwellS, 4) +
          " after its lift: its ok means the stroke, its",
      "  dwell and its reference line are done and the brush is up",
      "M0 between sheets: the brush parks, the operator changes the sheet and",
      "  presses cycle start",
      "the first move lifts the brush to Z" + Num(p.travel_z_mm, 4) +
          " where it is, before any travel",
  });
  return lines;
}

}  // namespace

std::vector<ProgramLine> ToProgramLines(const RobotProgram& program) {
  std::vector<ProgramLine> lines;
  const auto add = [&](std::string text, int stroke = -1, int waypoint = -1) {
    ProgramLine line;
    line.text = std::move(text);
    line.stroke = stroke;
    line.waypoint = waypoint;
    lines.push_back(std::move(line));
    return lines.size() - 1;
  };
  for (const std::string& text : Header(program)) add(Comment(text));
  add("G21 G90 G94");
  add("G0 Z" + Num(program.travel_z_mm, 4) + " " + Comment("lift before travelling"));

  bool inverse_time = false;
  for (const ProgramBlock& block : program.blocks) {
    const int stroke = block.kind == ProgramBlock::Kind::kStroke ? block.stroke : -1;
    add(Comment(block.title), stroke);
    for (int i = block.first_waypoint; i < block.end_waypoint; ++i) {
      const Waypoint& w = program.waypoints[i];
      const std::string note = w.comment.empty() ? "" : " " + Comment(w.comment);
      std::string text;
      switch (w.kind) {
        case Waypoint::Kind::kTravel:
          text = "G0 " + Axes(w.pose);
          break;
        case Waypoint::Kind::kDwell:
          text = "G4 P" + Num(w.dwell_s, 4);
          break;
        case Waypoint::Kind::kFeed: {
          THROW_CHECK_MSG(w.feed_mm_per_min > 0.0, "a feed move needs a feed");
          const Pose5& from = i > 0 ? program.waypoints[i - 1].pose : w.pose;
          const double distance = Translation(from, w.pose);
          const bool turns = LargestTurn(from, w.pose) > kSamePoseTolerance;
          if (turns && distance > kSamePoseTolerance) {
            // F = 1/minutes: the move takes as long as the tool point needs.
            text = "G93 G1 " + Axes(w.pose) + " F" + Num(w.feed_mm_per_min / distance, 4);
            inverse_time = true;
          } else {
            text = std::string(inverse_time ? "G94 " : "") + "G1 " + Axes(w.pose) + " F" +
                   Num(w.feed_mm_per_min, 4);
            inverse_time = false;
          }
          break;
        }
      }
      const std::size_t index = add(text + note, stroke, i);
      if (w.kind == Waypoint::Kind::kDwell && block.kind == ProgramBlock::Kind::kStroke &&
          i + 1 == block.end_waypoint) {
        lines[index].ends_stroke = true;
      }
    }
    if (block.kind == ProgramBlock::Kind::kSheetChange) {
      const std::size_t index =
          add("M0 " + Comment("put sheet " + std::to_string(block.sheet) + " on, then resume"));
      lines[index].pause_for_sheet = block.sheet;
    } else if (block.kind == ProgramBlock::Kind::kEnd) {
      add("M2");
    }
  }
  return lines;
}

std::string ToGcode(const RobotProgram& program) {
  std::string text;
  for (const ProgramLine& line : ToProgramLines(program)) {
    text += line.text;
    text += '\n';
  }
  return text;
}

std::vector<ProgramLineRecord> ToProgramRecords(const RobotProgram& program) {
  std::vector<ProgramLineRecord> records;
  for (const ProgramLine& line : ToProgramLines(program)) {
    records.push_back({line.text, line.stroke, line.ends_stroke});
  }
  return records;
}

namespace {

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", static_cast<unsigned char>(c));
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// Micrometre / millidegree resolution is far below the robot's.
std::string Value(double v) { return Num(v, 6); }

}  // namespace

std::string WaypointsToCsv(const RobotProgram& program) {
  std::string out =
      "index,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,feed_mm_per_min,dwell_s,stroke,comment\n";
  for (std::size_t i = 0; i < program.waypoints.size(); ++i) {
    const Waypoint& w = program.waypoints[i];
    const Pose5& p = w.pose;
    out += std::to_string(i) + "," + WaypointKindToString(w.kind) + "," + Value(p.x_mm) + "," +
           Value(p.y_mm) + "," + Value(p.z_mm) + "," + Value(p.a_deg) + "," + Value(p.b_deg) +
           "," + Value(p.c_deg) + "," + Value(w.feed_mm_per_min) + "," + Value(w.dwell_s) + "," +
           std::to_string(w.stroke) + "," + CsvField(w.comment) + "\n";
  }
  return out;
}

std::string WaypointsToJson(const RobotProgram& program) {
  std::string out = "{\n";
  out += "  \"schema\": \"brushlab.waypoints\",\n";
  out += "  \"schema_version\": 1,\n";
  out += "  \"frame\": " +
         JsonString("machine frame of acquisition/kinematics.h: x y z of the tool point in mm "
                    "(paper at z = 0), a = roll about +x, b = pitch about +y, c = axial servo, "
                    "deg; feed_mm_per_min is mm/min of the tool point (deg/min for a pure "
                    "turn, 0 for rapid travel)") +
         ",\n";
  out += "  \"description\": " + JsonString(program.description) + ",\n";
  out += "  \"brush_length_mm\": " + Value(program.brush_length_mm) + ",\n";
  out += "  \"sheet_origin_x_mm\": " + Value(program.sheet_origin_x_mm) + ",\n";
  out += "  \"sheet_origin_y_mm\": " + Value(program.sheet_origin_y_mm) + ",\n";
  out += "  \"travel_z_mm\": " + Value(program.travel_z_mm) + ",\n";
  out += "  \"num_strokes\": " + std::to_string(program.num_strokes) + ",\n";
  out += "  \"num_sheets\": " + std::to_string(program.num_sheets) + ",\n";
  out += "  \"waypoints\": [";
  for (std::size_t i = 0; i < program.waypoints.size(); ++i) {
    const Waypoint& w = program.waypoints[i];
    const Pose5& p = w.pose;
    out += i == 0 ? "\n" : ",\n";
    out += "    {\"index\": " + std::to_string(i) + ", \"kind\": " +
           JsonString(WaypointKindToString(w.kind)) + ", \"x_mm\": " + Value(p.x_mm) +
           ", \"y_mm\": " + Value(p.y_mm) + ", \"z_mm\": " + Value(p.z_mm) +
           ", \"a_deg\": " + Value(p.a_deg) + ", \"b_deg\": " + Value(p.b_deg) +
           ", \"c_deg\": " + Value(p.c_deg) + ", \"feed_mm_per_min\": " +
           Value(w.feed_mm_per_min) + ", \"dwell_s\": " + Value(w.dwell_s) +
           ", \"stroke\": " + std::to_string(w.stroke) +
           ", \"comment\": " + JsonString(w.comment) + "}";
  }
  out += "\n  ]\n}\n";
  return out;
}

}  // namespace brushlab
