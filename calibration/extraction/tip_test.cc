#include "calibration/extraction/tip.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calibration/extraction/common.h"
#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::InFrame;
using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

TEST(ModelTip, TheSharpWedgesApexFromItsRoundedOutline) {
  for (const double blur : {0.6, 1.5, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kShape);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    const Point2 apex{d.body_u_mm - run.dwell.u_origin_mm, d.v_tip_mm - run.dwell.v_mm};
    const Point2 rounded = *Rearmost(run.outline.points);
    const Point2 modelled = run.shape.vertices[0];
    // The rounded contour's tip lies inside the apex by about a blur; the
    // model gives it back, fully on a sharp photo, partly on a soft one.
    EXPECT_GT(rounded.v - apex.v, 0.05) << blur;
    EXPECT_NEAR(modelled.v, apex.v, blur <= 1.5 ? 0.04 : 0.15) << blur;
    EXPECT_NEAR(modelled.u, apex.u, 0.03) << blur;
    EXPECT_LT(std::abs(modelled.v - apex.v), std::abs(rounded.v - apex.v)) << blur;
  }
}

TEST(SidesCrossingSe, TheSpreadOfWhereNoisySidesMeet) {
  // Two straight sides of a wedge (apex at v = 0, half-slope 0.3) measured
  // with noise from v = 0.6 to 1.8 mm, fitted by quadratics and
  // extrapolated to where they meet, many times: the formula's standard
  // error against the crossings' own spread (the noise white: one point
  // per independent error).
  const double noise = 0.01, slope = 0.3;
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0.0, noise);
  std::vector<double> crossings;
  double predicted = 0.0;
  const int runs = 400;
  for (int run = 0; run < runs; ++run) {
    TipSide side[2];
    cv::Matx33d normal[2] = {cv::Matx33d::zeros(), cv::Matx33d::zeros()};
    double residual_var[2] = {0.0, 0.0};
    for (int i = 0; i < 2; ++i) {
      const double sign = i == 0 ? -1.0 : 1.0;
      cv::Vec3d b(0, 0, 0);
      for (double v = 0.6; v <= 1.8; v += 0.02) {
        const cv::Vec3d f(1, v, v * v);
        normal[i] += f * f.t();
        b += f * (sign * slope * v + gauss(rng));
      }
      const cv::Vec3d c = normal[i].solve(b, cv::DECOMP_CHOLESKY);
      for (int k = 0; k < 3; ++k) side[i].c[k] = c[k];
    }
    // Where they meet, by bisection on [-1, 0.6].
    double lo = -1.0, hi = 0.6;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (side[1].At(mid) - side[0].At(mid) > 0 ? hi : lo) = mid;
    }
    crossings.push_back(0.5 * (lo + hi));
    predicted += SidesCrossingSe(side[0], side[1], normal, residual_var, noise, 1.0, 0.5 * (lo + hi)) / runs;
  }
  double mean = 0.0, var = 0.0;
  for (double v : crossings) mean += v / runs;
  for (double v : crossings) var += (v - mean) * (v - mean) / (runs - 1);
  // The extrapolation's spread is several times a point's noise.
  EXPECT_GT(std::sqrt(var), 3.0 * noise);
  EXPECT_NEAR(predicted, std::sqrt(var), 0.2 * std::sqrt(var));
  EXPECT_NEAR(mean, 0.0, 4.0 * std::sqrt(var / runs) + 0.01);
}

TEST(SidesCrossingSe, ErrorsSharedByNeighbouringPointsWidenIt) {
  TipSide left, right;
  left.c[1] = -0.3;
  right.c[1] = 0.3;
  cv::Matx33d normal[2] = {cv::Matx33d::zeros(), cv::Matx33d::zeros()};
  for (int i = 0; i < 2; ++i) {
    for (double v = 0.6; v <= 1.8; v += 0.02) {
      const cv::Vec3d f(1, v, v * v);
      normal[i] += f * f.t();
    }
  }
  const double residual_var[2] = {0.0, 0.0};
  const double alone = SidesCrossingSe(left, right, normal, residual_var, 0.01, 1.0, 0.0);
  EXPECT_NEAR(SidesCrossingSe(left, right, normal, residual_var, 0.01, 4.0, 0.0), 2.0 * alone, 1e-9);
  // A fit's residuals larger than the edges' noise take their place.
  const double rough[2] = {4e-4, 4e-4};
  EXPECT_NEAR(SidesCrossingSe(left, right, normal, rough, 0.01, 1.0, 0.0), 2.0 * alone, 1e-9);
}

