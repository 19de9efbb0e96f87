#include "calibration/extraction/checks.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

testing::StageRun Drawn(const SyntheticStroke& d) {
  testing::StageRun run = RunStages(d, Stage::kShape);
  EXPECT_FALSE(run.flags.missing()) << run.flags.why();
  return run;
}

// The checks' flags on a drawn footprint as its stages found it.
FlagCollector Checked(const testing::StageRun& run) {
  FlagCollector flags;
  CheckFootprint(run.patch, run.body, run.sides, run.levels, run.dwell, run.region, run.outline, run.shape,
                 CheckOptions(), &flags);
  return flags;
}

TEST(CheckFootprint, AWellDrawnFootprintPasses) {
  SyntheticStroke d;
  d.noise = 0.01;
  const testing::StageRun run = Drawn(d);
  FlagCollector flags;
  CheckFootprint(run.patch, run.body, run.sides, run.levels, run.dwell, run.region, run.outline, run.shape,
                 CheckOptions(), &flags);
  EXPECT_EQ(flags.bits(), 0u) << flags.why();
  EXPECT_FALSE(flags.doubtful());
}

TEST(CheckFootprint, AnotherFootprintOnTheStroke) {
  SyntheticStroke d;
  d.noise = 0.01;
  std::vector<Point2> disc;
  for (int i = 0; i < 48; ++i) disc.push_back({d.body_u_mm + 1.2 * std::cos(i * std::numbers::pi / 24), -12.0 + 1.2 * std::sin(i * std::numbers::pi / 24)});
  d.others.push_back({disc, d.dwell_level});
  const testing::StageRun run = Drawn(d);
  FlagCollector flags;
  CheckFootprint(run.patch, run.body, run.sides, run.levels, run.dwell, run.region, run.outline, run.shape,
                 CheckOptions(), &flags);
  EXPECT_EQ(flags.bits(), kFlagMultipleFootprints) << flags.why();
}

TEST(CheckFootprint, VerticesThatAreNotAFootprints) {
  SyntheticStroke d;
  d.noise = 0.01;
  const testing::StageRun run = Drawn(d);
  const auto check = [&](const FootprintShape& shape, FlagCollector* flags) {
    CheckFootprint(run.patch, run.body, run.sides, run.levels, run.dwell, run.region, run.outline, shape,
                   CheckOptions(), flags);
  };
  const double width = run.sides.full_width_px / d.s;
  {
    // As wide at the 1/4 line as the body: its back along the body's sides.
    FootprintShape shape = run.shape;
    shape.vertices[1].u = shape.vertices[7].u - width;
    FlagCollector flags;
    check(shape, &flags);
    EXPECT_EQ(flags.bits(), kFlagIrregularOutline);
    EXPECT_TRUE(flags.doubtful());
  }
  {
    // The tip far aside of the bottom, where the tip's sides do not meet
    // at it.
    FootprintShape shape = run.shape;
    shape.vertices[0].u += 0.6 * width;
    shape.tip_is_point = false;
    FlagCollector flags;
    check(shape, &flags);
    EXPECT_EQ(flags.bits(), kFlagIrregularOutline);
    EXPECT_NE(flags.why().find("aside of the bottom"), std::string::npos) << flags.why();
    EXPECT_FALSE(flags.doubtful());
  }
  {
    // The bottom 0.5 mm and then 1.5 mm short of the body's front end.
    for (const double short_mm : {0.5, 1.5}) {
      FootprintShape shape = run.shape;
      shape.vertices[4].v -= short_mm;
      FlagCollector flags;
      check(shape, &flags);
      EXPECT_EQ(flags.bits(), kFlagIrregularOutline);
      EXPECT_NE(flags.why().find("from the body's front end"), std::string::npos) << flags.why();
      EXPECT_EQ(flags.doubtful(), short_mm > 1.0);
    }
  }
  {
    // A contour tip far from the rays' back and the centre line's step.
    Outline outline = run.outline;
    outline.v_tip_contour += 1.5;
    FlagCollector flags;
    CheckFootprint(run.patch, run.body, run.sides, run.levels, run.dwell, run.region, outline, run.shape,
                   CheckOptions(), &flags);
    EXPECT_EQ(flags.bits(), kFlagIrregularOutline);
    EXPECT_NE(flags.why().find("the back the rays found"), std::string::npos) << flags.why();
    EXPECT_NE(flags.why().find("darkening step"), std::string::npos) << flags.why();
    EXPECT_TRUE(flags.doubtful());
  }
}

