#include "calibration/extraction/outline.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::DistanceToOutline;
using testing::InFrame;
using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

TEST(TraceOutline, OnTheDrawnEdgesFromSharpToSoft) {
  for (const double blur : {0.6, 1.2, 2.0, 3.0}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kOutline);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    EXPECT_EQ(run.flags.bits(), 0u) << blur << ": " << run.flags.why();
    const std::vector<Point2> truth = InFrame(d.Footprint(), run.dwell);
    const double v_tip = d.v_tip_mm - run.dwell.v_mm;
    // Off the tip's rounding (the tip model's), the points on the drawn
    // outline: the median to a few microns. Where the footprint's back
    // nears the body's side, the band of body between them narrower than
    // a few blurs, the edge is pulled outwards, by up to ~0.1 mm on a
    // blur of 2-3 px (the outward bias of vertices 2 and 8 issue 12
    // reports); elsewhere and on a sharper photo the points lie within
    // 0.05 mm.
    std::vector<double> distance;
    for (const Point2& q : run.outline.points) {
      if (q.v < v_tip + 0.6) continue;
      distance.push_back(DistanceToOutline(truth, q));
    }
    ASSERT_GT(distance.size(), 100u) << blur;
    std::sort(distance.begin(), distance.end());
    EXPECT_LT(distance[distance.size() / 2], 0.012) << blur;
    EXPECT_LT(distance.back(), blur <= 1.5 ? 0.05 : 0.2) << blur;
    EXPECT_GT(run.outline.edge_fraction, 0.9) << blur;
    EXPECT_LT(run.outline.roughness_mm, 0.015) << blur;
    EXPECT_NEAR(run.outline.edge_width_mm, 2.563 * d.EffectiveBlurPx() / d.s, 0.1 * 2.563 * d.EffectiveBlurPx() / d.s)
        << blur;
    // The tip as the contour has it: rounded inwards by the blur.
    EXPECT_GT(run.outline.v_tip_contour, v_tip - 0.02) << blur;
    EXPECT_LT(run.outline.v_tip_contour, v_tip + 0.5) << blur;
  }
}

TEST(EdgeLocator, TheStepToTheBodyBesideTheWedge) {
  SyntheticStroke d;
  d.noise = 0.005;
  const testing::StageRun run = RunStages(d, Stage::kOutline);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  const EdgeLocator locator(run.patch, run.sides, run.blur, run.levels, run.dwell, OutlineOptions());
  // On the wedge's right side half-way back (u = half x (2 - x), x = 0.5):
  // its outward normal.
  const double half = 0.5 * d.body_width_mm, back = d.v_wide_mm - d.v_tip_mm;
  const Point2 mid{d.body_u_mm + 0.75 * half, d.v_tip_mm + 0.5 * back};
  const double slope = half / back;  // du/dv there
  const double nu = 1.0, nv = -slope, g = std::hypot(nu, nv);
  // From 0.2 mm inside, along the normal (rows and columns, patch px).
  const HullSample q{run.patch.Col(mid.u - 0.2 * nu / g), run.patch.Row(mid.v - 0.2 * nv / g), nu / g, nv / g};
  const LocatedEdge l = locator.Locate(q, kNaN);
  ASSERT_TRUE(l.ok);
  EXPECT_LT(DistanceToOutline(InFrame(d.Footprint(), run.dwell), l.at), 0.01);
  // Footprint inside, body beyond, and the body's side further out.
  EXPECT_NEAR(l.fit.inside, d.dwell_level, 0.02);
  EXPECT_NEAR(l.fit.beyond, d.body_level, 0.02);
  EXPECT_TRUE(std::isfinite(l.outer));
}