// The sharp wedge's last `tail_mm` drawn lighter, at `tail_level` (a
// lighter narrow end, as a brush's tip that pressed less ink).
testing::StageRun RunLighterEnd(double tail_mm, double tail_level, bool unseen_tips, SyntheticStroke* d) {
  const double cut = d->v_tip_mm + tail_mm;
  const double half_cut = 0.5 * d->body_width_mm * (cut - d->v_tip_mm) / (d->v_wide_mm - d->v_tip_mm);
  std::vector<Point2> tail = {{d->body_u_mm + half_cut, cut}, {d->body_u_mm - half_cut, cut}};
  for (const Point2& q : d->Footprint()) {
    if (q.v < cut) tail.push_back(q);
  }
  d->others.push_back({tail, tail_level});
  ExtractionOptions options;
  options.tip.unseen_tips = unseen_tips;
  return RunStages(*d, Stage::kShape, options);
}

TEST(ModelTip, ALighterNarrowEndIsNoBluntTipGivenAsPlaced) {
  // A soft photo (blur 2.5 px, 0.16 mm): the wedge's last 0.6 mm, where it
  // is narrower than five blurs, as light as halfway to the body. Read as a
  // cut there, the tip goes out about 0.2 mm short; the pixels cannot tell
  // that cut from the lighter end, and the apex is taken halfway to where
  // the sides meet, or the tip flagged.
  SyntheticStroke d;
  d.blur_px = 2.5;
  d.noise = 0.01;
  const double tail_level = 0.5 * (d.body_level + d.dwell_level);
  const testing::StageRun run = RunLighterEnd(0.6, tail_level, true, &d);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  const double apex_v = d.v_tip_mm - run.dwell.v_mm;
  const double error = std::abs(run.shape.vertices[0].v - apex_v);
  if (run.flags.why().find("do not place it") == std::string::npos) {
    EXPECT_LT(error, 0.1) << run.flags.why();
  }
  // Without it, the same tip goes out short, with no doubt of its own.
  SyntheticStroke before;
  before.blur_px = d.blur_px;
  before.noise = d.noise;
  const testing::StageRun old = RunLighterEnd(0.6, tail_level, false, &before);
  ASSERT_FALSE(old.flags.missing()) << old.flags.why();
  EXPECT_GT(std::abs(old.shape.vertices[0].v - apex_v), 0.15) << old.flags.why();
  EXPECT_EQ(old.flags.why().find("do not place it"), std::string::npos) << old.flags.why();
}

TEST(ModelTip, ASharpTipSeenByItsPixelsIsNotFlagged) {
  // The sides meet behind the rounded outline and the cut is the apex:
  // nothing unseen, on a sharp and on a soft photo.
  for (const double blur : {1.0, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kShape);
    EXPECT_EQ(run.flags.why().find("do not place it"), std::string::npos) << blur << ": " << run.flags.why();
  }
}

TEST(ModelTip, ABluntTipKeepsItsExtremePoint) {
  // The wedge's end cut off square, 1 mm wide, 1 mm ahead of its apex.
  SyntheticStroke d;
  d.noise = 0.005;
  const double cut = d.v_tip_mm + 1.0;
  const double half_cut = 0.5 * d.body_width_mm * (cut - d.v_tip_mm) / (d.v_wide_mm - d.v_tip_mm);
  // The cut's left and right corners, then the outline ahead of the cut
  // (its right side, its front, its left side).
  std::vector<Point2> blunt = {{d.body_u_mm - half_cut, cut}, {d.body_u_mm + half_cut, cut}};
  for (const Point2& q : d.Footprint()) {
    if (q.v > cut) blunt.push_back(q);
  }
  d.draw_stroke = false;
  d.others.push_back({d.Body(), d.body_level});
  d.others.push_back({blunt, d.dwell_level});
  const testing::StageRun run = RunStages(d, Stage::kShape);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  // Not the apex the sides would meet at, 1 mm further back.
  EXPECT_NEAR(run.shape.vertices[0].v, cut - run.dwell.v_mm, 0.1);
  // A cut where the wedge is wide is one the pixels see: not flagged.
  EXPECT_EQ(run.flags.why().find("do not place it"), std::string::npos) << run.flags.why();
}

