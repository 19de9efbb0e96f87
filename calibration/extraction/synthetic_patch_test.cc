// The stage tests' drawn patches against their own description: levels
// where the shapes are, the footprint's outline, the blur's width, and the
// distance helper on hand-computed cases.

#include "calibration/extraction/synthetic_patch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace brushlab::extraction::testing {
namespace {

float At(const Patch& p, double u, double v) {
  return p.r.at<float>(static_cast<int>(std::lround(p.Row(v))), static_cast<int>(std::lround(p.Col(u))));
}

TEST(SyntheticPatch, LevelsAreThoseDrawn) {
  SyntheticStroke stroke;
  const Patch p = DrawPatch(stroke);
  EXPECT_EQ(p.s, stroke.s);
  // Pixel centres from (u_min, v_min) to (u_max, v_max), both included.
  EXPECT_EQ(p.r.cols, 20 * 16 + 1);
  EXPECT_EQ(p.r.rows, 30 * 16 + 1);
  EXPECT_EQ(p.U(0), stroke.u_min);
  EXPECT_EQ(p.V(p.r.rows - 1), stroke.v_max);
  // Far from any edge (several blur widths), noise off: the levels drawn.
  EXPECT_NEAR(At(p, 12.0, -15.0), 1.0, 0.01) << "paper";
  EXPECT_NEAR(At(p, stroke.body_u_mm, -12.0), stroke.body_level, 0.01) << "body";
  EXPECT_NEAR(At(p, stroke.body_u_mm, stroke.v_wide_mm), stroke.dwell_level, 0.01) << "footprint";
  EXPECT_NEAR(At(p, stroke.reference_offset_mm + 3.0, stroke.reference_v_mm), stroke.reference_level, 0.02)
      << "reference line";
  // Without the reference line, paper there.
  stroke.reference = false;
  EXPECT_NEAR(At(DrawPatch(stroke), stroke.reference_offset_mm + 3.0, stroke.reference_v_mm), 1.0, 0.01);
}

TEST(SyntheticPatch, NoiseHasTheStandardDeviationAsked) {
  SyntheticStroke stroke;
  stroke.draw_stroke = false;
  stroke.reference = false;
  stroke.noise = 0.05;
  const Patch p = DrawPatch(stroke);
  cv::Scalar mean, deviation;
  cv::meanStdDev(p.r, mean, deviation);
  EXPECT_NEAR(mean[0], 1.0, 0.005);
  EXPECT_NEAR(deviation[0], 0.05, 0.005);
}

TEST(SyntheticPatch, TheFootprintsOutlineIsTheOneDescribed) {
  const SyntheticStroke stroke;
  const std::vector<Point2> outline = stroke.Footprint(64);
  ASSERT_FALSE(outline.empty());
  // The tip first, on the body's centre line.
  EXPECT_NEAR(outline[0].u, stroke.body_u_mm, 1e-9);
  EXPECT_NEAR(outline[0].v, stroke.v_tip_mm, 1e-9);
  double u_lo = 1e9, u_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  for (const Point2& q : outline) {
    u_lo = std::min(u_lo, q.u), u_hi = std::max(u_hi, q.u);
    v_lo = std::min(v_lo, q.v), v_hi = std::max(v_hi, q.v);
  }
  EXPECT_NEAR(u_hi - u_lo, stroke.body_width_mm, 1e-6) << "widest: the body's width";
  EXPECT_NEAR(v_lo, stroke.v_tip_mm, 1e-9);
  EXPECT_NEAR(v_hi, stroke.v_wide_mm + stroke.front_mm, 1e-3) << "the front's half-ellipse";
  EXPECT_NEAR(stroke.EffectiveBlurPx(), std::sqrt(1.2 * 1.2 + 1.0 / 12.0), 1e-12);
  // The planned stroke runs from the body's start to the dwell point (the
  // frame's origin).
  const PlannedStroke planned = stroke.Stroke();
  EXPECT_EQ(planned.length_mm, -stroke.v_start_mm);
}

TEST(DistanceToOutline, IsTheDistanceToTheNearestEdge) {
  const std::vector<Point2> square = {{0, 0}, {4, 0}, {4, 2}, {0, 2}};
  EXPECT_NEAR(DistanceToOutline(square, {2, 1}), 1.0, 1e-12);    // inside, nearest the long sides
  EXPECT_NEAR(DistanceToOutline(square, {7, 6}), 5.0, 1e-12);    // beyond the corner (4, 2)
  EXPECT_NEAR(DistanceToOutline(square, {-0.5, 1}), 0.5, 1e-12);
  EXPECT_NEAR(DistanceToOutline(square, {4, 1}), 0.0, 1e-12);    // on the closing edge's neighbour
  EXPECT_NEAR(DistanceToOutline(square, {0, 1.5}), 0.0, 1e-12);  // on the closing edge
}

}  // namespace
}  // namespace brushlab::extraction::testing
