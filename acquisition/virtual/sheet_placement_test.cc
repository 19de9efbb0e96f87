#include "acquisition/virtual/sheet_placement.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "datasets/error.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;


std::string ErrorOf(const std::string& text) {
  try {
    ParseSheetPlacement(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SheetPlacement, ParsesDxDyDeg) {
  const SheetPlacement p = ParseSheetPlacement("1.2,-0.8,0.4");
  EXPECT_EQ(p.dx_mm, 1.2);
  EXPECT_EQ(p.dy_mm, -0.8);
  EXPECT_EQ(p.turn_deg, 0.4);
  EXPECT_TRUE(ParseSheetPlacement("0,0,0").IsExact());
  EXPECT_THAT(ErrorOf("1.2,-0.8"), HasSubstr("expected DX,DY,DEG"));
  EXPECT_THAT(ErrorOf("1.2,x,0"), HasSubstr("'x' is not a number"));
  EXPECT_THAT(ErrorOf("1,2,3,4"), HasSubstr("three numbers"));
  EXPECT_THAT(ErrorOf("1,2,30"), HasSubstr("[-10, 10] deg"));
  EXPECT_THAT(ErrorOf("1,nan,0"), HasSubstr("finite"));
}

TEST(SheetPlacement, OneForAllOrOnePerSheet) {
  const SheetPlacement a{1, 0, 0}, b{0, 2, 0};
  EXPECT_TRUE(PlacementOfSheet({}, 5).IsExact());
  EXPECT_EQ(PlacementOfSheet({a}, 5).dx_mm, 1);
  EXPECT_EQ(PlacementOfSheet({a, b}, 1).dy_mm, 2);
  EXPECT_THROW(PlacementOfSheet({a, b}, 2), Error);
  EXPECT_NO_THROW(CheckPlacementsForSheets({a}, 3));
  EXPECT_NO_THROW(CheckPlacementsForSheets({a, b}, 2));
  EXPECT_THROW(CheckPlacementsForSheets({a, b}, 3), Error);
  const std::vector<SheetPlacement> parsed = ParseSheetPlacements({"1,0,0", "0,2,0"}, 2);
  ASSERT_EQ(parsed.size(), 2u);
  EXPECT_EQ(parsed[1].dy_mm, 2);
  EXPECT_THROW(ParseSheetPlacements({"1,0,0", "0,2,0"}, 3), Error);
  EXPECT_THROW(ParseSheetPlacements({"1,0"}, 3), Error);
}

// The definition, written out here: the sheet's centre lies (dx, dy) off
// in the robot frame and the sheet turns about it, so a point p of the sheet
// is at c + d + R(turn) (p - c) in the robot frame.
TEST(SheetPlacement, SheetFromRobotInvertsTheDefinition) {
  const double w = 420, h = 297;
  const SheetPlacement placement{1.2, -0.8, 0.4};
  const Rigid2 sheet_from_robot = SheetFromRobot(placement, w, h);
  const double c = std::cos(0.4 * std::numbers::pi / 180), s = std::sin(0.4 * std::numbers::pi / 180);
  for (const auto& [px, py] : {std::pair{0.0, 0.0}, {w, 0.0}, {w, h}, {0.0, h}, {210.0, 148.5},
                               {33.0, 250.0}}) {
    const double qx = w / 2 + 1.2 + c * (px - w / 2) - s * (py - h / 2);
    const double qy = h / 2 - 0.8 + s * (px - w / 2) + c * (py - h / 2);
    double x = 0, y = 0;
    sheet_from_robot.Apply(qx, qy, &x, &y);
    EXPECT_NEAR(x, px, 1e-9);
    EXPECT_NEAR(y, py, 1e-9);
  }
  // A direction drawn along the robot's +y lands 0.4 deg clockwise of the
  // sheet's +y.
  EXPECT_NEAR(sheet_from_robot.ApplyToHeading(90.0), 89.6, 1e-12);
  const Rigid2 back = sheet_from_robot.Inverse();
  double x = 0, y = 0;
  back.Apply(w / 2, h / 2, &x, &y);
  EXPECT_NEAR(x, w / 2 + 1.2, 1e-9);
  EXPECT_NEAR(y, h / 2 - 0.8, 1e-9);
}

TEST(SheetPlacement, ExactPlacementLeavesTracesBitForBit) {
  std::vector<InkTrace> traces = {{0, {{12.345678901, 98.7654321, 2.0, 10.0, 33.3, 0.0}}}};
  const std::vector<InkTrace> before = traces;
  PlaceTracesOnSheet(SheetFromRobot({}, 420, 297), &traces);
  EXPECT_EQ(traces[0].samples[0].x_mm, before[0].samples[0].x_mm);
  EXPECT_EQ(traces[0].samples[0].y_mm, before[0].samples[0].y_mm);
  EXPECT_EQ(traces[0].samples[0].heading_deg, before[0].samples[0].heading_deg);
  PlaceTracesOnSheet(SheetFromRobot({0, 0, 1.0}, 420, 297), &traces);
  EXPECT_NEAR(traces[0].samples[0].heading_deg, 32.3, 1e-12);
}

}  // namespace
}  // namespace brushlab
