#include "calibration/extraction/finish.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

// How far behind the tip the body is darker, mm, and by what share of the
// footprint's step.
constexpr double kDarkLengthMm = 8.0;
constexpr double kDarkening = 0.65;

using testing::DistanceToOutline;
using testing::InFrame;
using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

// The ink's slow unevenness behind the tip: the body darker over a long
// stretch behind it, across its whole width (deeper than the region's
// level, shallower than the footprint's step), and the footprint drawn
// over it. The region by level runs on into the body through the tip, and
// is cut at the back the rays found.
SyntheticStroke DarkBodyBehindTheTip(double blur_px) {
  SyntheticStroke d;
  d.blur_px = blur_px;
  d.noise = 0.005;
  const double step = d.body_level - d.dwell_level;
  const double half_width = d.body_width_mm / 2;
  d.others.push_back({{{d.body_u_mm - half_width, d.v_tip_mm - kDarkLengthMm},
                       {d.body_u_mm + half_width, d.v_tip_mm - kDarkLengthMm},
                       {d.body_u_mm + half_width, d.v_wide_mm},
                       {d.body_u_mm - half_width, d.v_wide_mm}},
                      d.body_level - kDarkening * step});
  d.others.push_back({d.Footprint(), d.dwell_level});
  return d;
}

// The footprint from the region on, as ExtractOne finishes it.
FootprintExtraction Finish(const SyntheticStroke& d, const ExtractionOptions& o, testing::StageRun* run) {
  *run = RunStages(d, Stage::kRegion, o);
  EXPECT_FALSE(run->flags.missing()) << run->flags.why();
  FlagCollector flags;
  FootprintRegion region = FindDarkRegion(run->patch, run->body, run->blur, run->levels, o, &flags);
  FootprintExtraction e;
  e.stroke = d.Stroke().stroke;
  FinishTiming timing;
  return FinishFromRegion(run->patch, run->body, run->sides, run->blur, run->levels, run->dwell, std::move(region),
                          run->rays, o, flags, e, &timing);
}

// Worst distance of the vertices from the drawn footprint's outline, and
// vertex 1's from the drawn tip, mm.
std::pair<double, double> VertexErrors(const SyntheticStroke& d, const testing::StageRun& run,
                                       const FootprintExtraction& e) {
  const std::vector<Point2> truth = InFrame(d.Footprint(), run.dwell);
  double worst = 0;
  for (const Point2& q : e.vertices) worst = std::max(worst, DistanceToOutline(truth, q));
  const Point2 tip = truth.front();
  return {worst, std::hypot(e.vertices[0].u - tip.u, e.vertices[0].v - tip.v)};
}

TEST(FinishFromRegion, ACutAtTheFootprintsBackThatTheModelExplainsIsGivenBack) {
  // Cut at the back the rays found, the footprint is the drawn one, its
  // outline traced all round; flagged without the refinement (nothing but
  // the rays says their back is right), given back where a model of the
  // pixels explains the outline and its tip.
  for (const double blur : {0.8, 2.0}) {
    const SyntheticStroke d = DarkBodyBehindTheTip(blur);
    ExtractionOptions unrefined;
    unrefined.refine_flagged = false;
    testing::StageRun run;
    const FootprintExtraction flagged = Finish(d, unrefined, &run);
    ASSERT_TRUE(flagged.found) << flagged.why;
    ASSERT_NE(flagged.why.find("cut there"), std::string::npos) << blur << ": " << flagged.why;
    EXPECT_EQ(flagged.flags, kFlagIrregularOutline) << blur << ": " << flagged.why;

    const FootprintExtraction given = Finish(d, ExtractionOptions(), &run);
    ASSERT_TRUE(given.found) << given.why;
    EXPECT_EQ(given.flags, 0u) << blur << ": " << given.why;
    const auto [worst, tip] = VertexErrors(d, run, given);
    EXPECT_LT(worst, 0.06) << blur;
    EXPECT_LT(tip, 0.1) << blur;
  }
}

TEST(FinishFromRegion, ACutIsAnsweredAloneNotWithTheTracingsDoubts) {
  // A gap between outline points wider than a hundredth of a millimetre
  // doubted: the tracing on the cut region doubts its outline too. The verdict answers a cut alone (the outline traced
  // all round); with the tracing's doubts beside it (which the verdict
  // answers) the footprint stays flagged, and why says the region was cut.
  for (const double blur : {0.8, 2.0}) {
    const SyntheticStroke d = DarkBodyBehindTheTip(blur);
    ExtractionOptions strict;
    strict.max_outline_gap_mm = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kRegion, strict);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    FlagCollector flags, cut;
    FootprintRegion region = FindDarkRegion(run.patch, run.body, run.blur, run.levels, strict, &flags);
    ASSERT_TRUE(CutAtBack(run.rays, run.body, run.patch, "refused", &region, &cut));
    FootprintExtraction measured;
    measured.stroke = d.Stroke().stroke;
    FinishTiming timing;
    const FootprintExtraction e = FinishFootprint(run.patch, run.body, run.sides, run.blur, run.levels, run.dwell,
                                                  region, strict, flags, cut, measured, &timing);
    ASSERT_TRUE(e.found) << e.why;
    EXPECT_EQ(e.flags, kFlagIrregularOutline) << blur << ": " << e.why;
    EXPECT_NE(e.why.find("cut there"), std::string::npos) << blur << ": " << e.why;
    // (The tracing did doubt it: unrefined, its gaps are flagged.)
    ExtractionOptions unrefined = strict;
    unrefined.refine_flagged = false;
    const FootprintExtraction traced = FinishFootprint(run.patch, run.body, run.sides, run.blur, run.levels,
                                                       run.dwell, region, unrefined, flags, cut, measured, &timing);
    EXPECT_NE(traced.why.find("no edge over"), std::string::npos) << blur << ": " << traced.why;
  }
}

}  // namespace
}  // namespace brushlab::extraction