// The wedge's end gone from the pixels behind a cut `tilt_mm` higher on
// its right than on its left, 1 mm ahead of the apex (lighter ink there).
testing::StageRun RunCutWedge(double tilt_mm, SyntheticStroke* d) {
  d->noise = 0.005;
  const double cut = d->v_tip_mm + 1.0;
  const double half_cut = 0.5 * d->body_width_mm * (cut - d->v_tip_mm) / (d->v_wide_mm - d->v_tip_mm);
  std::vector<Point2> lost = {{d->body_u_mm - half_cut, cut - 0.5 * tilt_mm},
                              {d->body_u_mm + half_cut, cut + 0.5 * tilt_mm}};
  for (const Point2& q : d->Footprint()) {
    if (q.v > cut + 0.5 * tilt_mm) lost.push_back(q);
  }
  d->draw_stroke = false;
  d->others.push_back({d->Body(), d->body_level});
  d->others.push_back({lost, d->dwell_level});
  return RunStages(*d, Stage::kShape);
}

TEST(ModelTip, AFlatBackWhoseTipLiesAtOneEndIsFlagged) {
  // The rearmost point at the cut's left corner, 1 mm from the apex the
  // vertices should start at: flagged, not given as a tip.
  SyntheticStroke d;
  const testing::StageRun run = RunCutWedge(0.15, &d);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  EXPECT_TRUE(run.flags.bits() & kFlagIrregularOutline) << run.flags.why();
  EXPECT_NE(run.flags.why().find("the back is flat across the wedge"), std::string::npos) << run.flags.why();
}

TEST(ModelTip, ASharpOrRoundTipIsNotAFlatBack) {
  for (const double blur : {0.6, 1.5, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kShape);
    EXPECT_EQ(run.flags.why().find("flat across"), std::string::npos) << blur << ": " << run.flags.why();
  }
}

TEST(FitBottom, TheFrontsTopNotItsHighestPoint) {
  // A flat front (a parabola v = 1 - 0.5 u^2) whose highest sample lies aside.
  std::vector<Point2> outline;
  for (int i = 0; i <= 40; ++i) {
    const double u = -1.0 + 0.05 * i;
    outline.push_back({u, 1.0 - 0.5 * u * u + (i == 26 ? 0.004 : 0.0)});
  }
  outline.push_back({0.0, -3.0});
  Patch p;
  p.s = 16;
  Blur blur;
  blur.v_px = 1.0;
  const Point2 bottom = FitBottom(outline, p, blur, TipOptions());
  EXPECT_NEAR(bottom.u, 0.0, 0.05);
  EXPECT_NEAR(bottom.v, 1.0, 0.003);
}

