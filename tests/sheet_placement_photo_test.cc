// The virtual robot's sheet laid off and turned, seen as a camera sees it:
// the robot draws straight strokes where its machine frame says, the photo
// is taken of the paper with its markers, the markers give the homography
// (calibration/sheet_homography.h), and the ink's centre line measured
// through it must lie where the sheet's placement (its definition written
// out here, not sheet_placement.cc's code) and the brush's sideways offset
// put it.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/virtual_controller.h"
#include "acquisition/virtual/virtual_robot.h"
#include "calibration/sheet_homography.h"

namespace brushlab {
namespace {


struct Vec {
  double x = 0, y = 0;
};
Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y}; }
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y}; }
Vec operator*(double k, Vec a) { return {k * a.x, k * a.y}; }
double Cross(Vec a, Vec b) { return a.x * b.y - a.y * b.x; }
Vec Turn(Vec a, double deg) {
  const double c = std::cos(deg * std::numbers::pi / 180), s = std::sin(deg * std::numbers::pi / 180);
  return {c * a.x - s * a.y, s * a.x + c * a.y};
}
// Right of travel, seen from above.
Vec Right(Vec along) { return {along.y, -along.x}; }

// A grey photo's level at image point (x, y), bilinear.
double Sample(const Image8& image, double x, double y) {
  const int c = static_cast<int>(std::floor(x)), r = static_cast<int>(std::floor(y));
  const double fx = x - c, fy = y - r;
  const auto at = [&](int cc, int rr) {
    return static_cast<double>(image.pixels[static_cast<std::size_t>(rr) * image.width + cc]);
  };
  return (1 - fy) * ((1 - fx) * at(c, r) + fx * at(c + 1, r)) +
         fy * ((1 - fx) * at(c, r + 1) + fx * at(c + 1, r + 1));
}

struct StraightStroke {
  Vec from_in_robot, to_in_robot;
};

TEST(SheetPlacementPhoto, InkLiesWhereThePlacementAndTheOffsetPutIt) {
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  const SheetPlan& sheet = plan.sheets.at(0);
  BrushProfile profile = ShippedBrushProfile("fresh");
  profile.geometry.offset_u_mm = 0.25;
  VirtualControllerOptions options = ControllerOptionsFor(plan, profile);
  options.placement_sigma_along_mm = options.placement_sigma_across_mm = 0.0;
  const double dx = 1.2, dy = -0.8, turn_deg = 0.4;
  options.sheet_placements = {{dx, dy, turn_deg}};
  VirtualController controller(options);
  const std::vector<StraightStroke> strokes = {{{40, 60}, {100, 60}}, {{350, 150}, {350, 230}},
                                               {{300, 40}, {250, 90}}};
  const auto num = [](double v) { return std::to_string(v); };
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const Vec a = strokes[k].from_in_robot, b = strokes[k].to_in_robot;
    const double ox = options.sheet_origin_x_mm, oy = options.sheet_origin_y_mm;
    // A vertical brush 40 mm long, 2 mm deep: the tool point at z 38.
    for (const std::string& line :
         {"(stroke " + std::to_string(k) + ": test, sheet 0)",
          "G0 X" + num(ox + a.x) + " Y" + num(oy + a.y) + " Z45 A0 B0", std::string("G1 Z38 F600"),
          "G1 X" + num(ox + b.x) + " Y" + num(oy + b.y) + " F600", std::string("G4 P1"),
          std::string("G0 Z45")}) {
      controller.ExecuteLine(line);
    }
  }
  PhotoOptions photo;
  photo.color = false;
  const RenderedPhoto rendered = RenderSheetPhoto(sheet, controller.ink().at(0), profile, photo);
  const SheetHomography homography = EstimateSheetHomography(rendered.image, sheet, "sheet 0");
  ASSERT_TRUE(homography.IsUsable());

  // The placement's definition: robot = c + d + R(turn) (sheet - c).
  const Vec centre{0.5 * sheet.width_mm, 0.5 * sheet.height_mm};
  const auto sheet_from_robot = [&](Vec q) { return centre + Turn(q - centre - Vec{dx, dy}, -turn_deg); };
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const Vec a = strokes[k].from_in_robot, b = strokes[k].to_in_robot;
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    const Vec along = (1.0 / length) * (b - a);
    const Vec across = Right(along);
    // The ink's centre line as predicted: the tool path on the sheet, moved
    // 0.25 mm to the right of its (turned) travel.
    const Vec along_true = Turn(along, -turn_deg);
    const Vec on_line = sheet_from_robot(a) + 0.25 * Right(along_true);
    double predicted_sum = 0, st = 0, ss = 0, stt = 0, sts = 0;
    int n = 0;
    // Cross-sections of the body, away from the touch-down and the dwell,
    // across the path as the plan would have it (the robot frame read as the
    // sheet's): where does the ink's centre cross each?
    for (double t = 12; t <= length - 12; t += 2, ++n) {
      const Vec naive = a + t * along;
      std::vector<double> s_values, levels;
      for (double s = -3.5; s <= 3.5 + 1e-9; s += 0.02) {
        const Vec p = naive + s * across;
        double x = 0, y = 0;
        ApplyHomography(homography.image_from_sheet, p.x, p.y, &x, &y);
        s_values.push_back(s);
        levels.push_back(Sample(rendered.image, x, y));
      }
      double paper = 0;
      int outside = 0;
      for (std::size_t i = 0; i < s_values.size(); ++i) {
        if (std::abs(s_values[i]) > 3.0) paper += levels[i], ++outside;
      }
      paper /= outside;
      // The body's two edges, where the level crosses half-way between the
      // paper and the ink (linear between samples); the centre between them.
      double ink = paper;
      for (double level : levels) ink = std::min(ink, level);
      const double half = 0.5 * (paper + ink);
      double left = NAN, right = NAN;
      for (std::size_t i = 1; i < s_values.size(); ++i) {
        const double l0 = levels[i - 1] - half, l1 = levels[i] - half;
        if (l0 > 0 && l1 <= 0 && std::isnan(left)) left = s_values[i - 1] + 0.02 * l0 / (l0 - l1);
        if (l0 <= 0 && l1 > 0) right = s_values[i - 1] + 0.02 * l0 / (l0 - l1);
      }
      ASSERT_TRUE(std::isfinite(left) && std::isfinite(right)) << "stroke " << k << " t " << t;
      const double measured = 0.5 * (left + right);
      // The predicted line crosses naive + s across at s = ((on_line - naive) x e) / (across x e).
      const double predicted = Cross(on_line - naive, along_true) / Cross(across, along_true);
      EXPECT_NEAR(measured, predicted, 0.08) << "stroke " << k << " t " << t;
      predicted_sum += std::abs(predicted);
      const double r = measured - predicted;
      st += t, ss += r, stt += t * t, sts += t * r;
    }
    // On average along the stroke (each cross-section sees the paper's
    // texture and the ink's unevenness).
    EXPECT_NEAR(ss / n, 0.0, 0.02) << "stroke " << k;
    // The placement is far from negligible here: the test could fail.
    EXPECT_GT(predicted_sum / n, 0.4) << "stroke " << k;
    // The residual's slope along the stroke: the ink turned as the sheet is.
    const double slope = (n * sts - st * ss) / (n * stt - st * st);
    EXPECT_LT(std::abs(std::atan(slope) * 180 / std::numbers::pi), 0.03) << "stroke " << k;
  }
}

}  // namespace
}  // namespace brushlab
