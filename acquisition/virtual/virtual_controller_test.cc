#include "acquisition/virtual/virtual_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "acquisition/kinematics.h"

namespace brushlab {
namespace {


// The controller's answer to `line` (its last line: messages come first).
std::string Reply(VirtualController& c, const std::string& line) {
  const std::vector<std::string> replies = c.ExecuteLine(line);
  return replies.empty() ? "" : replies.back();
}

std::vector<std::string> Lines(const std::string& output) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t end; (end = output.find("\r\n", start)) != std::string::npos; start = end + 2) {
    if (end > start) lines.push_back(output.substr(start, end - start));
  }
  return lines;
}

std::string Status(VirtualController& c) {
  c.Receive("?");
  const std::vector<std::string> lines = Lines(c.TakeOutput());
  return lines.empty() ? "" : lines.back();
}

// Error numbers as GRBL 1.1's interface document lists them.
TEST(VirtualController, SpeaksGrbl) {
  VirtualController c({});
  EXPECT_EQ(Reply(c, "G21 G90 G94"), "ok");
  EXPECT_EQ(Reply(c, "(just a comment)"), "ok");
  EXPECT_EQ(Reply(c, ""), "ok");
  EXPECT_EQ(Reply(c, "G1 X10 Y10 Z50"), "error:22");  // no feed yet
  EXPECT_EQ(Reply(c, "G1 X10 Y10 Z50 F600"), "ok");
  EXPECT_NEAR(c.pose().x, 10, 1e-12);
  EXPECT_EQ(Reply(c, "X12"), "ok");  // the motion mode is modal
  EXPECT_NEAR(c.pose().x, 12, 1e-12);
  EXPECT_EQ(Reply(c, "Q1"), "error:20");
  EXPECT_EQ(Reply(c, "G1 X1 X2"), "error:25");
  EXPECT_EQ(Reply(c, "G0 G1 X1"), "error:21");
  EXPECT_EQ(Reply(c, "G4"), "error:28");
  EXPECT_EQ(Reply(c, "G1 F-5"), "error:4");
  EXPECT_EQ(Reply(c, "X"), "error:2");
  EXPECT_EQ(Reply(c, "1"), "error:1");
  EXPECT_EQ(Reply(c, "$Q"), "error:3");
  EXPECT_EQ(Reply(c, "G1 X1 Y2 Z3 A4 B5 C6 F600 (" + std::string(100, 'c') + ")"), "ok");
  EXPECT_EQ(Reply(c, "G1 X1.000000000000 Y2.000000000000 Z3.000000000000 A4.0000000000000 "
                     "B5.000000000000 F600.00000"),
            "error:11");  // over 79 characters without spaces
  EXPECT_EQ(Reply(c, "$H"), "ok");
  EXPECT_EQ(Status(c).rfind("<Idle|MPos:", 0), 0u);
  EXPECT_NE(Status(c).find("|Bf:15,128|"), std::string::npos) << Status(c);
  const std::vector<std::string> info = c.ExecuteLine("$I");
  ASSERT_EQ(info.size(), 3u);
  EXPECT_EQ(info[1], "[OPT:V,15,128]");
  c.Receive("!");
  EXPECT_EQ(Status(c).rfind("<Hold:0", 0), 0u);
  c.Receive("~");
  EXPECT_EQ(Status(c).rfind("<Idle", 0), 0u);
  c.Receive("\x18");
  const std::vector<std::string> reset = Lines(c.TakeOutput());
  ASSERT_EQ(reset.size(), 1u);  // at a standstill: no alarm
  EXPECT_EQ(reset[0], VirtualController::Greeting());
}

// Soft limits (GRBL $20): a target beyond travel halts the machine and
// raises ALARM:2; nothing runs until a reset, then G-code is locked until $X.
TEST(VirtualController, SoftLimitAlarmAndUnlock) {
  VirtualController c({});
  EXPECT_EQ(Reply(c, "G0 X9999"), "[MSG:Reset to continue]");
  EXPECT_EQ(Status(c).rfind("<Alarm", 0), 0u);
  EXPECT_TRUE(c.ExecuteLine("G0 X10").empty());  // not even read
  c.Receive("\x18");
  const std::vector<std::string> reset = Lines(c.TakeOutput());
  ASSERT_EQ(reset.size(), 2u);
  EXPECT_EQ(reset[1], "[MSG:'$H'|'$X' to unlock]");
  EXPECT_EQ(Reply(c, "G0 X10"), "error:9");
  EXPECT_EQ(Reply(c, "$X"), "ok");
  EXPECT_EQ(Reply(c, "G0 X10 Y10 Z50"), "ok");
  EXPECT_NEAR(c.pose().x, 10, 1e-12);
  EXPECT_EQ(Reply(c, "G0 A80"), "[MSG:Reset to continue]");  // beyond the head's tilt
  EXPECT_NEAR(c.pose().a, 0, 1e-12);
}

