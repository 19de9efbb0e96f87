// truth.csv of the virtual robot with every error it can make: each
// footprint relative to the true tool point and direction of travel, the
// sheet's placement, and the first version's columns where they were.

#include "acquisition/virtual/virtual_robot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {


std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  return fields;
}

TEST(VirtualRobotTruth, FootprintsRelativeToTheTrueToolPointAndTheSheetPlacement) {
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  BrushProfile centred = ShippedBrushProfile("fresh");
  BrushProfile profile = centred;
  profile.geometry.offset_u_mm = 0.1;
  profile.geometry.offset_u_per_pressure = 0.01;
  profile.geometry.offset_u_per_inclination = 0.004;
  VirtualControllerOptions options = ControllerOptionsFor(plan, profile);
  options.placement_sigma_along_mm = options.placement_sigma_across_mm = 0.0;
  options.repeatability_sigma_mm = 0.02;
  options.sheet_placements = {{1.2, -0.8, 0.4}};
  VirtualController controller(options);
  // Two strokes, vertical brush at 3 mm and leaning 20 deg at 5 mm.
  const auto num = [](double v) { return std::to_string(v); };
  const double ox = options.sheet_origin_x_mm, oy = options.sheet_origin_y_mm;
  const std::vector<std::vector<std::string>> programs = {
      {"(stroke 0: a, sheet 0)", "G0 X" + num(ox + 50) + " Y" + num(oy + 60) + " Z45 A0 B0",
       "G1 Z37 F600", "G1 Y" + num(oy + 80), "G4 P1", "G0 Z60"},
      {"(stroke 1: b, sheet 0)", "G0 X" + num(ox + 300) + " Y" + num(oy + 200) + " Z60 A0 B0",
       "G1 X" + num(ox + 320) + " F600", "G4 P1", "G0 Z60"}};
  for (const std::string& line : programs[0]) controller.ExecuteLine(line);
  for (const std::string& line : programs[1]) controller.ExecuteLine(line);  // never touches
  PhotoOptions photo;
  photo.width_px = 600;
  photo.height_px = 400;
  const test::TempDir dir;
  WriteSheetPhotosAndTruth(controller, plan.sheets, profile, photo, dir.File("photos"));

  std::ifstream in(dir.File("photos/truth.csv"));
  std::string header;
  std::getline(in, header);
  const std::vector<std::string> names = Split(header);
  // The first version's columns, in their places.
  const std::vector<std::string> first = {"stroke", "sheet", "touchdowns", "dwelt", "dwell_x_mm",
                                          "dwell_y_mm", "pressure_mm", "inclination_deg",
                                          "heading_deg", "dwell_s", "error_along_mm",
                                          "error_across_mm", "u1_mm", "v1_mm"};
  for (std::size_t k = 0; k < first.size(); ++k) EXPECT_EQ(names[k], first[k]);
  EXPECT_EQ(names[27], "v8_mm");
  std::map<std::string, std::size_t> column;
  for (std::size_t k = 0; k < names.size(); ++k) column[names[k]] = k;
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(Split(line));
  ASSERT_EQ(rows.size(), 2u);
  const auto value = [&](int row, const std::string& name) {
    EXPECT_TRUE(column.count(name)) << name;
    return std::stod(rows[static_cast<std::size_t>(row)].at(column.at(name)));
  };

  // Stroke 0: where the placement (written out) puts the commanded dwell
  // point, plus the repeatability shift it reports.
  const double w = plan.sheets[0].width_mm, h = plan.sheets[0].height_mm;
  const double c = std::cos(0.4 * std::numbers::pi / 180), s = std::sin(0.4 * std::numbers::pi / 180);
  const double qx = 50 - w / 2 - 1.2, qy = 80 - h / 2 + 0.8;
  EXPECT_NEAR(value(0, "robot_x_mm"), 50, 1e-6);
  EXPECT_NEAR(value(0, "robot_y_mm"), 80, 1e-6);
  EXPECT_NEAR(value(0, "robot_heading_deg"), 90, 1e-6);
  const double rx = value(0, "repeat_x_mm"), ry = value(0, "repeat_y_mm");
  EXPECT_GT(std::hypot(rx, ry), 0.0);
  EXPECT_LT(std::hypot(rx, ry), 0.2);
  EXPECT_NEAR(value(0, "dwell_x_mm"), w / 2 + c * qx + s * qy + rx, 1e-6);
  EXPECT_NEAR(value(0, "dwell_y_mm"), h / 2 - s * qx + c * qy + ry, 1e-6);
  EXPECT_NEAR(value(0, "heading_deg"), 89.6, 1e-6);
  EXPECT_NEAR(value(0, "sheet_dx_mm"), 1.2, 1e-12);
  EXPECT_NEAR(value(0, "sheet_dy_mm"), -0.8, 1e-12);
  EXPECT_NEAR(value(0, "sheet_turn_deg"), 0.4, 1e-12);
  // sheet_from_robot maps the commanded point to the true one (less the
  // repeatability shift).
  const double a = value(0, "sheet_from_robot_deg") * std::numbers::pi / 180;
  EXPECT_NEAR(value(0, "sheet_from_robot_deg"), -0.4, 1e-12);
  EXPECT_NEAR(std::cos(a) * 50 - std::sin(a) * 80 + value(0, "sheet_from_robot_tx_mm"),
              value(0, "dwell_x_mm") - rx, 1e-6);
  EXPECT_NEAR(std::sin(a) * 50 + std::cos(a) * 80 + value(0, "sheet_from_robot_ty_mm"),
              value(0, "dwell_y_mm") - ry, 1e-6);
  // The vertices: the centred brush's, moved by the offset to the right.
  const double d = value(0, "pressure_mm"), theta = value(0, "inclination_deg");
  EXPECT_NEAR(d, 3, 1e-6);
  const double offset = 0.1 + 0.01 * d + 0.004 * theta;
  EXPECT_NEAR(value(0, "offset_u_mm"), offset, 1e-9);
  const FootprintVertices plain = TrueVertices(centred, d, theta);
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(value(0, "u" + std::to_string(k + 1) + "_mm"), plain[k].u + offset, 1e-6) << k;
    EXPECT_NEAR(value(0, "v" + std::to_string(k + 1) + "_mm"), plain[k].v, 1e-6) << k;
  }
  // Stroke 1 never touched the paper: no dwell, no footprint.
  EXPECT_EQ(value(1, "dwelt"), 0);
  EXPECT_TRUE(std::isnan(value(1, "u1_mm")));
  EXPECT_TRUE(std::isnan(value(1, "offset_u_mm")));
}

