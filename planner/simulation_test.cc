#include "planner/simulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "datasets/error.h"

namespace brushlab {
namespace {

// The tests' footprints are squares, not brushes: swept as the polygons they
// are (no curve through their corners).
constexpr int kPolygon = 1;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// A rectangle centred at `centre`, `length` along `direction_deg`, `width`
// across it.
Polyline2 Rectangle(const Vec2& centre, double direction_deg, double length, double width) {
  const Vec2 t(std::cos(direction_deg * kDegToRad), std::sin(direction_deg * kDegToRad));
  const Vec2 n(-t.y(), t.x());
  const double l = 0.5 * length, w = 0.5 * width;
  return {centre - l * t - w * n, centre + l * t - w * n, centre + l * t + w * n,
          centre - l * t + w * n};
}

// A square footprint of side `side` as 8 vertices (corners and edge
// midpoints), turned to `direction_deg`, centred at `centre`.
std::array<Vec2, 8> SquareFootprint(const Vec2& centre, double direction_deg, double side) {
  const Polyline2 corners = Rectangle(centre, direction_deg, side, side);
  std::array<Vec2, 8> v;
  for (int k = 0; k < 4; ++k) {
    v[2 * k] = corners[k];
    v[2 * k + 1] = 0.5 * (corners[k] + corners[(k + 1) % 4]);
  }
  return v;
}

// A stroke whose footprint, a square of side `side`, translates from
// `start` to `end` in `samples` steps; the target is `outline`.
StrokeTrajectory Sweep(const Vec2& start, const Vec2& end, double side, int samples,
                       const Polyline2& outline) {
  StrokeTrajectory s;
  s.outline = outline;
  s.median = {start, end};
  const Vec2 d = end - start;
  const double heading = std::atan2(d.y(), d.x()) / kDegToRad;
  for (int i = 0; i <= samples; ++i) {
    PlannedSample p;
    p.centre = start + d * (static_cast<double>(i) / samples);
    p.medial.point = p.centre;
    p.medial.arc_mm = d.norm() * i / samples;
    p.heading_deg = heading;
    p.footprint = SquareFootprint(p.centre, heading, side);
    s.samples.push_back(p);
  }
  return s;
}

// The rasteriser fills every pixel an edge passes through, so a region's
// area comes out larger than the polygon's by a rim along its perimeter:
// up to 3/4 of a pixel wide (half a pixel on average), mm^2.
double RimTolerance(double perimeter_mm, double px_per_mm) { return 0.75 * perimeter_mm / px_per_mm; }

RasterFrame Frame(double min_x, double max_y, double width_mm, double height_mm, double px_per_mm) {
  RasterFrame f;
  f.min_x_mm = min_x;
  f.max_y_mm = max_y;
  f.px_per_mm = px_per_mm;
  f.width_px = static_cast<int>(std::lround(width_mm * px_per_mm));
  f.height_px = static_cast<int>(std::lround(height_mm * px_per_mm));
  return f;
}

TEST(RasterFrame, RowZeroIsTheTopAndPixelsRoundTrip) {
  const RasterFrame f = Frame(10, 50, 40, 30, 4);
  const Vec2 top_left = f.SheetFromPixel(0, 0);
  EXPECT_NEAR(top_left.x(), 10.125, 1e-12);
  EXPECT_NEAR(top_left.y(), 49.875, 1e-12);
  const Vec2 bottom_right = f.SheetFromPixel(f.width_px - 1, f.height_px - 1);
  EXPECT_NEAR(bottom_right.x(), 49.875, 1e-12);
  EXPECT_NEAR(bottom_right.y(), 20.125, 1e-12);
  const Vec2 p(23.4, 31.7);
  const Vec2 q = f.PixelFromSheet(p);
  EXPECT_NEAR((f.SheetFromPixel(q.x(), q.y()) - p).norm(), 0.0, 1e-12);
}

TEST(RasterFrame, FrameForHoldsEveryOutlineWithItsMargin) {
  SimulationOptions options;
  options.px_per_mm = 5;
  options.margin_mm = 3;
  const StrokeTrajectory a = Sweep(Vec2(20, 30), Vec2(40, 30), 2, 4, Rectangle(Vec2(30, 30), 0, 24, 4));
  const StrokeTrajectory b = Sweep(Vec2(50, 60), Vec2(50, 80), 2, 4, Rectangle(Vec2(50, 70), 90, 24, 4));
  const RasterFrame f = FrameFor({a, b}, options);
  EXPECT_EQ(f.px_per_mm, 5);
  // The outlines span x 18..52, y 28..82.
  EXPECT_LE(f.min_x_mm, 18 - 3);
  EXPECT_GE(f.max_y_mm, 82 + 3);
  EXPECT_GE(f.min_x_mm + f.width_px / 5.0, 52 + 3);
  EXPECT_LE(f.max_y_mm - f.height_px / 5.0, 28 - 3);
  // Whole millimetres at most one over.
  EXPECT_GT(f.min_x_mm, 18 - 3 - 1);
  EXPECT_LT(f.max_y_mm, 82 + 3 + 1);
}

// The target of a rectangle, a turned rectangle and a rectangle with a
// hole: their areas, to the raster's resolution.
TEST(Simulation, TargetAreaIsTheOutlinesArea) {
  const RasterFrame f = Frame(0, 100, 100, 100, 20);
  StrokeTrajectory straight, turned, holed;
  straight.outline = Rectangle(Vec2(30, 20), 0, 40, 6);
  turned.outline = Rectangle(Vec2(50, 60), 37, 30, 8);
  holed.outline = Rectangle(Vec2(80, 80), 0, 20, 20);
  holed.holes = {Rectangle(Vec2(80, 80), 0, 10, 8)};
  EXPECT_NEAR(RasteriseTarget({straight}, f).AreaMm2(), 240.0, RimTolerance(92, 20));
  EXPECT_NEAR(RasteriseTarget({turned}, f).AreaMm2(), 240.0, RimTolerance(76, 20));
  EXPECT_NEAR(RasteriseTarget({holed}, f).AreaMm2(), 400.0 - 80.0, RimTolerance(80 + 36, 20));
  // The union: the hole of one stroke does not cut into another over it.
  StrokeTrajectory over_hole;
  over_hole.outline = Rectangle(Vec2(80, 80), 0, 4, 4);
  EXPECT_NEAR(RasteriseTarget({holed, over_hole}, f).AreaMm2(), 320.0 + 16.0,
              RimTolerance(80 + 36 + 16, 20));
}

// A square footprint of side w translating by L sweeps a w × (L + w)
// rectangle, whichever the direction.
TEST(Simulation, SweepOfAConstantFootprintIsTheAnalyticArea) {
  const RasterFrame f = Frame(0, 100, 100, 100, 20);
  for (double direction : {0.0, 25.0, 90.0, 143.0}) {
    const Vec2 t(std::cos(direction * kDegToRad), std::sin(direction * kDegToRad));
    const Vec2 start = Vec2(50, 50) - 15 * t, end = Vec2(50, 50) + 15 * t;
    const StrokeTrajectory s = Sweep(start, end, 4, 30, Rectangle(Vec2(50, 50), direction, 40, 6));
    const double area = RasteriseSweep({s}, f, kPolygon).AreaMm2();
    EXPECT_NEAR(area, 4.0 * (30.0 + 4.0), RimTolerance(2 * (34 + 4), 20)) << "direction " << direction;
  }
  // One sample alone is its footprint.
  StrokeTrajectory dab = Sweep(Vec2(50, 50), Vec2(60, 50), 5, 1, Rectangle(Vec2(50, 50), 0, 6, 6));
  dab.samples.pop_back();
  EXPECT_NEAR(RasteriseSweep({dab}, f, kPolygon).AreaMm2(), 25.0, RimTolerance(20, 20));
  // At four times the resolution the rim is a quarter as wide.
  const RasterFrame fine = Frame(40, 60, 20, 20, 80);
  EXPECT_NEAR(RasteriseSweep({dab}, fine, kPolygon).AreaMm2(), 25.0, RimTolerance(20, 80));
}

// Target x 10..50, y 0..6; ink a 4 mm square swept from x 15 to 35 at
// y 5: ink x 13..37, y 3..7; covered 24 × 3, outlying 24 × 1.
TEST(Simulation, CoverageFiguresOfAnOffsetSweep) {
  const RasterFrame f = Frame(0, 20, 60, 25, 20);
  const StrokeTrajectory s = Sweep(Vec2(15, 5), Vec2(35, 5), 4, 20, Rectangle(Vec2(30, 3), 0, 40, 6));
  const CoverageMetrics m =
      CompareMasks(RasteriseTarget({s}, f), RasteriseSweep({s}, f, kPolygon));
  // Perimeters: target 92, ink 56, covered 54, outlying 50, missed 98 mm.
  EXPECT_NEAR(m.target_mm2, 240.0, RimTolerance(92, 20));
  EXPECT_NEAR(m.ink_mm2, 96.0, RimTolerance(56, 20));
  EXPECT_NEAR(m.covered_mm2, 72.0, RimTolerance(54, 20));
  EXPECT_NEAR(m.outlying_mm2, 24.0, RimTolerance(50, 20));
  EXPECT_NEAR(m.missed_mm2, 168.0, RimTolerance(98, 20));
  EXPECT_NEAR(m.coverage(), 72.0 / 240.0, 0.005);
  EXPECT_NEAR(m.outlying(), 24.0 / 240.0, 0.005);
  EXPECT_NEAR(m.iou(), 72.0 / 264.0, 0.005);
  EXPECT_EQ(m.BriefReport().rfind("coverage 0.3", 0), 0u) << m.BriefReport();
}

TEST(Simulation, MasksOnDifferentRastersAreRefused) {
  Mask a, b;
  a.frame = Frame(0, 10, 10, 10, 10);
  b.frame = Frame(0, 10, 10, 10, 5);
  a.pixels.assign(100 * 100, 0);
  b.pixels.assign(50 * 50, 0);
  EXPECT_THROW(CompareMasks(a, b), Error);
  SimulationOptions options;
  options.px_per_mm = 0;
  EXPECT_THROW(options.Check(), Error);
  options.px_per_mm = 10;
  options.margin_mm = -1;
  EXPECT_THROW(options.Check(), Error);
  EXPECT_THROW(FrameFor({}, SimulationOptions()), Error);
}

TEST(Simulation, StartBodyEndAndTurnAlongTheMedialAxis) {
  // 40 mm straight, then a right angle and 20 mm more.
  StrokeTrajectory s = Sweep(Vec2(0, 0), Vec2(40, 0), 2, 40, {});
  for (int i = 1; i <= 20; ++i) {
    PlannedSample p = s.samples.back();
    p.medial.arc_mm += 1.0;
    s.samples.push_back(p);
  }
  s.median = {Vec2(0, 0), Vec2(40, 0), Vec2(40, 20)};
  PartCostOptions options;
  EXPECT_EQ(ClassifySample(s, 0, options), StrokePart::kStart);
  EXPECT_EQ(ClassifySample(s, 3, options), StrokePart::kStart);
  EXPECT_EQ(ClassifySample(s, 20, options), StrokePart::kBody);
  EXPECT_EQ(ClassifySample(s, 40, options), StrokePart::kTurn);
  EXPECT_EQ(ClassifySample(s, 38, options), StrokePart::kTurn);
  EXPECT_EQ(ClassifySample(s, 50, options), StrokePart::kBody);
  EXPECT_EQ(ClassifySample(s, 58, options), StrokePart::kEnd);
  EXPECT_EQ(StrokePartToString(StrokePart::kTurn), "turn");
}

// A hook: a turn within hook_length_mm of the stroke's end (not of a part
// another part follows), or the short last part of a split stroke.
TEST(Simulation, HooksAreTurnsNearTheEndAndShortLastParts) {
  // 40 mm straight, a right angle, 5 mm more (the hook of 竖钩).
  StrokeTrajectory hooked = Sweep(Vec2(0, 0), Vec2(40, 0), 2, 40, {});
  for (int i = 1; i <= 5; ++i) {
    PlannedSample p = hooked.samples.back();
    p.medial.arc_mm += 1.0;
    hooked.samples.push_back(p);
  }
  hooked.median = {Vec2(0, 0), Vec2(40, 0), Vec2(40, 5)};
  PartCostOptions options;
  ASSERT_EQ(ClassifySample(hooked, 40, options), StrokePart::kTurn);
  EXPECT_EQ(ClassifySamples({hooked}, options)[0][40], StrokePart::kHook);
  EXPECT_EQ(ClassifySamples({hooked}, options)[0][20], StrokePart::kBody);
  // The same stroke followed by another part of it: a turn, no hook.
  StrokeTrajectory next = Sweep(Vec2(40, 5), Vec2(40, 30), 2, 25, {});
  next.part = 1;
  const auto both = ClassifySamples({hooked, next}, options);
  EXPECT_EQ(both[0][40], StrokePart::kTurn);
  // A stroke split at its hook: the short last part is the hook, a long one is not.
  StrokeTrajectory flick = Sweep(Vec2(40, 0), Vec2(40, 5), 2, 5, {});
  flick.part = 1;
  const auto split = ClassifySamples({Sweep(Vec2(0, 0), Vec2(40, 0), 2, 40, {}), flick}, options);
  for (StrokePart p : split[1]) EXPECT_EQ(p, StrokePart::kHook);
  EXPECT_NE(split[0][20], StrokePart::kHook);
  const auto long_part = ClassifySamples({Sweep(Vec2(0, 0), Vec2(40, 0), 2, 40, {}), next}, options);
  EXPECT_EQ(long_part[1][12], StrokePart::kBody);
  EXPECT_EQ(StrokePartToString(StrokePart::kHook), "hook");
}

// The offset sweep above: its outlying ink lies along the body and both
// ends; the target's missed area beyond the sweep is split among the parts
// of the stroke nearest to it. Two crossing bars with no ink: the missed
// area inside both counts as a crossing.
TEST(Simulation, CostsAreAttributedToThePartsThatCauseThem) {
  const RasterFrame f = Frame(0, 20, 60, 25, 20);
  const StrokeTrajectory s = Sweep(Vec2(15, 5), Vec2(35, 5), 4, 20, Rectangle(Vec2(30, 3), 0, 40, 6));
  const Mask target = RasteriseTarget({s}, f), ink = RasteriseSweep({s}, f, kPolygon);
  const CoverageMetrics m = CompareMasks(target, ink);
  PartCostOptions polygon;
  polygon.footprint_curve_points = kPolygon;
  const PartCosts costs = AttributeCosts({s}, target, ink, polygon);
  ASSERT_EQ(costs.outlying_mm2.size(), 1u);
  double outlying = 0, missed = 0;
  for (int part = 0; part < kStrokeParts; ++part) {
    outlying += costs.outlying_total_mm2[part];
    missed += costs.missed_total_mm2[part];
  }
  EXPECT_NEAR(outlying, m.outlying_mm2, 1e-9);
  EXPECT_NEAR(missed + costs.missed_crossing_total_mm2, m.missed_mm2, 1e-9);
  EXPECT_EQ(costs.missed_crossing_total_mm2, 0.0);
  EXPECT_EQ(costs.outlying_total_mm2[static_cast<int>(StrokePart::kTurn)], 0.0);
  // The body (arc 4..16 mm, samples 4..16) drew last over x 17..30 (each
  // hull spans from its sample to the next), y 6..7.
  EXPECT_NEAR(costs.outlying_total_mm2[static_cast<int>(StrokePart::kBody)], 13.0, 0.5);
  // Missed beyond the end (x 37..50) lies nearest the end samples.
  EXPECT_GT(costs.missed_total_mm2[static_cast<int>(StrokePart::kEnd)], 13.0 * 6.0 * 0.9);

  const RasterFrame g = Frame(0, 60, 60, 60, 10);
  StrokeTrajectory across = Sweep(Vec2(10, 30), Vec2(50, 30), 1, 40, Rectangle(Vec2(30, 30), 0, 40, 6));
  StrokeTrajectory down = Sweep(Vec2(30, 50), Vec2(30, 10), 1, 40, Rectangle(Vec2(30, 30), 90, 40, 6));
  down.stroke = 1;
  const Mask both = RasteriseTarget({across, down}, g);
  Mask none = both;
  std::fill(none.pixels.begin(), none.pixels.end(), 0);
  const PartCosts crossing = AttributeCosts({across, down}, both, none);
  EXPECT_NEAR(crossing.missed_crossing_total_mm2, 36.0, 36.0 * 0.05);
  EXPECT_NEAR(crossing.missed_crossing_mm2[0] + crossing.missed_crossing_mm2[1], 36.0, 36.0 * 0.05);
}

TEST(Simulation, GreyImagesBecomeInkWhereDark) {
  const RasterFrame f = Frame(0, 10, 10, 10, 2);
  std::vector<std::uint8_t> grey(400, 230);
  for (int r = 5; r < 10; ++r) {
    for (int c = 2; c < 12; ++c) grey[r * 20 + c] = static_cast<std::uint8_t>(30 + c);
  }
  // 50 dark pixels at 2 px/mm: 12.5 mm^2, with Otsu's threshold or 128.
  EXPECT_EQ(MaskFromGrey(f, grey).Count(), 50);
  EXPECT_NEAR(MaskFromGrey(f, grey, 128).AreaMm2(), 12.5, 1e-12);
  // A threshold below the darkest grey finds nothing.
  EXPECT_EQ(MaskFromGrey(f, grey, 20).Count(), 0);
  EXPECT_THROW(MaskFromGrey(f, std::vector<std::uint8_t>(10, 0)), InternalError);
}

TEST(Simulation, OverlayColoursEachPixelByWhatItIs) {
  Mask target, ink;
  target.frame = ink.frame = Frame(0, 1, 4, 1, 1);
  target.pixels = {1, 1, 0, 0};
  ink.pixels = {1, 0, 1, 0};
  const std::vector<std::uint8_t> rgb = OverlayImage(target, ink);
  ASSERT_EQ(rgb.size(), 12u);
  // Covered: grey (equal channels, dark); missed: blue dominant; outlying:
  // red dominant; paper: white.
  EXPECT_TRUE(rgb[0] == rgb[1] && rgb[1] == rgb[2] && rgb[0] < 128);
  EXPECT_TRUE(rgb[5] > rgb[3] && rgb[5] > rgb[4]);
  EXPECT_TRUE(rgb[6] > rgb[7] && rgb[6] > rgb[8]);
  EXPECT_TRUE(rgb[9] == 255 && rgb[10] == 255 && rgb[11] == 255);
}

}  // namespace
}  // namespace brushlab
