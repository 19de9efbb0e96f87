#include "calibration/extraction/tip_fit.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

TEST(TipApex, WhereTheSidesMeetOrTheCut) {
  // u = -+0.5 x: they meet at x = 0.
  const double left[3] = {0.0, -0.5, 0.0}, right[3] = {0.0, 0.5, 0.0};
  bool by_cut = true;
  Point2 apex = TipApex(2.0, left, right, -1e9, 5.0, &by_cut);
  EXPECT_NEAR(apex.v, 2.0, 1e-12);
  EXPECT_NEAR(apex.u, 0.0, 1e-12);
  EXPECT_FALSE(by_cut);
  apex = TipApex(2.0, left, right, 2.5, 5.0, &by_cut);
  EXPECT_NEAR(apex.v, 2.5, 1e-12);
  EXPECT_TRUE(by_cut);
  // Curved sides, u = -+(x + x^2): the largest root below the top, x = 0,
  // not x = -1 where they part again.
  const double cl[3] = {0.0, -1.0, -1.0}, cr[3] = {0.0, 1.0, 1.0};
  EXPECT_NEAR(TipApex(0.0, cl, cr, -1e9, 3.0).v, 0.0, 1e-12);
  // Parallel sides and no cut: no tip; with a cut, the cut.
  const double apart_left[3] = {-1.0, 0.0, 0.0}, apart_right[3] = {1.0, 0.0, 0.0};
  EXPECT_TRUE(std::isnan(TipApex(0.0, apart_left, apart_right, -std::numeric_limits<double>::infinity(), 3.0).v));
  EXPECT_NEAR(TipApex(0.0, apart_left, apart_right, 0.5, 3.0).v, 0.5, 1e-12);
  // Sides apart at the top: no wedge below it.
  EXPECT_TRUE(std::isnan(TipApex(0.0, right, left, -1e9, 3.0).v));
}

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

// The extraction with the tip placed by its fit.
ExtractionOptions Fitting() {
  ExtractionOptions o;
  o.tip.fit_to_pixels = true;
  return o;
}

// The drawn wedge's apex in the frame the stages found.
Point2 TrueApex(const SyntheticStroke& d, const testing::StageRun& run) {
  return {d.body_u_mm - run.dwell.u_origin_mm, d.v_tip_mm - run.dwell.v_mm};
}

// A soft photo (blur up to 3.5 px: the wedge narrower than a few blurs
// over a millimetre behind its apex): the tip from its pixels, with a
// standard error that covers its error, and the pixels explained.
TEST(FitTip, TheApexOfASoftWedgeFromItsPixels) {
  for (const double blur : {1.5, 2.5, 3.5}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      SyntheticStroke d;
      d.blur_px = blur;
      d.noise = 0.01;
      d.seed = seed;
      const testing::StageRun run = RunStages(d, Stage::kShape, Fitting());
      ASSERT_FALSE(run.flags.missing()) << run.flags.why();
      const Point2 apex = TrueApex(d, run);
      const Point2 tip = run.shape.vertices[0];
      const Point2 rounded = *Rearmost(run.outline.points);
      EXPECT_GT(rounded.v - apex.v, 0.05) << blur;
      EXPECT_NEAR(tip.v, apex.v, 0.05) << blur << " seed " << seed;
      EXPECT_NEAR(tip.u, apex.u, 0.02) << blur << " seed " << seed;
      ASSERT_TRUE(std::isfinite(run.shape.tip_se_mm)) << blur;
      EXPECT_LT(std::abs(tip.v - apex.v), 3.0 * run.shape.tip_se_mm + 0.01) << blur << " seed " << seed;
      EXPECT_LT(run.shape.tip_misfit, 1.5) << blur;
      EXPECT_EQ(run.flags.bits(), 0u) << run.flags.why();
    }
  }
}

// The tip's ink fading towards it (the footprint lighter over its last
// millimetre: a thinner brush tip holds less ink): a constant step would
// take the faded part for the body and give the apex short; the step's
// change along the wedge is fitted with it.
TEST(FitTip, AFadingTipIsNotTakenShort) {
  SyntheticStroke d;
  d.blur_px = 2.5;
  d.noise = 0.01;
  const std::vector<Point2> outline = d.Footprint();
  // Three bands behind v_tip + 1 mm, each lighter towards the tip.
  for (int band = 0; band < 3; ++band) {
    const double v_hi = d.v_tip_mm + 1.0 - band / 3.0;
    std::vector<Point2> part;
    for (const Point2& q : outline) {
      if (q.v <= v_hi) part.push_back(q);
    }
    const double level = d.dwell_level + (band + 1) * 0.25 * (d.body_level - d.dwell_level);
    d.others.push_back({part, level});
  }
  const testing::StageRun run = RunStages(d, Stage::kShape, Fitting());
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  const Point2 apex = TrueApex(d, run);
  // The faded last millimetre is not the body: the apex within 0.15 mm
  // (the fade's three steps are not the linear change fitted: ~0.13 mm
  // short, and their misfit 1.5 against 1.1 on a uniform wedge).
  EXPECT_LT(std::abs(run.shape.vertices[0].v - apex.v), 0.15) << run.flags.why();
  EXPECT_GT(run.shape.tip_misfit, 1.3);
}

// A split tip (two prongs a blur or more apart): not a wedge; whatever
// apex comes out, the footprint is not given unflagged with it far off.
TEST(FitTip, ASplitTipIsNotGivenSilently) {
  for (const double gap : {0.3, 0.5}) {
    SyntheticStroke d;
    d.blur_px = 2.0;
    d.noise = 0.01;
    // A notch of body ink cut into the wedge along its axis, from the apex
    // 1.2 mm forward.
    d.others.push_back({{{d.body_u_mm, d.v_tip_mm + 1.2},
                         {d.body_u_mm - 0.5 * gap, d.v_tip_mm - 0.1},
                         {d.body_u_mm + 0.5 * gap, d.v_tip_mm - 0.1}},
                        d.body_level});
    const testing::StageRun run = RunStages(d, Stage::kShape, Fitting());
    if (run.flags.missing()) continue;
    const double error = std::hypot(run.shape.vertices[0].u - TrueApex(d, run).u,
                                    run.shape.vertices[0].v - TrueApex(d, run).v);
    EXPECT_TRUE(error < 0.3 || run.flags.bits() != 0u) << gap << ": " << error;
  }
}

}  // namespace
}  // namespace brushlab::extraction