TEST(OutlineCleanUp, ASpikeAndAPointOffTheOutlineGoSmoothingKeepsACircle) {
  std::vector<Point2> circle;
  for (int i = 0; i < 60; ++i) circle.push_back({std::cos(i * std::numbers::pi / 30), std::sin(i * std::numbers::pi / 30)});
  std::vector<Point2> spiky = circle;
  spiky[10] = {1.6 * spiky[10].u, 1.6 * spiky[10].v};
  const std::vector<Point2> despiked = RemoveSpikes(spiky, OutlineOptions());
  EXPECT_EQ(despiked.size(), 59u);
  // A point 0.05 mm off a smooth outline (its own deviations ~0.0005 mm):
  // beyond off_point_min_mm; its second neighbours, 0.025 mm off, stay.
  std::vector<Point2> off;
  for (int i = 0; i < 400; ++i) off.push_back({std::cos(i * std::numbers::pi / 200), std::sin(i * std::numbers::pi / 200)});
  off[100] = {1.05 * off[100].u, 1.05 * off[100].v};
  const std::vector<Point2> kept = RemoveOffPoints(off, -10.0, OutlineOptions());
  EXPECT_EQ(kept.size(), 399u);
  for (const Point2& q : kept) EXPECT_NEAR(std::hypot(q.u, q.v), 1.0, 1e-9);
  // Unless behind the tip's zone.
  EXPECT_EQ(RemoveOffPoints(off, 2.0, OutlineOptions()).size(), 400u);
  for (const Point2& q : SmoothOutline(circle)) EXPECT_NEAR(std::hypot(q.u, q.v), 1.0, 3e-3);
}

// A footprint-like outline (an ellipse, 12 x 30 mm, points 0.06 mm apart)
// whose side points over 4 mm were pulled 0.1 mm outwards: bridged, the
// curve through the measured points either side lies on the ellipse.
TEST(BridgeUnresolved, ARunPulledOutwardsIsBridgedOnTheTrueOutline) {
  const double a = 6.0, b = 15.0;
  const auto on = [&](double t) { return Point2{a * std::cos(t), b * std::sin(t)}; };
  const auto off_ellipse = [&](const Point2& q) {
    // Signed distance, to first order: (F - 1) / |grad F|, F = (u/a)^2 + (v/b)^2.
    const double f = q.u * q.u / (a * a) + q.v * q.v / (b * b);
    const double g = 2 * std::hypot(q.u / (a * a), q.v / (b * b));
    return (f - 1) / g;
  };
  std::vector<Point2> outline;
  std::vector<bool> unresolved;
  const int n = 1200;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * std::numbers::pi * i / n;
    Point2 q = on(t);
    // The run: on the side u > 0, v from -3 to 1 mm.
    const bool run = q.u > 0 && q.v > -3.0 && q.v < 1.0;
    if (run) q.u += 0.1;
    outline.push_back(q);
    unresolved.push_back(run);
  }
  const std::vector<Point2> bridged = BridgeUnresolved(outline, unresolved, 0.06, 0.5, 4);
  int in_run = 0;
  for (const Point2& q : bridged) {
    EXPECT_NEAR(off_ellipse(q), 0.0, 2e-3) << q.u << " " << q.v;
    if (q.u > 0 && q.v > -2.9 && q.v < 0.9) ++in_run;
  }
  // About one point every 0.06 mm across the 4 mm run.
  EXPECT_NEAR(in_run, 3.8 / 0.06, 3);
  // Nothing unresolved, or too little measured: unchanged.
  const std::vector<bool> none(outline.size(), false);
  EXPECT_EQ(BridgeUnresolved(outline, none, 0.06, 0.5, 4).size(), outline.size());
  std::vector<bool> most(outline.size(), true);
  for (int i = 0; i < 6; ++i) most[static_cast<std::size_t>(i)] = false;
  const std::vector<Point2> kept = BridgeUnresolved(outline, most, 0.06, 0.5, 4);
  ASSERT_EQ(kept.size(), outline.size());
  for (std::size_t i = 0; i < kept.size(); ++i) EXPECT_EQ(kept[i].u, outline[i].u);
}

