#include "calibration/extraction/split_tip_fit.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::SyntheticStroke;

TEST(SplitTipNotchTop, WhereTheNotchsSidesCross) {
  // u = v - 2 and u = 1 - (v - 2) meet at v = 2.5, u = 0.5.
  SplitTipProng left, right;
  left.end = {0.0, 2.0};
  left.slope = 1.0;
  right.end = {1.0, 2.0};
  right.slope = -1.0;
  const Point2 q = SplitTipNotchTop(left, right);
  EXPECT_NEAR(q.v, 2.5, 1e-12);
  EXPECT_NEAR(q.u, 0.5, 1e-12);
  right.slope = 1.0;
  EXPECT_TRUE(std::isnan(SplitTipNotchTop(left, right).v));
}

// The prongs' exponent to start from: nearly a wedge's (inside its bound).
constexpr double kStartExponent = 0.9;

// A prong's width from its side of the notch, `x` mm from its end.
using Profile = std::function<double(double x)>;

// A split tip drawn with known prongs (plan frame, mm): the rear prong's
// end at the origin, the other's `lead` behind it and `apart` across, the
// notch's sides meeting `notch` above the other's end; each prong as wide
// as `profile` says. The rear prong left or right.
struct DrawnSplit {
  double lead = 0.15;
  double apart = 0.5;
  double notch = 0.3;
  Profile profile = [](double x) { return 1.2 * x; };
  bool rear_is_left = true;
  double blur_px = 1.0;
  double noise = 0.01;
  std::uint64_t seed = 1;
  double body_level = 0.55;
  double level = 0.3;

  // The ends and the notch's sides, for the rear prong on the left
  // (mirrored in u where it is on the right): exponent 1, width 0 (the
  // profile draws the width).
  void Notch(SplitTipProng s[2]) const {
    const double v_top = lead + notch;
    // Through the rear end and through the other's, meeting at v_top,
    // equally steep.
    const double a = apart / (v_top + notch);
    s[kLeftProng].end = {0.0, 0.0};
    s[kLeftProng].slope = a;
    s[kRightProng].end = {apart, lead};
    s[kRightProng].slope = -a;
    if (!rear_is_left) {
      const SplitTipProng left = s[kLeftProng];
      s[kLeftProng] = s[kRightProng];
      s[kRightProng] = left;
      for (SplitTipProng* p : {&s[0], &s[1]}) {
        p->end.u = -p->end.u;
        p->slope = -p->slope;
      }
    }
  }

  SyntheticStroke Stroke() const {
    SyntheticStroke d;
    d.draw_stroke = false;
    d.reference = false;
    d.s = 16.0;
    d.u_min = -3.0, d.u_max = 3.0, d.v_min = -2.0, d.v_max = 3.0;
    d.blur_px = blur_px;
    d.noise = noise;
    d.seed = seed;
    SplitTipProng s[2];
    Notch(s);
    const Point2 top = SplitTipNotchTop(s[kLeftProng], s[kRightProng]);
    const double v_far = 2.5;
    const int steps = 400;
    std::vector<Point2> polygon;
    // Up the left prong's outer side, down the right one's, up the right
    // prong's side of the notch and down the left one's.
    const auto outer = [&](int q, double v) {
      const double x = v - s[q].end.v;
      return s[q].NotchAt(v) + (q == kLeftProng ? -1.0 : 1.0) * profile(std::max(0.0, x));
    };
    for (int i = 0; i <= steps; ++i) {
      const double v = s[kLeftProng].end.v + (v_far - s[kLeftProng].end.v) * i / steps;
      polygon.push_back({outer(kLeftProng, v), v});
    }
    for (int i = steps; i >= 0; --i) {
      const double v = s[kRightProng].end.v + (v_far - s[kRightProng].end.v) * i / steps;
      polygon.push_back({outer(kRightProng, v), v});
    }
    polygon.push_back(top);
    d.others.push_back({{{-10, -10}, {10, -10}, {10, 10}, {-10, 10}}, body_level});
    d.others.push_back({polygon, level});
    return d;
  }