// GRBL answers `ok` when a line is in the planner, not when it has run; a
// line that finds the planner full waits, and what follows it stays in the
// receive buffer, which drops what overflows.
TEST(VirtualController, OkOnParseAndBoundedBuffers) {
  VirtualControllerOptions o;
  o.planner_blocks = 4;
  VirtualController c(o);
  c.Receive("G1 X10 Y10 Z50 F600\n");
  c.Receive("G1 X20\nG1 X30\nG1 X40\n");
  EXPECT_EQ(Lines(c.TakeOutput()), std::vector<std::string>(4, "ok"));
  c.Receive("G1 X50\n");  // the planner is full: no answer yet
  EXPECT_TRUE(c.TakeOutput().empty());
  EXPECT_EQ(c.blocks_queued(), 4);
  const std::string waiting = "G1 X60\n";
  c.Receive(waiting);
  EXPECT_NE(Status(c).find("|Bf:0," + std::to_string(128 - waiting.size()) + "|"),
            std::string::npos);
  // 127 bytes fit in a 128-byte ring; the rest is lost.
  c.Receive(std::string(200, ' '));
  EXPECT_EQ(c.stats().rx_bytes_dropped, static_cast<std::int64_t>(200 - (127 - waiting.size())));
  // The first block (from the home position to X10 Y10 Z50) runs; then the
  // waiting line goes in and is answered.
  c.Advance(30.0);
  EXPECT_FALSE(Lines(c.TakeOutput()).empty());
  EXPECT_EQ(c.stats().max_blocks_queued, 4);
}

// Machine time: the programmed feed with acceleration, a dwell's P, and
// the `ok` of a dwell only once it is over.
TEST(VirtualController, MachineTimeFollowsFeedAccelerationAndDwell) {
  VirtualControllerOptions o;
  o.acceleration_mm_per_s2 = 500;
  VirtualController c(o);
  Reply(c, "G0 X100 Y100 Z50");
  const double start = c.stats().machine_time_s;
  c.Receive("G1 X160 F600\n");  // 60 mm at 10 mm/s: 6 s + 10/500 s
  EXPECT_EQ(Lines(c.TakeOutput()), std::vector<std::string>{"ok"});
  while (c.blocks_queued() > 0) c.Advance(0.01);
  EXPECT_NEAR(c.stats().machine_time_s - start, 6.02, 0.02);
  c.Receive("G4 P2.5\n");
  c.Advance(2.4);
  EXPECT_TRUE(c.TakeOutput().empty());
  c.Advance(0.2);
  EXPECT_EQ(Lines(c.TakeOutput()), std::vector<std::string>{"ok"});
  // Inverse time: F30 is 1/30 min.
  c.Receive("G93 G1 X170 F30\n");
  const double before = c.stats().machine_time_s;
  while (c.blocks_queued() > 0) c.Advance(0.01);
  EXPECT_NEAR(c.stats().machine_time_s - before, 2.0 + 5.0 / 500, 0.02);
}

