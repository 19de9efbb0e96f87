#include "planner/medial_axis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "datasets/error.h"

namespace brushlab {
namespace {

// A bar of known width: a rectangle along `direction_deg`, the median on
// its centre line, its ends inset by `inset` mm.
struct Bar {
  Polyline2 outline;
  Polyline2 median;
};

Bar MakeBar(const Vec2& start, double direction_deg, double length, double width, double inset) {
  const double a = direction_deg * std::numbers::pi / 180.0;
  const Vec2 t(std::cos(a), std::sin(a)), n(-t.y(), t.x());
  Bar bar;
  bar.outline = {start - 0.5 * width * n, start + length * t - 0.5 * width * n,
                 start + length * t + 0.5 * width * n, start + 0.5 * width * n};
  bar.median = {start + inset * t, start + (length - inset) * t};
  return bar;
}

TEST(MedialAxis, ChordsOfABarAreItsWidthAtEverySample) {
  const Bar bar = MakeBar(Vec2(100, 100), 30, 60, 6, 5);
  const auto samples = SampleMedialAxis(bar.median, bar.outline);
  // 50 mm at the default 0.5 mm step, both ends included.
  ASSERT_EQ(samples.size(), 101u);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const MedialSample& s = samples[i];
    EXPECT_NEAR(s.arc_mm, 0.5 * i, 1e-9);
    EXPECT_NEAR(s.width_mm(), 6.0, 1e-9);
    EXPECT_NEAR(s.left_mm, 3.0, 1e-9);
    EXPECT_NEAR(s.right_mm, 3.0, 1e-9);
    EXPECT_NEAR(std::atan2(s.tangent.y(), s.tangent.x()) * 180 / std::numbers::pi, 30.0, 1e-6);
    EXPECT_NEAR((s.chord_midpoint() - s.point).norm(), 0.0, 1e-9);
  }
  EXPECT_NEAR((samples.front().point - bar.median.front()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((samples.back().point - bar.median.back()).norm(), 0.0, 1e-12);
}

// A median 1 mm to the left of a 10 mm rectangle's centre line: 4 mm to the
// left edge, 6 mm to the right, and the chord's midpoint on the centre line.
TEST(MedialAxis, AnOffCentreMedianHasUnequalSidesAndTheTrueMidpoint) {
  const Polyline2 rectangle = {Vec2(0, 0), Vec2(40, 0), Vec2(40, 10), Vec2(0, 10)};
  const Polyline2 median = {Vec2(5, 6), Vec2(35, 6)};
  MedialAxisOptions options;
  options.step_mm = 1.0;
  const auto samples = SampleMedialAxis(median, rectangle, options);
  ASSERT_EQ(samples.size(), 31u);
  for (const MedialSample& s : samples) {
    EXPECT_NEAR(s.left_mm, 4.0, 1e-9);
    EXPECT_NEAR(s.right_mm, 6.0, 1e-9);
    EXPECT_NEAR(s.chord_midpoint().y(), 5.0, 1e-9);
    EXPECT_NEAR(s.chord_midpoint().x(), s.point.x(), 1e-9);
  }
}

// An L-shaped median: away from the corner the tangent is the leg's
// direction; within half the tangent window of the corner it is the chord
// across it (45° for equal legs at the corner itself).
TEST(MedialAxis, TangentIsTheSmoothedChordAroundACorner) {
  const Polyline2 outline = {Vec2(-5, -5), Vec2(25, -5), Vec2(25, 25), Vec2(-5, 25)};
  const Polyline2 median = {Vec2(0, 0), Vec2(20, 0), Vec2(20, 20)};
  MedialAxisOptions options;
  options.step_mm = 1.0;
  options.tangent_window_mm = 4.0;
  const auto samples = SampleMedialAxis(median, outline, options);
  ASSERT_EQ(samples.size(), 41u);
  EXPECT_NEAR(samples[10].tangent.x(), 1.0, 1e-9);
  EXPECT_NEAR(samples[30].tangent.y(), 1.0, 1e-9);
  const Vec2 at_corner = samples[20].tangent;
  EXPECT_NEAR(at_corner.x(), std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(at_corner.y(), std::sqrt(0.5), 1e-9);
}

// Widths given per median point are interpolated along the arc and split
// evenly about the medial axis; the outline is not consulted.
TEST(MedialAxis, GivenWidthsAreInterpolatedAndCentred) {
  const Polyline2 median = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 10)};
  MedialAxisOptions options;
  options.step_mm = 2.5;
  const auto samples = SampleMedialAxis(median, /*outline=*/{}, options, {2.0, 4.0, 8.0});
  ASSERT_EQ(samples.size(), 9u);
  const double expected[] = {2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0};
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_NEAR(samples[i].width_mm(), expected[i], 1e-9) << "sample " << i;
    EXPECT_NEAR(samples[i].left_mm, samples[i].right_mm, 1e-12);
  }
}

// A hole beside the medial axis (the counter of 口): the chord ends at the
// hole's outline on that side.
TEST(MedialAxis, ChordsEndAtAHole) {
  const Polyline2 outline = {Vec2(0, 0), Vec2(30, 0), Vec2(30, 20), Vec2(0, 20)};
  const Polyline2 hole = {Vec2(10, 8), Vec2(20, 8), Vec2(20, 15), Vec2(10, 15)};
  const Polyline2 median = {Vec2(2, 4), Vec2(28, 4)};
  MedialAxisOptions options;
  options.step_mm = 1.0;
  const auto samples = SampleMedialAxis(median, outline, options, {}, {hole});
  for (const MedialSample& s : samples) {
    // At x = 10 and 20 the ray meets the hole's corner.
    const bool under_hole = s.point.x() >= 10.0 - 1e-9 && s.point.x() <= 20.0 + 1e-9;
    EXPECT_NEAR(s.left_mm, under_hole ? 4.0 : 16.0, 1e-9) << "x " << s.point.x();
    EXPECT_NEAR(s.right_mm, 4.0, 1e-9);
  }
}

TEST(RayToPolygon, DistanceToTheFirstCrossingOrInfinity) {
  const Polyline2 square = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 10), Vec2(0, 10)};
  EXPECT_NEAR(RayToPolygon(Vec2(3, 5), Vec2::UnitX(), square), 7.0, 1e-12);
  EXPECT_NEAR(RayToPolygon(Vec2(3, 5), -Vec2::UnitX(), square), 3.0, 1e-12);
  const Vec2 diagonal = Vec2(1, 1).normalized();
  EXPECT_NEAR(RayToPolygon(Vec2(5, 5), diagonal, square), 5.0 * std::sqrt(2.0), 1e-9);
  // From outside, towards the square: its near side; away from it: none.
  EXPECT_NEAR(RayToPolygon(Vec2(-4, 5), Vec2::UnitX(), square), 4.0, 1e-12);
  EXPECT_EQ(RayToPolygon(Vec2(-4, 5), -Vec2::UnitX(), square),
            std::numeric_limits<double>::infinity());
  const Polyline2 hole = {Vec2(6, 4), Vec2(8, 4), Vec2(8, 6), Vec2(6, 6)};
  EXPECT_NEAR(RayToRegion(Vec2(3, 5), Vec2::UnitX(), square, {hole}), 3.0, 1e-12);
  EXPECT_NEAR(RayToRegion(Vec2(3, 5), -Vec2::UnitX(), square, {hole}), 3.0, 1e-12);
}

TEST(MedialAxis, BadInputIsRefused) {
  const Bar bar = MakeBar(Vec2(0, 0), 0, 20, 4, 2);
  MedialAxisOptions zero_step;
  zero_step.step_mm = 0.0;
  EXPECT_THROW(SampleMedialAxis(bar.median, bar.outline, zero_step), Error);
  MedialAxisOptions negative_window;
  negative_window.tangent_window_mm = -1.0;
  EXPECT_THROW(negative_window.Check(), Error);
  MedialAxisOptions nan_step;
  nan_step.step_mm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(nan_step.Check(), Error);
  EXPECT_THROW(SampleMedialAxis({Vec2(1, 1)}, bar.outline), InternalError);
  EXPECT_THROW(SampleMedialAxis(bar.median, bar.outline, {}, {1.0, 2.0, 3.0}), InternalError);
}

}  // namespace
}  // namespace brushlab
