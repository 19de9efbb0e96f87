#include "calibration/extraction/split_tip_fit.h"

#include <cmath>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::SyntheticStroke;

TEST(SplitTipLinesMeet, WhereTwoLinesCross) {
  // u = x and u = 1 - x meet at x = 0.5, u = 0.5 (v0 = 2).
  const Point2 q = SplitTipLinesMeet(2.0, {{0.0, 1.0}}, {{1.0, -1.0}});
  EXPECT_NEAR(q.v, 2.5, 1e-12);
  EXPECT_NEAR(q.u, 0.5, 1e-12);
  EXPECT_TRUE(std::isnan(SplitTipLinesMeet(0.0, {{0.0, 1.0}}, {{1.0, 1.0}}).v));
}

// A split tip drawn with known prongs (plan frame, mm): the rear prong's
// apex at the origin, the other's `lead` behind it and `apart` across, the
// notch's sides meeting `notch` above the other's end; the outer sides
// open at `outer` mm per mm. The rear prong left or right.
struct DrawnSplit {
  double lead = 0.15;
  double apart = 0.5;
  double notch = 0.3;
  double outer = 0.6;
  bool rear_is_left = true;
  double blur_px = 1.0;
  double noise = 0.01;
  std::uint64_t seed = 1;
  double body_level = 0.55;
  double level = 0.3;

  // The true sides, SplitTipSide's order, v0 = 0, for the rear prong on
  // the left (mirrored in u where it is on the right).
  void Sides(SplitTipLine s[4]) const {
    const double v_top = lead + notch;
    // The notch's sides: through the rear apex and through the other's,
    // meeting at v_top, equally steep.
    const double a = apart / (v_top + notch);
    s[kLeftOuter] = {{0.0, -outer}};
    s[kLeftNotch] = {{0.0, a}};
    s[kRightNotch] = {{apart + a * lead, -a}};
    s[kRightOuter] = {{apart - outer * lead, outer}};
    if (!rear_is_left) {
      SplitTipLine m[4];
      for (int i = 0; i < 4; ++i) m[3 - i] = {{-s[i].c[0], -s[i].c[1]}};
      for (int i = 0; i < 4; ++i) s[i] = m[i];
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
    SplitTipLine s[4];
    Sides(s);
    const double v_far = 2.5;
    const Point2 left_apex = SplitTipLinesMeet(0.0, s[kLeftOuter], s[kLeftNotch]);
    const Point2 right_apex = SplitTipLinesMeet(0.0, s[kRightNotch], s[kRightOuter]);
    const Point2 top = SplitTipLinesMeet(0.0, s[kLeftNotch], s[kRightNotch]);
    d.others.push_back({{{-10, -10}, {10, -10}, {10, 10}, {-10, 10}}, body_level});
    d.others.push_back({{left_apex,
                         top,
                         right_apex,
                         {s[kRightOuter].c[0] + s[kRightOuter].c[1] * v_far, v_far},
                         {s[kLeftOuter].c[0] + s[kLeftOuter].c[1] * v_far, v_far}},
                        level});
    return d;
  }

  // The fit's problem: the pixels from below the tip to above the notch's
  // top, the sides to start from off the true ones.
  SplitTipFitProblem Problem(const Patch& p, double offset_error, double slope_error) const {
    SplitTipFitProblem problem;
    const SyntheticStroke d = Stroke();
    const double sigma = d.EffectiveBlurPx() / d.s;
    problem.blur_u_mm = problem.blur_v_mm = sigma;
    problem.noise = noise;
    problem.correlated = std::max(1.0, 2.0 * M_PI * d.EffectiveBlurPx() * d.EffectiveBlurPx());
    problem.rear_is_left = rear_is_left;
    Sides(problem.sides);
    for (int i = 0; i < 4; ++i) {
      const double sign = i % 2 == 0 ? 1.0 : -1.0;
      problem.sides[i].c[0] += sign * offset_error;
      problem.sides[i].c[1] += sign * slope_error;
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

// The rear prong's apex from the pixels of the whole split tip, from a
// sharp photo to one whose blur is a third of the notch's depth (the
// notch's top then filled in by the blur: neither prong's wedge alone
// explains its pixels), either prong the rear: within a few hundredths of
// a millimetre, covered by its standard error, the pixels explained.
TEST(FitSplitTip, TheRearProngsApexFromTheWholeSplitTip) {
  for (const double blur : {0.3, 0.8, 1.6}) {
    for (const bool rear_is_left : {true, false}) {
      for (std::uint64_t seed = 1; seed <= 2; ++seed) {
        DrawnSplit split;
        split.blur_px = blur;
        split.rear_is_left = rear_is_left;
        split.seed = seed;
        const Patch patch = testing::DrawPatch(split.Stroke());
        const SplitTipFit fit = FitSplitTip(split.Problem(patch, 0.05, 0.1));
        ASSERT_TRUE(fit.ok) << fit.failure;
        const double error_v = fit.rear_apex.v, error_u = fit.rear_apex.u;
        EXPECT_LT(std::abs(error_v), 0.03) << blur << " " << rear_is_left << " seed " << seed;
        EXPECT_LT(std::abs(error_u), 0.03) << blur << " " << rear_is_left << " seed " << seed;
        EXPECT_LT(std::hypot(error_u, error_v), 3.0 * std::hypot(fit.apex_se_mm, fit.apex_u_se_mm) + 0.005) << blur;
        EXPECT_LT(fit.misfit, 1.5) << blur;
        EXPECT_NEAR(fit.other_apex.v, split.lead, 0.05) << blur;
        EXPECT_NEAR(fit.notch_top.v, split.lead + split.notch, 0.08) << blur;
        EXPECT_NEAR(fit.step, split.level - split.body_level, 0.02);
      }
    }
  }
}

}  // namespace
}  // namespace brushlab::extraction