// Feed hold brakes at the acceleration (Hold:1, then Hold:0), cycle start
// resumes; a soft reset in motion raises ALARM:3.
TEST(VirtualController, FeedHoldResumeAndResetInMotion) {
  VirtualControllerOptions o;
  o.acceleration_mm_per_s2 = 100;
  VirtualController c(o);
  Reply(c, "G0 X100 Y100 Z50");
  c.Receive("G1 X200 F1200\n");  // 20 mm/s
  c.Advance(1.0);
  EXPECT_EQ(Status(c).rfind("<Run", 0), 0u);
  c.Receive("!");
  const double at = c.pose().x;
  c.Advance(0.05);
  EXPECT_EQ(Status(c).rfind("<Hold:1", 0), 0u);
  c.Advance(1.0);
  EXPECT_EQ(Status(c).rfind("<Hold:0", 0), 0u);
  // It stopped within the braking distance v²/2a = 2 mm.
  EXPECT_NEAR(c.pose().x - at, 2.0, 0.05);
  c.Receive("~");
  c.Advance(0.5);
  EXPECT_EQ(Status(c).rfind("<Run", 0), 0u);
  c.Receive("\x18");
  const std::vector<std::string> reset = Lines(c.TakeOutput());
  ASSERT_EQ(reset.size(), 3u);
  EXPECT_EQ(reset[0], "ALARM:3");
  EXPECT_EQ(reset[1], VirtualController::Greeting());
  EXPECT_EQ(c.blocks_queued(), 0);
  EXPECT_EQ(Reply(c, "G0 X10"), "error:9");
}

// Starvation is the brush standing on the paper with the planner empty and
// more motion to come: a sender that keeps the planner filled never causes
// it, not even where a corner stops the machine; one that sends the next
// segment only after the machine has run the last one causes it at every
// segment, for as long as it waits; one that keeps a block or two queued
// never empties the planner but slows the brush; a planner that runs empty
// before a dwell is not starved.
TEST(VirtualController, StarvesOnlyWhenThePlannerRunsEmptyBeforeMoreMotion) {
  const RollPitch ab = RollPitchFor(10, 0);
  const double pressed = ToolPointZ(2, 10, 40);
  const auto pressed_down = [&](VirtualController& c) {
    Reply(c, "(stroke 0: test, sheet 0)");
    Reply(c, "G0 X100 Y100 Z" + std::to_string(pressed + 20) + " A" +
                 std::to_string(ab.roll_deg) + " B" + std::to_string(ab.pitch_deg));
    // Queued, not run: the segments that follow join it in the planner.
    c.Receive("G1 Z" + std::to_string(pressed) + " F600\n");
  };
  VirtualControllerOptions o;
  o.brush_length_mm = 40;
  {
    // Filled, with a reversal half-way (junction speed 0: a full stop).
    VirtualController c(o);
    pressed_down(c);
    for (int i = 1; i <= 60; ++i) {
      const double x = 100 + 0.5 * (i <= 30 ? i : 60 - i);
      c.Receive("G1 X" + std::to_string(x) + " F3600\n");
      while (c.blocks_queued() >= 15) c.Advance(0.001);
    }
    c.Receive("G4 P1\n");
    c.RunUntilIdle();
    EXPECT_GT(c.stats().brush_down_s, 0.3);
    EXPECT_EQ(c.stats().starved_moments, 0);
    EXPECT_EQ(c.stats().starved_s, 0.0);
    EXPECT_EQ(c.stats().slowed_blocks, 0);
  }
  {
    // The next segment sent as the one before starts: the planner never
    // runs empty, but with 1 mm ahead at most the brush cannot reach its
    // 60 mm/s (sqrt(2 * 500 * 1) = 31.6 mm/s).
    VirtualController c(o);
    pressed_down(c);
    for (int i = 1; i <= 40; ++i) {
      c.Receive("G1 X" + std::to_string(100 + 0.5 * i) + " F3600\n");
      while (c.blocks_queued() >= 2) c.Advance(0.001);
    }
    c.Receive("G4 P1\n");
    c.RunUntilIdle();
    EXPECT_EQ(c.stats().starved_moments, 0);
    EXPECT_GE(c.stats().slowed_blocks, 1);
    // 20 mm at no more than 31.6 mm/s instead of 60: 0.63 s instead of 0.33.
    EXPECT_GT(c.stats().slowed_s, 0.25);
    EXPECT_GT(c.stats().brush_down_s, 20.0 / 31.7);
  }
  {
    // Each segment sent 20 ms after the machine ran the one before.
    VirtualController c(o);
    pressed_down(c);
    const int segments = 20;
    for (int i = 1; i <= segments; ++i) {
      c.Receive("G1 X" + std::to_string(100 + 0.5 * i) + " F3600\n");
      while (c.blocks_queued() > 0) c.Advance(0.001);
      c.Advance(0.020);
    }
    c.Receive("G4 P1\n");
    c.RunUntilIdle();
    // The first segment joined the plunge; every later one waited 20 ms
    // (and the rest of the millisecond in which the one before ended).
    EXPECT_EQ(c.stats().starved_moments, segments - 1);
    EXPECT_GE(c.stats().starved_s, (segments - 1) * 0.020 - 1e-9);
    EXPECT_LE(c.stats().starved_s, (segments - 1) * 0.021 + 1e-9);
  }
  {
    // Empty before the stroke's dwell: the program stops there anyway.
    VirtualController c(o);
    pressed_down(c);
    c.Receive("G1 X101 F3600\n");
    c.Advance(3.0);
    EXPECT_EQ(c.blocks_queued(), 0);
    c.Receive("G4 P1\n");
    c.RunUntilIdle();
    EXPECT_EQ(c.stats().starved_moments, 0);
  }
}

