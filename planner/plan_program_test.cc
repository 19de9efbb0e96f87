#include "planner/plan_program.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"
#include "tests/rs274.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;

// A straight stroke of `samples` samples from `start` along `heading_deg`,
// 1 mm apart, its tool points on the line, d and θ changing along it; each
// footprint a 2 mm square about its tool point.
StrokeTrajectory Straight(int character, int stroke, const Vec2& start, double heading_deg,
                          int samples, double d0, double d1, double theta0, double theta1) {
  StrokeTrajectory s;
  s.character = character;
  s.stroke = stroke;
  const Vec2 t(std::cos(heading_deg * kDeg), std::sin(heading_deg * kDeg));
  for (int i = 0; i < samples; ++i) {
    const double f = samples > 1 ? static_cast<double>(i) / (samples - 1) : 0.0;
    PlannedSample p;
    p.tool = start + i * t;
    p.centre = p.tool;
    p.heading_deg = heading_deg;
    p.pressure_mm = d0 + f * (d1 - d0);
    p.inclination_deg = theta0 + f * (theta1 - theta0);
    for (int k = 0; k < 8; ++k) {
      const double a = (45.0 * k) * kDeg;
      p.footprint[static_cast<std::size_t>(k)] = p.tool + Vec2(std::cos(a), std::sin(a));
    }
    s.samples.push_back(p);
  }
  s.outline = {start, start + samples * t};
  s.median = s.outline;
  return s;
}

std::vector<StrokeTrajectory> TwoCharacters() {
  return {Straight(0, 0, Vec2(100, 150), 0, 12, 1.0, 4.0, 5.0, 12.0),
          Straight(0, 1, Vec2(120, 140), 90, 8, 2.0, 2.0, 8.0, 8.0),
          Straight(1, 0, Vec2(200, 100), 135, 10, 3.0, 0.5, 20.0, 6.0)};
}

// The pose kinematics.h defines, computed here from its formulas: the tool
// point over the sheet's origin, z = L cos θ - d, A = -asin(sin θ sin φ),
// B = atan2(sin θ cos φ, cos θ).
std::array<double, 5> ExpectedPose(const PlannedSample& s, const LayoutOptions& layout) {
  const double theta = s.inclination_deg * kDeg, phi = s.heading_deg * kDeg;
  return {s.tool.x() + layout.sheet_origin_x_mm, s.tool.y() + layout.sheet_origin_y_mm,
          layout.brush_length_mm * std::cos(theta) - s.pressure_mm,
          -std::asin(std::sin(theta) * std::sin(phi)) / kDeg,
          std::atan2(std::sin(theta) * std::cos(phi), std::cos(theta)) / kDeg};
}

bool SamePose(const test::Rs274Call& call, const std::array<double, 5>& pose) {
  if (call.args.size() < 5) return false;
  for (int k = 0; k < 5; ++k) {
    if (std::abs(call.args[static_cast<std::size_t>(k)] - pose[static_cast<std::size_t>(k)]) > 1e-3) return false;
  }
  return true;
}

