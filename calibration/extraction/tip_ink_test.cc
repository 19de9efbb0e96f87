#include "calibration/extraction/tip_ink.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::InFrame;
using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

// A long thin wedge, as a light, long footprint's back is: its last part
// narrower than a soft photo's blur.
SyntheticStroke ThinWedge(double blur_px, std::uint64_t seed) {
  SyntheticStroke d;
  // A long stroke, so that the body's sides (and the blur on them) are
  // measured mostly behind the long footprint.
  d.v_min = -44.0;
  d.v_start_mm = -40.0;
  d.body_width_mm = 4.0;
  d.v_tip_mm = -11.5;
  d.blur_px = blur_px;
  d.noise = 0.01;
  d.seed = seed;
  return d;
}

// The drawn footprint's outline (footprint frame) ending `short_mm` ahead
// of its apex in a square back, and that back's middle.
std::vector<Point2> ShortOutline(const SyntheticStroke& d, const DwellPosition& dwell, double short_mm, Point2* tip) {
  const double back = d.v_wide_mm - d.v_tip_mm, half = 0.5 * d.body_width_mm;
  const double x = short_mm / back, cut = d.v_tip_mm + short_mm;
  const double side = half * x * (2.0 - x);
  std::vector<Point2> outline = {{d.body_u_mm + side, cut}};
  std::vector<Point2> rest;
  for (const Point2& q : d.Footprint(256)) {
    if (q.v > cut) rest.push_back(q);
  }
  // Footprint(): the right side up from the tip, the front, the left side
  // down; ahead of the cut, it starts on the right side.
  outline.insert(outline.end(), rest.begin(), rest.end());
  outline.push_back({d.body_u_mm - side, cut});
  *tip = {d.body_u_mm - dwell.u_origin_mm, cut - dwell.v_mm};
  return InFrame(outline, dwell);
}

TEST(MeasureTipInk, TheApexOfTheTracedTipHasNoInkBehindIt) {
  for (const double blur : {0.6, 1.5, 2.5, 3.5}) {
    const SyntheticStroke d = ThinWedge(blur, 3);
    const testing::StageRun run = RunStages(d, Stage::kLevels);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    const Point2 apex{d.body_u_mm - run.dwell.u_origin_mm, d.v_tip_mm - run.dwell.v_mm};
    const TipInk ink = MeasureTipInk(run.patch, run.body, run.blur, run.levels, run.dwell,
                                     InFrame(d.Footprint(256), run.dwell), apex, TipInkOptions());
    ASSERT_TRUE(ink.measured) << ink.failure;
    EXPECT_NEAR(ink.beyond_tip_mm, 0.0, 0.1) << blur;
    EXPECT_FALSE(ink.cut) << blur;
    EXPECT_LT(ink.misfit, 2.0) << blur;
    FlagCollector flags;
    CheckTipInk(ink, TipInkOptions(), &flags);
    EXPECT_EQ(flags.bits(), 0u) << blur << ": " << flags.why();
  }
}

TEST(MeasureTipInk, AnOutlineEndingShortOfTheFaintTipIsFlagged) {
  // The outline ends 0.6 mm ahead of the drawn apex: the ink there is
  // under 0.4 mm wide, about the blur's reach on a soft photo.
  for (const double blur : {1.5, 2.5, 3.5}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const SyntheticStroke d = ThinWedge(blur, seed);
      const testing::StageRun run = RunStages(d, Stage::kLevels);
      ASSERT_FALSE(run.flags.missing()) << run.flags.why();
      Point2 tip;
      const std::vector<Point2> outline = ShortOutline(d, run.dwell, 0.6, &tip);
      const TipInk ink = MeasureTipInk(run.patch, run.body, run.blur, run.levels, run.dwell, outline, tip, TipInkOptions());
      ASSERT_TRUE(ink.measured) << ink.failure;
      EXPECT_NEAR(ink.beyond_tip_mm, 0.6, 0.15) << blur << " seed " << seed;
      FlagCollector flags;
      CheckTipInk(ink, TipInkOptions(), &flags);
      EXPECT_TRUE(flags.bits() & kFlagIrregularOutline) << blur << " seed " << seed;
      EXPECT_NE(flags.why().find("the ink goes on"), std::string::npos) << flags.why();
    }
  }
}

TEST(MeasureTipInk, ABluntEndIsWhereTheInkEnds) {
  // The wedge's end gone, cut square 1 mm ahead of where its sides meet:
  // no ink behind the cut, whatever the sides' apex.
  for (const double blur : {1.5, 2.5}) {
    SyntheticStroke d = ThinWedge(blur, 2);
    Point2 tip;
    const DwellPosition plan_frame;  // the drawn shapes are in the plan frame
    const std::vector<Point2> blunt = ShortOutline(d, plan_frame, 1.0, &tip);
    d.draw_stroke = false;
    d.others.push_back({d.Body(), d.body_level});
    d.others.push_back({blunt, d.dwell_level});
    const testing::StageRun run = RunStages(d, Stage::kLevels);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    const Point2 tip_in_frame{tip.u - run.dwell.u_origin_mm, tip.v - run.dwell.v_mm};
    const TipInk ink = MeasureTipInk(run.patch, run.body, run.blur, run.levels, run.dwell,
                                     InFrame(blunt, run.dwell), tip_in_frame, TipInkOptions());
    ASSERT_TRUE(ink.measured) << ink.failure;
    EXPECT_NEAR(ink.beyond_tip_mm, 0.0, 0.1) << blur;
    FlagCollector flags;
    CheckTipInk(ink, TipInkOptions(), &flags);
    EXPECT_EQ(flags.bits(), 0u) << blur << ": " << flags.why();
  }
}

TEST(ShapeFootprint, AModelledTipIsNotFlaggedForInkBehindIt) {
  for (const double blur : {0.6, 1.5, 2.5}) {
    const SyntheticStroke d = ThinWedge(blur, 5);
    ExtractionOptions options;
    options.tip.ink.enabled = true;
    const testing::StageRun run = RunStages(d, Stage::kShape, options);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    EXPECT_TRUE(run.shape.tip_ink.measured) << run.shape.tip_ink.failure;
    EXPECT_EQ(run.flags.why().find("the ink goes on"), std::string::npos) << blur << ": " << run.flags.why();
  }
}

}  // namespace
}  // namespace brushlab::extraction