// A block that ends inside a time step hands the rest of the step on: 200
// segments of 0.5 mm take the time of one 100 mm move (nearly straight
// segments join at full speed), not a step more each.
TEST(VirtualController, ShortBlocksTakeTheirTimeNotWholeSteps) {
  const auto run = [](int segments) {
    VirtualControllerOptions o;
    VirtualController c(o);
    Reply(c, "G1 X10 Y10 Z50 F3600");
    c.Receive("G4 P0\n");
    c.RunUntilIdle();
    const double start = c.stats().machine_time_s;
    for (int i = 1; i <= segments; ++i) {
      c.Receive("G1 X" + std::to_string(10 + 100.0 * i / segments) + "\n");
      while (c.blocks_queued() >= 15) c.Advance(0.001);
    }
    c.Receive("G4 P0\n");
    while (!c.Idle()) c.Advance(0.001);
    return c.stats().machine_time_s - start;
  };
  // 100 mm at 60 mm/s with 500 mm/s²: 100/60 + 60/500 s.
  const double expected = 100.0 / 60.0 + 60.0 / 500.0;
  EXPECT_NEAR(run(1), expected, 0.003);
  EXPECT_NEAR(run(200), expected, 0.003);
}

// The brush inks where its tip goes below the paper, with the pressure and
// inclination of kinematics.h; stroke comments attribute the ink.
TEST(VirtualController, InksWhereTheTipIsBelowThePaper) {
  VirtualControllerOptions options;
  options.brush_length_mm = 40;
  VirtualController c(options);
  const double theta = 20;
  const RollPitch ab = RollPitchFor(theta, 90);
  const double x = 140, y0 = 150, y1 = 200;
  const double touch = ToolPointZ(0, theta, 40), pressed = ToolPointZ(4, theta, 40);
  auto f = [](double v) { return std::to_string(v); };
  EXPECT_EQ(Reply(c, "(stroke 7: inclination 20 deg, pressure 4 mm, sheet 1)"), "ok");
  Reply(c, "G0 X" + f(x) + " Y" + f(y0) + " Z" + f(touch + 10) + " A" + f(ab.roll_deg) + " B" +
               f(ab.pitch_deg));
  Reply(c, "G1 Z" + f(touch) + " F300");
  EXPECT_TRUE(c.ink().empty());  // touching, not pressing
  Reply(c, "G1 Y" + f(y1) + " Z" + f(pressed) + " F600");
  Reply(c, "G4 P3");
  Reply(c, "G0 Z" + f(touch + 10));
  ASSERT_EQ(c.ink().count(1), 1u);
  const auto& traces = c.ink().at(1);
  ASSERT_EQ(traces.size(), 1u);
  EXPECT_EQ(traces[0].stroke, 7);
  // The sample the brush dwelt at.
  const ContactSample* dwell = nullptr;
  for (const ContactSample& s : traces[0].samples) {
    if (s.dwell_s > 0) dwell = &s;
  }
  ASSERT_NE(dwell, nullptr);
  EXPECT_NEAR(dwell->pressure_mm, 4, 1e-6);
  EXPECT_NEAR(dwell->inclination_deg, theta, 1e-9);
  EXPECT_NEAR(dwell->heading_deg, 90, 1e-9);
  EXPECT_NEAR(dwell->x_mm, x - options.sheet_origin_x_mm, 1e-9);
  EXPECT_NEAR(dwell->y_mm, y1 - options.sheet_origin_y_mm, 1e-9);
  EXPECT_NEAR(dwell->dwell_s, 3, 1e-12);
  // Pressure rises along the stroke, then falls as the brush lifts.
  EXPECT_LT(traces[0].samples.front().pressure_mm, 0.5);
  EXPECT_LT(traces[0].samples.back().pressure_mm, 0.5);
  const DrawnStroke& drawn = c.strokes().at(7);
  EXPECT_EQ(drawn.touchdowns, 1);
  EXPECT_TRUE(drawn.dwelt);
  EXPECT_NEAR(drawn.pressure_mm, 4, 1e-6);
  // Off the sheet (the ink well), contact leaves nothing.
  Reply(c, "G0 X10 Y200");
  Reply(c, "G1 Z" + f(pressed) + " F300");
  EXPECT_EQ(c.ink().at(1).size(), 1u);
  EXPECT_EQ(c.TouchdownsOf(7), 1);
}