// LinuxCNC's interpreter reads the program: every sample is a feed move to
// its pose, in order; the brush touches down at insertion 0 before the
// first sample and rises to travel height between strokes; each stroke ends
// with its completion dwell; each character starts with an ink dip.
TEST(PlanProgram, LinuxCncReadsTheSamplesPosesInOrder) {
  const LayoutOptions layout;
  const std::vector<StrokeTrajectory> strokes = TwoCharacters();
  const RobotProgram program = MakePlanProgram(strokes, layout, "test");
  const std::vector<test::Rs274Call> calls = test::RunRs274(ToGcode(program));
  ASSERT_FALSE(calls.empty());
  std::vector<const test::Rs274Call*> moves;
  int stroke_dwells = 0, ink_dips = 0;
  for (const test::Rs274Call& c : calls) {
    if (c.name == "STRAIGHT_FEED" || c.name == "STRAIGHT_TRAVERSE") moves.push_back(&c);
    if (c.name == "DWELL" && c.args.size() == 1) {
      stroke_dwells += std::abs(c.args[0] - kStrokeEndDwellS) < 1e-9;
      ink_dips += std::abs(c.args[0] - layout.ink_dip_s) < 1e-9;
    }
  }
  EXPECT_EQ(stroke_dwells, 3);
  EXPECT_EQ(ink_dips, 2);
  int program_ends = 0;
  for (const test::Rs274Call& c : calls) program_ends += c.name == "PROGRAM_END";
  EXPECT_EQ(program_ends, 1);

  std::size_t m = 0;
  for (std::size_t n = 0; n < strokes.size(); ++n) {
    const auto& samples = strokes[n].samples;
    // Rises to travel height before the stroke.
    bool travelled = false;
    for (; m < moves.size() && !SamePose(*moves[m], ExpectedPose(samples.front(), layout)); ++m) {
      travelled = travelled || moves[m]->args[2] >= program.travel_z_mm - 1e-6;
      if (moves[m]->name == "STRAIGHT_FEED" && m + 1 < moves.size() &&
          SamePose(*moves[m + 1], ExpectedPose(samples.front(), layout))) {
        // The touch-down: insertion 0 at the first sample's inclination.
        EXPECT_NEAR(moves[m]->args[2],
                    layout.brush_length_mm * std::cos(samples.front().inclination_deg * kDeg), 1e-3)
            << "stroke " << n;
      }
    }
    EXPECT_TRUE(travelled) << "stroke " << n;
    for (std::size_t i = 0; i < samples.size(); ++i, ++m) {
      ASSERT_LT(m, moves.size()) << "stroke " << n << " sample " << i << " not found";
      EXPECT_EQ(moves[m]->name, "STRAIGHT_FEED");
      EXPECT_TRUE(SamePose(*moves[m], ExpectedPose(samples[i], layout)))
          << "stroke " << n << " sample " << i << ": x " << moves[m]->args[0] << " z "
          << moves[m]->args[2];
    }
  }
}

// The corner pause: LinuxCNC's interpreter dwells, for the planned
// seconds, right after the move to the paused sample and before any other
// move; no other sample is followed by a dwell but the strokes' completion
// markers.
TEST(PlanProgram, LinuxCncDwellsAtThePausedSamples) {
  const LayoutOptions layout;
  std::vector<StrokeTrajectory> strokes = TwoCharacters();
  strokes[0].samples[5].dwell_s = 0.8;
  strokes[2].samples[9].dwell_s = 1.5;
  const std::vector<test::Rs274Call> calls = test::RunRs274(ToGcode(MakePlanProgram(strokes, layout)));
  std::vector<std::pair<const test::Rs274Call*, double>> pauses;  // the move before, seconds
  const test::Rs274Call* last_move = nullptr;
  for (const test::Rs274Call& c : calls) {
    if (c.name == "STRAIGHT_FEED" || c.name == "STRAIGHT_TRAVERSE") last_move = &c;
    if (c.name != "DWELL" || c.args.size() != 1) continue;
    if (std::abs(c.args[0] - kStrokeEndDwellS) < 1e-9 || std::abs(c.args[0] - layout.ink_dip_s) < 1e-9) {
      continue;
    }
    pauses.emplace_back(last_move, c.args[0]);
  }
  ASSERT_EQ(pauses.size(), 2u);
  ASSERT_NE(pauses[0].first, nullptr);
  EXPECT_EQ(pauses[0].first->name, "STRAIGHT_FEED");
  EXPECT_TRUE(SamePose(*pauses[0].first, ExpectedPose(strokes[0].samples[5], layout)));
  EXPECT_NEAR(pauses[0].second, 0.8, 1e-9);
  ASSERT_NE(pauses[1].first, nullptr);
  EXPECT_TRUE(SamePose(*pauses[1].first, ExpectedPose(strokes[2].samples[9], layout)));
  EXPECT_NEAR(pauses[1].second, 1.5, 1e-9);
}