// A drawn split tip (the prongs standing `gap` aside of the wedge's sides,
// the right one `lead` shorter, a V notch between them up to `depth` above
// the left one's end): plan frame, mm, the left prong's end first.
std::vector<Point2> SplitFootprint(const SyntheticStroke& d, double gap, double depth, double lead) {
  const double half = 0.5 * d.body_width_mm, back = d.v_wide_mm - d.v_tip_mm, c = d.body_u_mm;
  const double xs = depth / back;
  const auto side = [&](double x) { return half * x * (2.0 - x); };
  const auto aside = [&](double x) { return x < xs ? gap * (1.0 - x / xs) : 0.0; };
  const auto shorter = [&](double x) { return x < xs ? lead * (1.0 - x / xs) : 0.0; };
  const int n = 128;
  std::vector<Point2> out;
  for (int i = 0; i < n; ++i) {
    const double x = static_cast<double>(i) / n;
    out.push_back({c - aside(x) - side(x), d.v_tip_mm + x * back});
  }
  for (int i = 0; i <= n; ++i) {
    const double t = std::numbers::pi * (1.0 - static_cast<double>(i) / n);  // from the left side over the front
    out.push_back({c + half * std::cos(t), d.v_wide_mm + d.front_mm * std::sin(t)});
  }
  for (int i = n - 1; i >= 0; --i) {
    const double x = static_cast<double>(i) / n;
    out.push_back({c + aside(x) + side(x), d.v_tip_mm + shorter(x) + x * back});
  }
  // The notch's two sides, about 0.02 mm apart, from the right prong's end
  // to its top and down to the left prong's end (the outline's first point).
  const Point2 top{c, d.v_tip_mm + depth}, right_end = out.back(), left_end = out.front();
  for (const auto& [a, b] : {std::pair{right_end, top}, std::pair{top, left_end}}) {
    const int steps = static_cast<int>(std::hypot(b.u - a.u, b.v - a.v) / 0.02);
    for (int i = 1; i <= steps; ++i) {
      const double t = static_cast<double>(i) / (steps + 1);
      out.push_back({a.u + t * (b.u - a.u), a.v + t * (b.v - a.v)});
    }
    if (b.v == top.v) out.push_back(top);
  }
  return out;
}

// A drawn split tip's patch, run through the stages to `stage`, with the
// rear (left) prong's drawn end in the footprint frame, and an outline of
// the drawn footprint whose rear end is cut off as a blur rounds it, its
// prongs told apart and the other prong cut off. `failure` says which step
// did not go through.
struct DrawnSplitTip {
  testing::StageRun run;
  Point2 end;
  std::vector<Point2> outline;
  TipProngs prongs;
  ProngCut cut;
  std::string failure;
};

DrawnSplitTip DrawSplitTip(double blur, double gap, double depth, double lead, Stage stage) {
  // How much of the rear end a blur rounds off the outline (mm).
  constexpr double kRounded = 0.1;
  SyntheticStroke d;
  d.blur_px = blur;
  d.noise = 0.01;
  d.draw_stroke = false;
  const std::vector<Point2> drawn = SplitFootprint(d, gap, depth, lead);
  d.others = {{d.Body(), d.body_level}, {drawn, d.dwell_level}};
  DrawnSplitTip out;
  out.run = RunStages(d, stage);
  if (out.run.flags.missing()) {
    out.failure = out.run.flags.why();
    return out;
  }
  out.end = {d.body_u_mm - gap - out.run.dwell.u_origin_mm, d.v_tip_mm - out.run.dwell.v_mm};
  for (const Point2& q : InFrame(drawn, out.run.dwell)) {
    if (!(q.u < out.end.u + gap && q.v < out.end.v + kRounded)) out.outline.push_back(q);
  }
  out.prongs = FindTipProngs(out.outline, 0.1, 0.5);
  if (!out.prongs.split) {
    out.failure = "the prongs not told apart";
    return out;
  }
  out.cut = CutOffOtherProng(out.outline, out.prongs);
  if (!out.cut.ok) out.failure = "the other prong not cut off";
  return out;
}

// The rear prong's end from its pixels: its own wedge's apex, fitted to
// the drawn split tip's pixels, from an outline whose rear end is cut off
// as a blur rounds it; nearer the drawn end than that outline's rearmost
// point, on sharp and blurred patches.
TEST(ModelRearProng, TheRearProngsEndFromItsPixels) {
  for (const double blur : {0.8, 1.6}) {
    const double gap = 0.8, depth = 0.5, lead = 0.25;
    const DrawnSplitTip s = DrawSplitTip(blur, gap, depth, lead, Stage::kLevels);
    ASSERT_TRUE(s.failure.empty()) << blur << ": " << s.failure;
    const testing::StageRun& run = s.run;
    const Point2& end = s.end;
    TipEstimate estimate;
    const std::vector<Point2> modelled = ModelRearProng(run.patch, run.body, run.blur, run.levels, run.dwell, s.prongs,
                                                        s.cut, ExtractionOptions(), &estimate);
    ASSERT_FALSE(modelled.empty()) << blur << " " << estimate.failure;
    const Point2 apex = *Rearmost(modelled);
    const double error = std::hypot(apex.u - end.u, apex.v - end.v);
    EXPECT_LT(error, 0.05) << blur;
    EXPECT_LT(error, std::hypot(s.prongs.rear.u - end.u, s.prongs.rear.v - end.v)) << blur;
    // Its standard error covers its error, and on the sharp patch places
    // it within the tip's tolerance.
    EXPECT_LT(error, 3.0 * estimate.se_mm) << blur;
    if (blur < 1.0) {
      EXPECT_LE(estimate.se_mm, TipOptions().max_apex_se_mm) << blur;
    }
    // The other prong is back in the outline.
    EXPECT_EQ(modelled.size() > s.cut.rear.size(), true) << blur;
    const Point2 other{end.u + 2.0 * gap, end.v + lead};
    double nearest = 1e9;
    for (const Point2& q : modelled) nearest = std::min(nearest, std::hypot(q.u - other.u, q.v - other.v));
    EXPECT_LT(nearest, 1e-9) << blur;
  }
}

