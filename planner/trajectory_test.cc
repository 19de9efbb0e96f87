#include "planner/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"
#include "modeling/footprint_model.h"
#include "planner/plan_program.h"
#include "planner/simulation.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// A stroke of known width: a long rectangle along `direction`, the median
// on its centre line, ends inset by `inset`.
CharacterStroke Bar(const Vec2& start, double direction_deg, double length, double width,
                    double inset) {
  const double a = direction_deg * std::numbers::pi / 180.0;
  const Vec2 t(std::cos(a), std::sin(a)), n(-t.y(), t.x());
  CharacterStroke s;
  s.outline = {start - 0.5 * width * n, start + length * t - 0.5 * width * n,
               start + length * t + 0.5 * width * n, start + 0.5 * width * n};
  s.median = {start + inset * t, start + (length - inset) * t};
  return s;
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
    const StrokeTrajectory t = PlanStroke(Bar(Vec2(50, 50), -20, 80, width, 6), test::FreshBrushModel(), options);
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
// width matching does, and the default one keeps every vertex inside: to
// inside_tolerance_mm along the body, to end_inside_tolerance_mm near the
// ends (the distances measured against the rectangle itself).
TEST(Improvement, ShrinksOutlyingFootprints) {
  const Vec2 start(50, 50);
  const double direction_deg = 10, length = 60, half_width = 2.5, inset = 1;
  const CharacterStroke bar = Bar(start, direction_deg, length, 2 * half_width, inset);
  PlannerOptions width, paper, inside;
  width.method = PlannerMethod::kWidth;
  paper.method = PlannerMethod::kPaper;
  const StrokeTrajectory w = PlanStroke(bar, test::FreshBrushModel(), width);
  const StrokeTrajectory p = PlanStroke(bar, test::FreshBrushModel(), paper);
  const StrokeTrajectory b = PlanStroke(bar, test::FreshBrushModel(), inside);
  ASSERT_GT(w.outside, 0);
  double worst_w = 0, worst_p = 0;
  for (std::size_t i = 0; i < w.samples.size(); ++i) {
    worst_w = std::max(worst_w, w.samples[i].outside_mm);
    worst_p = std::max(worst_p, p.samples[i].outside_mm);
    EXPECT_LE(p.samples[i].outside_mm, w.samples[i].outside_mm + 1e-9);
  }
  EXPECT_LT(worst_p, worst_w);

  const double a = direction_deg * std::numbers::pi / 180.0;
  const Vec2 t(std::cos(a), std::sin(a)), n(-t.y(), t.x());
  // Distance of p outside the rectangle, from its own sides.
  const auto outside_bar = [&](const Vec2& q) {
    const double along = (q - start).dot(t), across = std::abs((q - start).dot(n));
    return std::hypot(std::max({-along, along - length, 0.0}), std::max(across - half_width, 0.0));
  };
  // At the smallest pressure allowed (the model's smallest trained one)
  // the footprint cannot shrink further: its tip may still trail out of a
  // stroke whose medial axis starts close to the end.
  const double floor_mm = PlannerSearchBounds(test::FreshBrushModel(), inside).min_pressure_mm;
  int body = 0;
  for (const PlannedSample& s : b.samples) {
    if (s.pressure_mm <= floor_mm + 1e-9) continue;
    double worst = 0;
    for (const Vec2& v : s.footprint) worst = std::max(worst, outside_bar(v));
    EXPECT_LE(worst, inside.end_inside_tolerance_mm + 1e-6);
    // Further than end_tolerance_length_mm from the given median's ends is
    // the body whatever the extension into the caps added.
    const double along = (s.medial.point - start).dot(t);
    if (along > inset + inside.end_tolerance_length_mm &&
        along < length - inset - inside.end_tolerance_length_mm) {
      ++body;
      EXPECT_LE(worst, inside.inside_tolerance_mm + 1e-6) << "along " << along;
    }
  }
  EXPECT_GT(body, 80);
  EXPECT_LE(b.outside, 8);
}

// The true brush paints the curve through its vertices, not their polygon:
// along the body of a bar, its true outline at the planned (d, θ), placed
// at the tool point along the heading, stands out of the bar by little more
// than the tolerance when the planner holds the curve inside (the default),
// and further when it holds the vertices alone.
TEST(Improvement, HoldsTheTrueOutlineInside) {
  const BrushProfile fresh = ShippedBrushProfile("fresh");
  const Vec2 start(50, 50);
  const double direction_deg = -15, length = 60, half_width = 2.5, inset = 1;
  const CharacterStroke bar = Bar(start, direction_deg, length, 2 * half_width, inset);
  const double a = direction_deg * std::numbers::pi / 180.0;
  const Vec2 t(std::cos(a), std::sin(a)), n(-t.y(), t.x());
  const auto worst_body = [&](int curve_points) {
    PlannerOptions options;
    options.inside_curve_points = curve_points;
    const StrokeTrajectory b = PlanStroke(bar, test::FreshBrushModel(), options);
    double worst = 0;
    for (const PlannedSample& s : b.samples) {
      const double along = (s.medial.point - start).dot(t);
      if (along < inset + options.end_tolerance_length_mm ||
          along > length - inset - options.end_tolerance_length_mm) {
        continue;
      }
      const double h = s.heading_deg * std::numbers::pi / 180.0;
      const Vec2 forward(std::cos(h), std::sin(h)), right(std::sin(h), -std::cos(h));
      for (const Point2& p : FootprintOutline(fresh, s.pressure_mm, s.inclination_deg, 256)) {
        const Vec2 q = s.tool + p.u * right + p.v * forward;
        worst = std::max(worst, std::abs((q - start).dot(n)) - half_width);
      }
    }
    return worst;
  };
  const double curve = worst_body(PlannerOptions().inside_curve_points), vertices = worst_body(1);
  EXPECT_LT(curve, PlannerOptions().inside_tolerance_mm + 0.05);
  EXPECT_LT(curve, vertices - 0.03);
}

// A stroke narrower than the footprint at the model's smallest trained
// pressure: bounded, no sample leaves the training range (and the footprints
// stick out, counted); reported, the planner extrapolates below it and flags
// exactly the samples whose (d, θ) the training range does not contain.
TEST(TrainingRange, BoundedOrReportedPerSample) {
  const FootprintModel& model = test::FreshBrushModel();
  const CharacterStroke bar = Bar(Vec2(50, 50), 0, 40, 1.2, 2);
  PlannerOptions bound;
  const StrokeTrajectory b = PlanStroke(bar, model, bound);
  EXPECT_EQ(b.out_of_range, 0);
  for (const PlannedSample& s : b.samples) {
    EXPECT_GE(s.pressure_mm, model.pressure_range_mm().min);
    EXPECT_FALSE(s.out_of_range);
  }
  EXPECT_GT(b.outside, 0);

  PlannerOptions report;
  report.range_policy = RangePolicy::kReport;
  const StrokeTrajectory r = PlanStroke(bar, model, report);
  int expected = 0;
  for (const PlannedSample& s : r.samples) {
    const bool outside = !model.pressure_range_mm().Contains(s.pressure_mm) ||
                         !model.inclination_range_deg().Contains(s.inclination_deg);
    EXPECT_EQ(s.out_of_range, outside) << "d " << s.pressure_mm;
    expected += outside;
  }
  EXPECT_GT(expected, static_cast<int>(r.samples.size()) / 2);
  EXPECT_EQ(r.out_of_range, expected);
  EXPECT_EQ(CountOutOfRange({b, r}).out_of_range, expected);
}

TEST(TrainingRange, BoundsThatMissTheTrainingRangeAreAnError) {
  PlannerOptions options;
  options.min_inclination_deg = 60.0;
  options.max_inclination_deg = 70.0;
  try {
    PlanStroke(Bar(Vec2(50, 50), 0, 40, 4, 2), test::FreshBrushModel(), options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not meet the model's training range"),
              std::string::npos)
        << e.what();
  }
}

// 横折 as the image input gives it: the medial axis a dense path (a
// skeleton's), a width at each of its points, 6 mm along the horizontal leg
// and 5 mm down the vertical one. It is cut at the corner with its widths:
// each part's samples carry their own leg's width. The cut lies at the first
// point whose turn within +-3 mm exceeds 60 deg: on a dense path 1 mm ahead
// of the corner, within the window.
TEST(SharpTurns, AStrokeFromAnImageIsCutWithItsWidths) {
  CharacterStroke s;
  s.outline = {Vec2(20, 77), Vec2(57, 77), Vec2(57, 40), Vec2(63, 40), Vec2(63, 83), Vec2(20, 83)};
  for (double x = 22.0; x < 60.0; x += 0.5) {
    s.median.push_back(Vec2(x, 80));
    s.median_width.push_back(6.0);
  }
  for (double y = 80.0; y >= 42.0; y -= 0.5) {
    s.median.push_back(Vec2(60, y));
    s.median_width.push_back(5.0);
  }
  const std::vector<std::size_t> cuts = SharpTurnCuts(s.median, 60.0, 3.0);
  ASSERT_EQ(cuts.size(), 3u);
  EXPECT_EQ(cuts.front(), 0u);
  EXPECT_EQ(cuts.back(), s.median.size() - 1);
  EXPECT_LT((s.median[cuts[1]] - Vec2(60, 80)).norm(), 1.5);

  Character character;
  character.strokes = {s};
  PlannerOptions options;
  options.extend_ends_mm = 0.0;
  const std::vector<StrokeTrajectory> parts = PlanCharacters({character}, test::FreshBrushModel(), options);
  ASSERT_EQ(parts.size(), 2u);
  const auto width_at = [](const StrokeTrajectory& part, double fraction) {
    return part.samples[static_cast<std::size_t>(fraction * (part.samples.size() - 1))].medial.width_mm();
  };
  EXPECT_NEAR(width_at(parts[0], 0.5), 6.0, 1e-9);
  EXPECT_NEAR(width_at(parts[1], 0.5), 5.0, 1e-9);
  EXPECT_LT(parts[0].samples.front().medial.point.x(), 30.0);
  EXPECT_LT(parts[1].samples.back().medial.point.y(), 50.0);

  options.split_image_strokes = false;
  EXPECT_EQ(PlanCharacters({character}, test::FreshBrushModel(), options).size(), 1u);
}

}  // namespace
}  // namespace brushlab
