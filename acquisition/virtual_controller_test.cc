#include "acquisition/virtual_controller.h"

#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/kinematics.h"

namespace brushlab {
namespace {

std::string Reply(VirtualController& c, const std::string& line) {
  const ControllerReaction r = c.OnLine(line);
  return r.replies.empty() ? "" : r.replies.front();
}

TEST(VirtualController, SpeaksGrbl) {
  VirtualController c({});
  EXPECT_EQ(Reply(c, "G21 G90 G94"), "ok");
  EXPECT_EQ(Reply(c, "(just a comment)"), "ok");
  EXPECT_EQ(Reply(c, "G1 X10 Y10 Z50"), "error:22");  // no feed yet
  EXPECT_EQ(Reply(c, "G1 X10 Y10 Z50 F600"), "ok");
  EXPECT_NEAR(c.pose().x, 10, 1e-12);
  EXPECT_EQ(Reply(c, "G0 X9999"), "error:15");  // beyond travel
  EXPECT_NEAR(c.pose().x, 10, 1e-12);
  EXPECT_EQ(Reply(c, "G0 A80"), "error:15");  // beyond the head's tilt
  EXPECT_EQ(Reply(c, "G20"), "error:20");  // inches are not for this machine
  EXPECT_EQ(Reply(c, "Q1"), "error:20");
  EXPECT_EQ(Reply(c, "G1 X1 X2"), "error:25");
  EXPECT_EQ(Reply(c, "$Q"), "error:3");
  EXPECT_EQ(Reply(c, "$H"), "ok");
  EXPECT_EQ(c.OnRealtime('?').value().rfind("<Idle|MPos:", 0), 0u);
  c.OnRealtime('!');
  EXPECT_EQ(c.OnRealtime('?').value().rfind("<Hold", 0), 0u);
  c.OnRealtime('~');
  EXPECT_EQ(c.OnRealtime('\x18').value().rfind("Grbl", 0), 0u);
}

TEST(VirtualController, MachineTimeFollowsFeedAndDwell) {
  VirtualController c({});
  Reply(c, "G0 X100 Y100 Z50");
  ControllerReaction r = c.OnLine("G1 X160 F600");  // 60 mm at 600 mm/min
  EXPECT_NEAR(r.busy_s, 6.0, 1e-9);
  r = c.OnLine("G4 P2.5");
  EXPECT_NEAR(r.busy_s, 2.5, 1e-9);
  r = c.OnLine("G93 G1 X170 F30");  // inverse time: 1/30 min
  EXPECT_NEAR(r.busy_s, 2.0, 1e-9);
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
  VirtualController c(options);
  EXPECT_EQ(Reply(c, "G21"), "ok");
  EXPECT_EQ(Reply(c, "G21"), "error:20");
  EXPECT_EQ(Reply(c, "G21"), "ok");
  EXPECT_TRUE(c.OnLine("G21").drop_connection);
  EXPECT_EQ(Reply(c, "G21"), "ok");
}

}  // namespace
}  // namespace brushlab