// The rear prong's end from the whole split tip's pixels, where the notch
// is only a few blurs deep (its top filled in by the blur): both prongs
// and the notch fitted at once, from an outline whose rear end is cut off
// as a blur rounds it; the end covered by its standard error, within a few
// hundredths where the stage takes it; and through the stage, vertex 1
// there or flagged.
TEST(ModelSplitTip, TheRearProngsEndFromTheWholeSplitTip) {
  for (const double blur : {0.8, 1.6, 2.1, 2.4}) {
    const DrawnSplitTip s = DrawSplitTip(blur, 0.6, 0.6, 0.2, Stage::kShape);
    ASSERT_TRUE(s.failure.empty()) << blur << ": " << s.failure;
    const testing::StageRun& run = s.run;
    const Point2& end = s.end;
    TipEstimate estimate;
    const std::vector<Point2> modelled = ModelSplitTip(run.patch, run.body, run.blur, run.levels, run.dwell, s.outline,
                                                       s.prongs, s.cut, ExtractionOptions(), &estimate);
    ASSERT_FALSE(modelled.empty()) << blur << " " << estimate.failure;
    const Point2 apex = *Rearmost(modelled);
    const double error = std::hypot(apex.u - end.u, apex.v - end.v);
    EXPECT_LT(error, 3.0 * estimate.se_mm + 0.01) << blur;
    // Where the stage takes it (the pixels explained, the end placed
    // within the tip's tolerance), within a few hundredths. The drawn
    // outer sides bend at the notch's top (where the prongs stop standing
    // aside), which no prong's profile does: its misfit shows it, or the
    // standard error grows past the tolerance.
    const bool taken = estimate.misfit <= TipOptions().split_tip_max_misfit &&
                       estimate.se_mm <= TipOptions().max_apex_se_mm;
    if (taken) {
      EXPECT_LT(error, 0.05) << blur << " se " << estimate.se_mm << " misfit " << estimate.misfit;
    }
    // The stage: vertex 1 the rear prong's end, or flagged (a split tip
    // whose rear end no model of its prongs placed).
    const Point2 vertex = run.shape.vertices[0];
    const double vertex_error = std::hypot(vertex.u - end.u, vertex.v - end.v);
    EXPECT_TRUE(vertex_error < 0.1 || run.flags.bits() != 0u)
        << blur << ": " << vertex_error << " " << run.flags.why();
  }
}

TEST(ShapeFootprint, TheVerticesOfTheDrawnFootprint) {
  SyntheticStroke d;
  d.noise = 0.01;
  const testing::StageRun run = RunStages(d, Stage::kShape);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  const std::optional<FootprintVertices> truth =
      ConstructVertices(InFrame(d.Footprint(256), run.dwell));
  ASSERT_TRUE(truth.has_value());
  for (int k = 0; k < 8; ++k) {
    EXPECT_LT(std::hypot(run.shape.vertices[k].u - (*truth)[k].u, run.shape.vertices[k].v - (*truth)[k].v), 0.06)
        << "vertex " << k + 1;
  }
}

}  // namespace
}  // namespace brushlab::extraction