// The controller for a layout keeps to its workspace (a move beyond it is a
// soft-limit alarm), holds the profile's brush and homes at the park
// position.
TEST(VirtualRobot, ControllerForALayoutKeepsToItsWorkspace) {
  LayoutOptions layout;
  layout.workspace_max_x_mm = 300.0;
  layout.park_x_mm = 30.0;
  layout.park_y_mm = 250.0;
  BrushProfile profile = ShippedBrushProfile("worn");
  const VirtualControllerOptions options = ControllerOptionsFor(layout, profile);
  EXPECT_EQ(options.brush_length_mm, profile.geometry.brush_length_mm);
  VirtualController inside(options);
  const auto reply = [](VirtualController& c, const std::string& line) {
    const std::vector<std::string> replies = c.ExecuteLine(line);
    return replies.empty() ? std::string() : replies.back();
  };
  EXPECT_EQ(reply(inside, "G21 G90"), "ok");
  EXPECT_EQ(reply(inside, "G0 X290 Y100 Z60"), "ok");
  EXPECT_EQ(reply(inside, "$H"), "ok");
  EXPECT_NEAR(inside.pose().x, 30.0, 1e-9);
  EXPECT_NEAR(inside.pose().y, 250.0, 1e-9);
  VirtualController outside(options);
  EXPECT_EQ(reply(outside, "G21 G90"), "ok");
  EXPECT_EQ(reply(outside, "G0 X310 Y100 Z60"), "[MSG:Reset to continue]");
  EXPECT_LT(outside.pose().x, 300.0);
}

}  // namespace
}  // namespace brushlab