// A bent tip lies well aside of the bottom, and is where it is: its sides
// meet at it, so it is not taken for the extreme point of a flat back.
TEST(CheckFootprint, ABentTipAsideOfTheBottomPasses) {
  SyntheticStroke d;
  d.noise = 0.01;
  d.tip_bend_mm = 0.4 * d.body_width_mm;
  const testing::StageRun run = Drawn(d);
  EXPECT_TRUE(run.shape.tip_is_point);
  const Point2 tip = d.Footprint().front();
  EXPECT_NEAR(run.shape.vertices[0].u + run.dwell.u_origin_mm, tip.u, 0.1);
  EXPECT_NEAR(run.shape.vertices[0].v + run.dwell.v_mm, tip.v, 0.1);
  const double width = std::abs(run.shape.vertices[2].u - run.shape.vertices[6].u);
  ASSERT_GT(std::abs(run.shape.vertices[0].u - run.shape.vertices[4].u), CheckOptions().max_tip_aside * width);
  const FlagCollector flags = Checked(run);
  EXPECT_EQ(flags.bits(), 0u) << flags.why();
}

// A lopsided front peaks aside of the body's centre line, where the body
// ends short of the bottom: the bottom is where the body ends in its own
// column.
TEST(CheckFootprint, ALopsidedFrontsBottomPasses) {
  SyntheticStroke d;
  d.noise = 0.01;
  // A long front leaning by a quarter of the width: inside the body's sides.
  d.front_mm = 4.0;
  d.front_lean_mm = 0.25 * d.body_width_mm;
  const testing::StageRun run = Drawn(d);
  double apex_u = 0, apex_v = -1e9;
  for (const Point2& q : d.Footprint()) {
    if (q.v > apex_v) {
      apex_u = q.u;
      apex_v = q.v;
    }
  }
  EXPECT_NEAR(run.shape.vertices[4].v + run.dwell.v_mm, apex_v, 0.1);
  EXPECT_NEAR(run.shape.vertices[4].u + run.dwell.u_origin_mm, apex_u, 0.2);
  // The body's front in the centre line's column lies behind the bottom by
  // more than the check's tolerance.
  const double v_front_centre = run.patch.V(run.levels.run.r_front + 0.5) - run.dwell.v_mm;
  ASSERT_GT(run.shape.vertices[4].v - v_front_centre, CheckOptions().bottom_tolerance_mm);
  const FlagCollector flags = Checked(run);
  EXPECT_EQ(flags.bits(), 0u) << flags.why();
}

// A split tip's notch behind a tip its model does not place is flagged;
// behind a placed one it is the brush's shape.
TEST(CheckFootprint, ASplitTipsNotchNeedsAPlacedTip) {
  SyntheticStroke d;
  d.noise = 0.01;
  const testing::StageRun run = Drawn(d);
  Outline outline = run.outline;
  outline.split_notch_mm = 0.5;
  FootprintShape shape = run.shape;
  const auto check = [&](double tip_se_mm) {
    shape.tip_se_mm = tip_se_mm;
    FlagCollector flags;
    CheckFootprint(run.patch, run.body, run.sides, run.levels, run.dwell, run.region, outline, shape,
                   CheckOptions(), &flags);
    return flags.bits();
  };
  EXPECT_EQ(check(0.05), 0u);
  EXPECT_EQ(check(0.5), kFlagMultipleFootprints);
  EXPECT_EQ(check(std::numeric_limits<double>::quiet_NaN()), kFlagMultipleFootprints);
}

TEST(FootprintQuality, ContrastEdgesAndPlan) {
  ExtractionOptions o;
  Levels levels;
  DwellPosition dwell;
  Outline outline;
  outline.edge_fraction = 0.9;
  // Full contrast marks at half the largest standard error, on the plan.
  levels.edge_se_mm = 0.5 * o.max_edge_se_mm;
  EXPECT_NEAR(FootprintQuality(levels, dwell, outline, o), 0.9, 1e-12);
  // Twice that error: half the contrast term.
  levels.edge_se_mm = o.max_edge_se_mm;
  EXPECT_NEAR(FootprintQuality(levels, dwell, outline, o), 0.45, 1e-12);
  // max_plan_offset_mm off the plan: the plan's half weighs exp(-1).
  dwell.u_path_mm = 0.6 * o.max_plan_offset_mm;
  dwell.v_mm = 0.8 * o.max_plan_offset_mm;
  EXPECT_NEAR(FootprintQuality(levels, dwell, outline, o), 0.45 * (0.5 + 0.5 * std::exp(-1.0)), 1e-12);
}

}  // namespace
}  // namespace brushlab::extraction