// The virtual robot's GRBL controller reads the pause's G4 P as seconds
// (GRBL 1.1) and holds the brush pressed at the paused sample: its ink
// trace has that dwell at the sample's tool point and insertion, and no
// other contact dwells.
TEST(PlanProgram, TheVirtualRobotDwellsPressedAtThePausedSample) {
  const LayoutOptions layout;
  StrokeTrajectory s = Straight(0, 0, Vec2(150, 150), 0, 21, 1.0, 4.0, 10.0, 10.0);
  s.samples[12].dwell_s = 0.6;
  std::vector<std::string> lines;
  for (const ProgramLine& line : ToProgramLines(MakePlanProgram({s}, layout))) lines.push_back(line.text);
  VirtualWritingOptions options;
  options.placement_error = false;
  const VirtualInk ink = RunOnVirtualRobot(lines, layout, options);
  EXPECT_EQ(ink.touchdowns, 1);
  std::vector<ContactSample> dwelt;
  for (const InkTrace& t : ink.traces) {
    for (const ContactSample& c : t.samples) {
      if (c.dwell_s > 0.0) dwelt.push_back(c);
    }
  }
  ASSERT_EQ(dwelt.size(), 1u);
  EXPECT_NEAR(dwelt[0].dwell_s, 0.6, 1e-9);
  EXPECT_NEAR(dwelt[0].x_mm, s.samples[12].tool.x(), 1e-3);
  EXPECT_NEAR(dwelt[0].y_mm, s.samples[12].tool.y(), 1e-3);
  EXPECT_NEAR(dwelt[0].pressure_mm, s.samples[12].pressure_mm, 1e-3);
}

// What the virtual robot makes of the pause: the paused footprint darker
// than the body (its ink condenses, brush_profile.h dwell_contrast and
// dwell_time_constant_s), its area the same: the virtual brush does not
// spread with time.
TEST(PlanProgram, TheVirtualRobotDarkensThePausedFootprintOnly) {
  const LayoutOptions layout;
  StrokeTrajectory s = Straight(0, 0, Vec2(150, 150), 0, 21, 3.0, 3.0, 10.0, 10.0);
  VirtualWritingOptions options;
  options.placement_error = false;
  RasterFrame frame;
  frame.min_x_mm = 130;
  frame.max_y_mm = 170;
  frame.px_per_mm = 10;
  frame.width_px = 60 * 10;
  frame.height_px = 40 * 10;
  const VirtualWriting plain = WriteWithVirtualRobot(MakePlanProgram({s}, layout), layout, frame, options);
  s.samples[12].dwell_s = 1.5;
  const VirtualWriting paused = WriteWithVirtualRobot(MakePlanProgram({s}, layout), layout, frame, options);
  const BrushInk ink = ShippedBrushProfile("fresh").ink;
  const double body = 255.0 * ink.body_transmittance;
  const double darkened = body * (1.0 - ink.dwell_contrast * (1.0 - std::exp(-1.5 / ink.dwell_time_constant_s)));
  const auto darkest = [](const VirtualWriting& w) {
    return *std::min_element(w.grey.begin(), w.grey.end());
  };
  EXPECT_NEAR(darkest(plain), body, 1.0);
  EXPECT_NEAR(darkest(paused), darkened, 1.0);
  EXPECT_EQ(plain.ink.pixels, paused.ink.pixels);
}

TEST(PlanProgram, BadStrokesNameTheCharacterAndTheStroke) {
  const LayoutOptions layout;
  EXPECT_THROW(MakePlanProgram({}, layout), Error);
  std::vector<StrokeTrajectory> off = TwoCharacters();
  off[1].samples[3].footprint[2] = Vec2(layout.sheet_width_mm + 1.5, 100);
  try {
    MakePlanProgram(off, layout);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("character 1 stroke 2: a footprint reaches 1.50 mm off the sheet"));
  }
  std::vector<StrokeTrajectory> empty = TwoCharacters();
  empty[2].samples.clear();
  try {
    MakePlanProgram(empty, layout);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("character 2 stroke 1: no samples planned"));
  }
  // A pressure that takes the tool point below the workspace.
  std::vector<StrokeTrajectory> deep = TwoCharacters();
  deep[0].samples[5].pressure_mm = 80.0;
  try {
    MakePlanProgram(deep, layout);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("character 1 stroke 1: waypoint 'sample 5"));
    EXPECT_THAT(e.what(), HasSubstr("outside the robot's workspace: z"));
  }
}