TEST(VirtualController, PlacementErrorMovesTheWholeStroke) {
  VirtualControllerOptions options;
  options.placement_sigma_along_mm = 0.5;
  options.placement_sigma_across_mm = 0.5;
  VirtualController c(options);
  // Travel along +y with the handle leaning that way: along = +y, across
  // (right of travel) = +x.
  const RollPitch ab = RollPitchFor(10, 90);
  const double pressed = ToolPointZ(1, 10, options.brush_length_mm);
  Reply(c, "(stroke 0: x, sheet 0)");
  Reply(c, "G0 X100 Y100 Z50 A" + std::to_string(ab.roll_deg) + " B0");
  Reply(c, "G1 Z" + std::to_string(pressed) + " F300");
  Reply(c, "G1 Y120 F600");
  Reply(c, "G4 P1");
  const DrawnStroke& drawn = c.strokes().at(0);
  // The true dwell position differs from the commanded one by the error.
  EXPECT_NEAR(drawn.dwell_x_mm - (100 - options.sheet_origin_x_mm), drawn.error_across_mm, 1e-9);
  EXPECT_NEAR(drawn.dwell_y_mm - (120 - options.sheet_origin_y_mm), drawn.error_along_mm, 1e-9);
  EXPECT_GT(std::hypot(drawn.error_along_mm, drawn.error_across_mm), 0.0);
}

TEST(VirtualController, FaultsFireOnce) {
  VirtualControllerOptions options;
  options.error_at_line = 2;
  options.drop_at_line = 4;
  options.garble_at_line = 6;
  options.cut_status_at_line = 7;
  options.hard_limit_at_line = 8;
  VirtualController c(options);
  EXPECT_EQ(Reply(c, "G21"), "ok");
  EXPECT_EQ(Reply(c, "G21"), "error:20");
  EXPECT_EQ(Reply(c, "G21"), "ok");
  EXPECT_TRUE(c.ExecuteLine("G21").empty());
  EXPECT_TRUE(c.TakeDropRequest());
  EXPECT_FALSE(c.TakeDropRequest());
  EXPECT_EQ(Reply(c, "G21"), "ok");
  EXPECT_EQ(Reply(c, "G21"), "o k");
  EXPECT_EQ(Reply(c, "G21"), "ok");
  const std::string cut = Status(c);
  EXPECT_EQ(cut.front(), '<');
  EXPECT_NE(cut.back(), '>');
  EXPECT_EQ(Status(c).back(), '>');
  const std::vector<std::string> limit = c.ExecuteLine("G21");
  ASSERT_EQ(limit.size(), 2u);
  EXPECT_EQ(limit[0], "ALARM:1");
}

// A short vertical-brush stroke at robot-frame (x, y) (machine = sheet
// origin + robot), 2 mm deep, drawn along +y for 4 mm, then a dwell.
void DrawShortStroke(VirtualController& c, int stroke, double x, double y) {
  const VirtualControllerOptions& o = c.options();
  const auto num = [](double v) { return std::to_string(v); };
  Reply(c, "(stroke " + std::to_string(stroke) + ": test, sheet 0)");
  Reply(c, "G0 X" + num(o.sheet_origin_x_mm + x) + " Y" + num(o.sheet_origin_y_mm + y - 4) +
               " Z45 A0 B0");
  Reply(c, "G1 Z38 F600");
  Reply(c, "G1 Y" + num(o.sheet_origin_y_mm + y) + " F600");
  Reply(c, "G4 P0.5");
  Reply(c, "G0 Z45");
}