  // The fit's problem: the pixels from below the tip to above the notch's
  // top, the prongs to start from off the true ones (their ends moved,
  // their notch sides turned, the width given nearly a wedge's exponent
  // and `width_error` of its width at the notch's top).
  SplitTipFitProblem Problem(const Patch& p, double end_error, double slope_error, double width_error) const {
    SplitTipFitProblem problem;
    const SyntheticStroke d = Stroke();
    const double sigma = d.EffectiveBlurPx() / d.s;
    problem.blur_u_mm = problem.blur_v_mm = sigma;
    problem.noise = noise;
    problem.correlated = std::max(1.0, 2.0 * M_PI * d.EffectiveBlurPx() * d.EffectiveBlurPx());
    problem.rear_is_left = rear_is_left;
    Notch(problem.prongs);
    const double v_top = SplitTipNotchTop(problem.prongs[0], problem.prongs[1]).v;
    for (int q = 0; q < 2; ++q) {
      SplitTipProng& prong = problem.prongs[q];
      const double x_top = v_top - prong.end.v;
      prong.exponent = kStartExponent;
      prong.width = profile(x_top) * (1.0 + width_error) / std::pow(x_top, kStartExponent);
      prong.end.u += (q == kLeftProng ? -1.0 : 1.0) * end_error;
      prong.end.v += end_error;
      prong.slope += (q == kLeftProng ? 1.0 : -1.0) * slope_error;
    }
    const double v_lo = -4.0 * sigma - 0.2, v_hi = lead + notch + 0.4;
    for (int r = 0; r < p.r.rows; ++r) {
      for (int c = 0; c < p.r.cols; ++c) {
        const double u = p.U(c), v = p.V(r);
        if (v < v_lo || v > v_hi || std::abs(u - 0.5 * (rear_is_left ? apart : -apart)) > 1.0) continue;
        problem.pixels.push_back({u, v, p.r.at<float>(r, c)});
      }
    }
    return problem;
  }
};

// Sharp prongs (wedges), blunt ones (their width a power 0.55 of the
// distance from their end) and round-ended ones (a hyperbola's: like a
// square root at the end, straight further on: no power law), from a
// sharp photo to one whose blur is a third of the notch's depth, either
// prong the rear: the rear prong's end within a few hundredths of a
// millimetre; where the profile is a power law, covered by its standard
// error and the pixels explained (a round end on a sharp photo is not).
// The round end's profile is no power law: the fitted one leaves a bias of
// a few hundredths that no standard error holds, within a quarter of a
// vertex's tolerance (0.3 mm).
struct Shape {
  const char* name;
  Profile profile;
  bool power_law;
  double tolerance_mm;
};
const Shape kShapes[] = {
    {"sharp", [](double x) { return 1.2 * x; }, true, 0.035},
    {"blunt", [](double x) { return 0.8 * std::pow(x, 0.55); }, true, 0.035},
    {"round", [](double x) { return 1.1 * std::sqrt(x * (x + 0.3)); }, false, 0.08},
};

TEST(FitSplitTip, TheRearProngsEndWhetherSharpOrBlunt) {
  for (const Shape& shape : kShapes) {
    for (const double blur : {0.5, 1.0, 1.6}) {
      for (const bool rear_is_left : {true, false}) {
        DrawnSplit split;
        split.profile = shape.profile;
        split.blur_px = blur;
        split.rear_is_left = rear_is_left;
        split.seed = rear_is_left ? 1 : 2;
        const Patch patch = testing::DrawPatch(split.Stroke());
        const SplitTipFit fit = FitSplitTip(split.Problem(patch, 0.03, 0.1, 0.3));
        const std::string what = std::string(shape.name) + " blur " + std::to_string(blur) + (rear_is_left ? " left" : " right");
        ASSERT_TRUE(fit.ok) << what << ": " << fit.failure;
        const double error_v = fit.rear_apex.v, error_u = fit.rear_apex.u;
        EXPECT_LT(std::hypot(error_u, error_v), shape.tolerance_mm) << what;
        if (shape.power_law) {
          EXPECT_LT(std::hypot(error_u, error_v), 3.0 * std::hypot(fit.apex_se_mm, fit.apex_u_se_mm) + 0.005) << what;
          EXPECT_LT(fit.misfit, 1.5) << what;
        }
        EXPECT_NEAR(fit.other_apex.v, split.lead, 0.04) << what;
        EXPECT_NEAR(fit.notch_top.v, split.lead + split.notch, 0.08) << what;
        EXPECT_NEAR(fit.step, split.level - split.body_level, 0.03) << what;
      }
    }
  }
}