// Written by the virtual robot at constant (d, θ) with no placement error,
// the stroke's ink is as wide as the true brush's footprint at its widest.
TEST(PlanProgram, TheVirtualRobotsInkIsAsWideAsTheTrueFootprint) {
  const LayoutOptions layout;
  const double d = 3.0, theta = 10.0;
  const StrokeTrajectory s = Straight(0, 0, Vec2(150, 150), 0, 41, d, d, theta, theta);
  VirtualWritingOptions options;
  options.placement_error = false;
  RasterFrame frame;
  frame.min_x_mm = 130;
  frame.max_y_mm = 170;
  frame.px_per_mm = 20;
  frame.width_px = 80 * 20;
  frame.height_px = 40 * 20;
  const VirtualWriting w = WriteWithVirtualRobot(MakePlanProgram({s}, layout), layout, frame, options);
  EXPECT_EQ(w.touchdowns, 1);
  EXPECT_GT(w.lines, 41);
  const double width = TrueFootprintSize(ShippedBrushProfile("fresh"), d, theta).width_mm;
  // The column through the stroke's middle (x = 170 mm).
  const int column = static_cast<int>((170.0 - frame.min_x_mm) * frame.px_per_mm);
  int inked = 0;
  for (int r = 0; r < frame.height_px; ++r) inked += w.ink.pixels[static_cast<std::size_t>(r) * frame.width_px + column];
  EXPECT_NEAR(inked / frame.px_per_mm, width, 0.15) << "true width " << width;
}

TEST(PlanProgram, ALineTheVirtualRobotRefusesIsNamed) {
  try {
    RunOnVirtualRobot({"G21", "G90", "G1 X10 Y10 Z50 F1000", "G1 X9000"}, LayoutOptions());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("to line 4: G1 X9000"));
  }
}

// The ink's mean x over the mask, sheet frame, mm.
double MeanX(const Mask& mask) {
  double sum = 0.0;
  std::int64_t n = 0;
  for (int r = 0; r < mask.frame.height_px; ++r) {
    for (int c = 0; c < mask.frame.width_px; ++c) {
      if (mask.pixels[static_cast<std::size_t>(r) * mask.frame.width_px + c] == 0) continue;
      sum += mask.frame.SheetFromPixel(c, r).x();
      ++n;
    }
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

TEST(WritingBrush, AGivenProfileIsTheBrushThatPrints) {
  // A straight stroke travelling +y: the brush's right is +x.
  VirtualInk ink;
  InkTrace trace;
  trace.stroke = 0;
  for (int k = 0; k <= 40; ++k) {
    ContactSample s;
    s.x_mm = 100.0;
    s.y_mm = 100.0 + k;
    s.pressure_mm = 3.0;
    s.inclination_deg = 10.0;
    s.heading_deg = 90.0;
    trace.samples.push_back(s);
  }
  ink.traces.push_back(trace);
  RasterFrame frame;
  frame.min_x_mm = 80.0;
  frame.max_y_mm = 160.0;
  frame.px_per_mm = 20.0;
  frame.width_px = 800;
  frame.height_px = 1400;

  VirtualWritingOptions centred;
  centred.brush = "fresh";
  VirtualWritingOptions offset = centred;
  BrushProfile profile = LoadBrushProfile("fresh");
  profile.geometry.offset_u_mm = 0.4;
  profile.geometry.offset_u_per_pressure = 0.02;
  offset.profile = profile;
  const double truth = SidewaysOffsetMm(profile, 3.0, 10.0);
  ASSERT_NEAR(truth, 0.46, 1e-12);

  EXPECT_EQ(WritingBrush(centred).geometry.offset_u_mm, 0.0);
  EXPECT_EQ(WritingBrush(offset).geometry.offset_u_mm, 0.4);
  const Mask a = InkOnRaster(ink, frame, centred).ink;
  const Mask b = InkOnRaster(ink, frame, offset).ink;
  ASSERT_GT(a.Count(), 1000);
  // The same contact moved sideways by the brush's true offset (to one
  // pixel's accuracy of the two masks' means).
  EXPECT_NEAR(MeanX(b) - MeanX(a), truth, 0.02);
  EXPECT_NEAR(b.AreaMm2(), a.AreaMm2(), 0.02 * a.AreaMm2());
}

}  // namespace
}  // namespace brushlab