// A run at a corner (a square's, its sides' directions 90 deg apart
// either side): no cubic over the chord follows the outline there; the
// points stay.
TEST(BridgeUnresolved, ARunRoundACornerKeepsItsPoints) {
  std::vector<Point2> square;
  std::vector<bool> unresolved;
  for (int side = 0; side < 4; ++side) {
    for (int i = 0; i < 100; ++i) {
      const double t = -1.0 + 0.02 * i;
      const Point2 q = side == 0 ? Point2{t, -1.0} : side == 1 ? Point2{1.0, t} : side == 2 ? Point2{-t, 1.0}
                                                                                      : Point2{-1.0, -t};
      square.push_back(q);
      unresolved.push_back(std::abs(q.u - 1.0) < 0.5 && std::abs(q.v + 1.0) < 0.5);
    }
  }
  const std::vector<Point2> bridged = BridgeUnresolved(square, unresolved, 0.02, 2.0, 4);
  ASSERT_EQ(bridged.size(), square.size());
  for (std::size_t i = 0; i < square.size(); ++i) {
    EXPECT_EQ(bridged[i].u, square[i].u);
    EXPECT_EQ(bridged[i].v, square[i].v);
  }
}

TEST(DeepestConcavity, TheNotchOfTwoOverlappingDiscs) {
  // Two unit circles 1.6 apart: they cross at (0.8, +-0.6); the notch is
  // 1 - 0.6 = 0.4 deep below the hull's bridge.
  const double t0 = std::atan2(0.6, 0.8);
  std::vector<Point2> outline;
  for (int i = 0; i <= 200; ++i) {
    const double t = t0 + (2 * std::numbers::pi - 2 * t0) * i / 200;  // the left circle, outside the right one
    outline.push_back({std::cos(t), std::sin(t)});
  }
  for (int i = 200; i >= 0; --i) outline.push_back({1.6 - outline[i].u, outline[i].v});
  EXPECT_NEAR(DeepestConcavity(outline), 0.4, 0.01);
  std::vector<Point2> circle;
  for (int i = 0; i < 100; ++i) circle.push_back({std::cos(i * std::numbers::pi / 50), std::sin(i * std::numbers::pi / 50)});
  EXPECT_LT(DeepestConcavity(circle), 1e-6);
  // Side by side across the path, their notches face the front and the
  // tip: the front's is no split tip's.
  EXPECT_NEAR(DeepestNotches(outline, 45.0).other_mm, 0.4, 0.01);
  // One behind the other along the path (a stroke drawn twice, stopping
  // short): the notches face the sides.
  std::vector<Point2> along;
  for (const Point2& q : outline) along.push_back({q.v, q.u});
  const Notches overlapping = DeepestNotches(along, 45.0);
  EXPECT_NEAR(overlapping.other_mm, 0.4, 0.01);
  EXPECT_LT(overlapping.split_tip_mm, 0.05);
}

// A split tip: two prongs at the back (-v), a V-shaped notch between them
// facing the tip; the front a half-disc. The notch is the split tip's, and
// no other notch is left.
TEST(DeepestNotches, ASplitTipsNotchFacesTheTip) {
  std::vector<Point2> outline;
  const int n = 100;
  for (int i = 0; i <= n; ++i) {  // the front, from the right side over to the left
    const double t = std::numbers::pi * i / n;
    outline.push_back({2.0 * std::cos(t), 2.0 * std::sin(t)});
  }
  const auto line = [&](Point2 a, Point2 b) {
    for (int i = 1; i <= n; ++i) outline.push_back({a.u + (b.u - a.u) * i / n, a.v + (b.v - a.v) * i / n});
  };
  // Left side down to the left prong, up into the notch, down to the right
  // prong (shorter), and up the right side.
  line({-2.0, 0.0}, {-0.8, -6.0});
  line({-0.8, -6.0}, {0.0, -4.8});
  line({0.0, -4.8}, {0.8, -5.8});
  line({0.8, -5.8}, {2.0, 0.0});
  const Notches notches = DeepestNotches(outline, 45.0);
  EXPECT_GT(notches.split_tip_mm, 0.8);
  EXPECT_LT(notches.other_mm, 0.05);
  EXPECT_GT(DeepestConcavity(outline), 0.8);
}

}  // namespace
}  // namespace brushlab::extraction