// The ink's dwell sample of every stroke (where the footprint is printed).
std::map<int, ContactSample> DwellSamples(const VirtualController& c) {
  std::map<int, ContactSample> dwell;
  for (const InkTrace& t : c.ink().at(0)) {
    for (const ContactSample& s : t.samples) {
      if (s.dwell_s > 0) dwell[t.stroke] = s;
    }
  }
  return dwell;
}

// The robot's repeatability: the printed dwell positions scatter about the
// commanded ones by sigma per axis, each stroke on its own.
TEST(VirtualController, RepeatabilitySpreadMatchesSigma) {
  VirtualControllerOptions o;
  o.repeatability_sigma_mm = 0.05;
  o.seed = 7;
  VirtualController c(o);
  const int n = 400;
  for (int k = 0; k < n; ++k) DrawShortStroke(c, k, 20 + 9.0 * (k % 40), 20 + 12.0 * (k / 40));
  const std::map<int, ContactSample> dwell = DwellSamples(c);
  ASSERT_EQ(dwell.size(), static_cast<std::size_t>(n));
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (const auto& [k, s] : dwell) {
    const double ex = s.x_mm - (20 + 9.0 * (k % 40)), ey = s.y_mm - (20 + 12.0 * (k / 40));
    sx += ex, sy += ey, sxx += ex * ex, syy += ey * ey, sxy += ex * ey;
    EXPECT_NEAR(c.strokes().at(k).repeat_x_mm, ex, 1e-9);
  }
  const double mx = sx / n, my = sy / n;
  const double std_x = std::sqrt(sxx / n - mx * mx), std_y = std::sqrt(syy / n - my * my);
  // n = 400: the sample deviation's relative error is 1/sqrt(2n) = 3.5 %;
  // the mean's 0.0025 mm.
  EXPECT_NEAR(std_x, 0.05, 0.15 * 0.05);
  EXPECT_NEAR(std_y, 0.05, 0.15 * 0.05);
  EXPECT_NEAR(mx, 0.0, 0.01);
  EXPECT_NEAR(my, 0.0, 0.01);
  EXPECT_LT(std::abs(sxy / n - mx * my) / (std_x * std_y), 0.2);  // independent axes

  // Without it, every stroke lands where commanded.
  VirtualController exact(VirtualControllerOptions{});
  DrawShortStroke(exact, 0, 100, 100);
  EXPECT_NEAR(DwellSamples(exact).at(0).x_mm, 100, 1e-9);
  EXPECT_NEAR(DwellSamples(exact).at(0).y_mm, 100, 1e-9);
}