// The exponent tells sharp prongs from blunt ones: about 1 on wedges, about
// the drawn power on blunt ones.
TEST(FitSplitTip, TheExponentSaysHowBluntTheProngsAre) {
  for (const int which : {0, 1}) {
    DrawnSplit split;
    split.profile = kShapes[which].profile;
    const Patch patch = testing::DrawPatch(split.Stroke());
    const SplitTipFit fit = FitSplitTip(split.Problem(patch, 0.03, 0.1, 0.3));
    ASSERT_TRUE(fit.ok) << fit.failure;
    const double drawn = which == 0 ? 1.0 : 0.55;
    EXPECT_NEAR(fit.prongs[kLeftProng].exponent, drawn, 0.15) << kShapes[which].name;
    EXPECT_NEAR(fit.prongs[kRightProng].exponent, drawn, 0.15) << kShapes[which].name;
  }
}

// Blunt prongs fitted as wedges (the exponent held at about 1) are not explained,
// and the misfit says so: their end is misplaced by more than on the
// fitted profile.
TEST(FitSplitTip, WedgesDoNotExplainBluntProngsAndTheMisfitSaysSo) {
  TipFitOptions wedge;
  wedge.prong_min_exponent = 0.89;
  wedge.prong_max_exponent = 0.91;
  for (const double blur : {0.5, 1.0}) {
    DrawnSplit split;
    split.profile = kShapes[1].profile;
    split.blur_px = blur;
    const Patch patch = testing::DrawPatch(split.Stroke());
    const SplitTipFitProblem problem = split.Problem(patch, 0.03, 0.1, 0.3);
    const SplitTipFit as_wedges = FitSplitTip(problem, wedge);
    const SplitTipFit fitted = FitSplitTip(problem);
    ASSERT_TRUE(fitted.ok) << fitted.failure;
    EXPECT_LT(fitted.misfit, 1.5) << blur;
    EXPECT_TRUE(!as_wedges.ok || as_wedges.misfit > 1.5) << blur << " misfit " << as_wedges.misfit;
    EXPECT_LT(std::hypot(fitted.rear_apex.u, fitted.rear_apex.v),
              std::hypot(as_wedges.rear_apex.u, as_wedges.rear_apex.v)) << blur;
  }
}

// Ink or paper uneven over the window (a slow wave of the levels) is not a
// shape the prongs leave unexplained: the misfit stays within bounds where
// the residuals over the pixels' noise alone would not.
TEST(FitSplitTip, UnevenLevelsAreNoMisfitOfTheShape) {
  DrawnSplit split;
  split.profile = kShapes[1].profile;
  const Patch patch = testing::DrawPatch(split.Stroke());
  SplitTipFitProblem problem = split.Problem(patch, 0.03, 0.1, 0.3);
  for (TipPixel& px : problem.pixels) px.value *= 1.0 + 0.06 * std::sin(2.0 * M_PI * (px.u + 0.7 * px.v) / 1.5);
  const SplitTipFit fit = FitSplitTip(problem);
  ASSERT_TRUE(fit.ok) << fit.failure;
  EXPECT_GT(std::sqrt(fit.sse / fit.pixels) / split.noise, 1.5);
  EXPECT_LT(fit.misfit, 1.5);
  EXPECT_LT(std::hypot(fit.rear_apex.u, fit.rear_apex.v), 0.05);
}

}  // namespace
}  // namespace brushlab::extraction
