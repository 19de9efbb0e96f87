#include "planner/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/brush_profile.h"
#include "acquisition/virtual_brush.h"
#include "datasets/error.h"
#include "modeling/footprint_model.h"
#include "planner/plan_program.h"
#include "planner/simulation.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// A model fitted on the virtual robot's true fresh brush over the default
// grid (no noise): the truth is no polynomial, so the model errs a little.
const FootprintModel& TrueBrushModel() {
  static const FootprintModel model = [] {
    FootprintData data = test::PlanPoints(test::DefaultPlan());
    test::SynthesizeVirtualBrush("fresh", &data);
    return FitFootprintModel(data, FitOptions());
  }();
  return model;
}

// A stroke of known width: a long rectangle along `direction`, the median
// on its centre line, ends inset by `inset`.
CharacterStroke Bar(const Vec2& start, double direction_deg, double length, double width,
                    double inset) {
  const double a = direction_deg * 3.14159265358979 / 180.0;
  const Vec2 t(std::cos(a), std::sin(a)), n(-t.y(), t.x());
  CharacterStroke s;
  s.outline = {start - 0.5 * width * n, start + length * t - 0.5 * width * n,
               start + length * t + 0.5 * width * n, start + 0.5 * width * n};
  s.median = {start + inset * t, start + (length - inset) * t};
  return s;
}

TEST(MedialAxis, ChordsOfABar) {
  const CharacterStroke bar = Bar(Vec2(100, 100), 30, 60, 6, 5);
  const auto samples = SampleMedialAxis(bar.median, bar.outline);
  ASSERT_EQ(samples.size(), 101u);
  for (const MedialSample& s : samples) {
    EXPECT_NEAR(s.width_mm(), 6.0, 1e-9);
    EXPECT_NEAR(s.left_mm, 3.0, 1e-9);
    EXPECT_NEAR(std::atan2(s.tangent.y(), s.tangent.x()) * 180 / 3.14159265358979, 30.0, 1e-6);
  }
  EXPECT_NEAR(samples.back().arc_mm, 50.0, 1e-9);
}

TEST(Geometry, SignedDistance) {
  const Polyline2 square = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 10), Vec2(0, 10)};
  EXPECT_NEAR(SignedDistanceToPolygon(Vec2(5, 5), square), -5.0, 1e-12);
  EXPECT_NEAR(SignedDistanceToPolygon(Vec2(13, 14), square), 5.0, 1e-12);
  EXPECT_TRUE(InsidePolygon(Vec2(1, 9), square));
  EXPECT_FALSE(InsidePolygon(Vec2(-1, 9), square));
}

// Width matching against the truth: along a bar of constant width, the
// true brush's footprint at the planned (d, θ) is as wide as the bar.
TEST(WidthMatching, TrueFootprintWidthMatchesStrokeWidth) {
  const BrushProfile fresh = ShippedBrushProfile("fresh");
  for (double width : {2.5, 4.0, 6.0, 8.0}) {
    PlannerOptions options;
    options.method = PlannerMethod::kWidth;
    const StrokeTrajectory t = PlanStroke(Bar(Vec2(50, 50), -20, 80, width, 6), TrueBrushModel(), options);
    ASSERT_GT(t.samples.size(), 100u);
    for (std::size_t i = 2; i < t.samples.size(); ++i) {
      const PlannedSample& s = t.samples[i];
      EXPECT_GE(s.inclination_deg, 5.0);
      EXPECT_LE(s.inclination_deg, 20.0);
      EXPECT_GE(s.pressure_mm, 0.0);
      const FootprintVertices truth = TrueVertices(fresh, s.pressure_mm, s.inclination_deg);
      EXPECT_NEAR(FootprintWidth(truth), width, 0.1) << "width " << width << " sample " << i;
    }
  }
}

// The improved methods never leave a footprint vertex further outside than
// width matching does, and the default one keeps every vertex inside.
TEST(Improvement, ShrinksOutlyingFootprints) {
  const CharacterStroke bar = Bar(Vec2(50, 50), 10, 60, 5, 1);
  PlannerOptions width, paper, inside;
  width.method = PlannerMethod::kWidth;
  paper.method = PlannerMethod::kPaper;
  const StrokeTrajectory w = PlanStroke(bar, TrueBrushModel(), width);
  const StrokeTrajectory p = PlanStroke(bar, TrueBrushModel(), paper);
  const StrokeTrajectory b = PlanStroke(bar, TrueBrushModel(), inside);
  ASSERT_GT(w.outside, 0);
  double worst_w = 0, worst_p = 0, worst_b = 0;
  for (std::size_t i = 0; i < w.samples.size(); ++i) {
    worst_w = std::max(worst_w, w.samples[i].outside_mm);
    worst_p = std::max(worst_p, p.samples[i].outside_mm);
    // At d = 0 the footprint cannot shrink further: its tip may still trail
    // out of a stroke whose medial axis starts close to the end.
    if (b.samples[i].pressure_mm > 0.0) worst_b = std::max(worst_b, b.samples[i].outside_mm);
    EXPECT_LE(p.samples[i].outside_mm, w.samples[i].outside_mm + 1e-9);
  }
  EXPECT_LT(worst_p, worst_w);
  EXPECT_LE(worst_b, inside.inside_tolerance_mm + 1e-9);
  EXPECT_LE(b.outside, 2);
}

}  // namespace
}  // namespace brushlab