// A tilted brush turning through a block (the program turns A/B from one
// direction of travel to the next while it moves, as a planned curve does):
// the footprint's tip, L sin(theta) behind the tool point along its
// heading, lies under the brush's own tip (the tool point less L along the
// axis of the pose, A/B interpolated here along the block) at every ink
// sample, and its heading turns with the lean; a footprint turned at once
// to each move's direction puts its tip millimetres beside the brush's.
TEST(VirtualController, FootprintTurnsWithTheLean) {
  const double theta = 15, length = 40;
  const RollPitch from = RollPitchFor(theta, 90), to = RollPitchFor(theta, 30);
  const double x0 = 150, y0 = 160, x1 = 155, y1 = 160 + 5 * std::sqrt(3.0);
  struct Figures {
    double worst_tip_mm = 0;
    double mid_heading_deg = 0;
  };
  const auto draw = [&](bool follow_lean) {
    VirtualControllerOptions options;
    options.brush_length_mm = length;
    options.follow_lean = follow_lean;
    VirtualController c(options);
    auto f = [](double v) { return std::to_string(v); };
    const auto pose = [&](double x, double y, double z, const RollPitch& ab) {
      return " X" + f(x) + " Y" + f(y) + " Z" + f(z) + " A" + f(ab.roll_deg) + " B" +
             f(ab.pitch_deg);
    };
    const double pressed = ToolPointZ(3, theta, length);
    EXPECT_EQ(Reply(c, "(stroke 0: a curve, sheet 0)"), "ok");
    Reply(c, "G0" + pose(x0, 150, pressed + 10, from));
    Reply(c, "G1" + pose(x0, 150, pressed, from) + " F300");
    Reply(c, "G1" + pose(x0, y0, pressed, from) + " F600");
    // 10 mm heading 60 deg while the lean turns from 90 to 30 deg.
    Reply(c, "G1" + pose(x1, y1, pressed, to));
    Reply(c, "G0 Z" + f(pressed + 10));
    Figures out;
    double mid_gap = 1e9;
    for (const ContactSample& s : c.ink().at(0).at(0).samples) {
      const double x = s.x_mm + options.sheet_origin_x_mm, y = s.y_mm + options.sheet_origin_y_mm;
      if (y <= y0 + 1e-9) continue;
      const double t = std::hypot(x - x0, y - y0) / 10.0;
      const Axis3 axis = BrushAxis({from.roll_deg + t * (to.roll_deg - from.roll_deg),
                                    from.pitch_deg + t * (to.pitch_deg - from.pitch_deg)});
      const double h = s.heading_deg * std::numbers::pi / 180;
      const double behind = length * std::sin(s.inclination_deg * std::numbers::pi / 180);
      out.worst_tip_mm = std::max(out.worst_tip_mm,
                                  std::hypot(x - behind * std::cos(h) - (x - length * axis.x),
                                             y - behind * std::sin(h) - (y - length * axis.y)));
      if (std::abs(t - 0.5) < mid_gap) {
        mid_gap = std::abs(t - 0.5);
        out.mid_heading_deg = s.heading_deg;
      }
    }
    return out;
  };
  const Figures lean = draw(true);
  EXPECT_LT(lean.worst_tip_mm, 1e-3);
  EXPECT_GT(lean.mid_heading_deg, 50);
  EXPECT_LT(lean.mid_heading_deg, 70);
  // Turned to the move: at the block's start the lean still points 90 deg,
  // the footprint 60 deg, its tip 10.4 mm * 30 deg away.
  const Figures travel = draw(false);
  EXPECT_GT(travel.worst_tip_mm, 4.0);
  EXPECT_NEAR(travel.mid_heading_deg, 60, 1e-6);
}

// A sheet laid off and turned: the ink lands, in the sheet's frame, where
// the placement's definition (sheet_placement.h, written out here) puts the
// commanded point, and the direction of travel turns with it.
TEST(VirtualController, InkLandsOnTheSheetAsItLies) {
  VirtualControllerOptions o;
  o.sheet_placements = {{1.2, -0.8, 0.4}, {-2.0, 1.0, -1.0}};
  VirtualController c(o);
  const double w = o.sheet_width_mm, h = o.sheet_height_mm;
  const double turn = 0.4 * std::numbers::pi / 180, cs = std::cos(turn), sn = std::sin(turn);
  const std::vector<std::pair<double, double>> at = {{30, 40}, {380, 260}, {210, 150}};
  for (std::size_t k = 0; k < at.size(); ++k) DrawShortStroke(c, static_cast<int>(k), at[k].first, at[k].second);
  const std::map<int, ContactSample> dwell = DwellSamples(c);
  for (std::size_t k = 0; k < at.size(); ++k) {
    // p = c + R(-turn) (q - c - d)
    const double qx = at[k].first - w / 2 - 1.2, qy = at[k].second - h / 2 + 0.8;
    const ContactSample& s = dwell.at(static_cast<int>(k));
    EXPECT_NEAR(s.x_mm, w / 2 + cs * qx + sn * qy, 1e-9) << k;
    EXPECT_NEAR(s.y_mm, h / 2 - sn * qx + cs * qy, 1e-9) << k;
    EXPECT_NEAR(s.heading_deg, 89.6, 1e-9) << k;
    const DrawnStroke& drawn = c.strokes().at(static_cast<int>(k));
    EXPECT_NEAR(drawn.robot_x_mm, at[k].first, 1e-9);
    EXPECT_NEAR(drawn.robot_y_mm, at[k].second, 1e-9);
    EXPECT_NEAR(drawn.robot_heading_deg, 90, 1e-9);
    EXPECT_NEAR(drawn.dwell_x_mm, s.x_mm, 1e-12);
  }
  EXPECT_NEAR(c.SheetFromRobotOf(1).angle_deg, 1.0, 1e-12);
}

}  // namespace
}  // namespace brushlab
