#include "calibration/extraction/back_rays.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

TEST(FindBackAlongRays, TheWedgesBack) {
  for (const double blur : {0.6, 1.5, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kRegion);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    // The widest part: walking back from the front, the first row as wide
    // as the body to within the tolerance (on the front's half-ellipse).
    const RayOptions o;
    const double width_px = d.body_width_mm * d.s;
    const double within = 1.0 - std::max(o.widest_tolerance_px, o.widest_tolerance * width_px) / width_px;
    const double v_wide = d.v_wide_mm + d.front_mm * std::sqrt(1.0 - within * within);
    EXPECT_NEAR(run.patch.V(run.rays.r_wide), v_wide, 0.25) << blur;
    ASSERT_FALSE(run.rays.back.empty()) << blur;
    EXPECT_NEAR(run.rays.v_tip_mm, d.v_tip_mm - run.dwell.v_mm, 0.3) << blur;
    EXPECT_EQ(run.region.v_tip_rays, run.rays.v_tip_mm);
  }
}

TEST(FindBackAlongRays, NoBackWithoutAStep) {
  // The levels of a footprint, on a patch whose footprint is no darker
  // than its body.
  SyntheticStroke d;
  d.noise = 0.01;
  const testing::StageRun stepped = RunStages(d, Stage::kLevels);
  ASSERT_FALSE(stepped.flags.missing()) << stepped.flags.why();
  d.dwell_level = d.body_level;
  const testing::StageRun flat = RunStages(d, Stage::kBody);
  ASSERT_FALSE(flat.flags.missing()) << flat.flags.why();
  const BackRays rays =
      FindBackAlongRays(flat.patch, flat.body, flat.sides, flat.blur, stepped.levels, flat.dwell, RayOptions());
  EXPECT_GT(rays.r_wide, 0);
  EXPECT_TRUE(rays.back.empty());
  EXPECT_TRUE(std::isnan(rays.v_tip_mm));
}

}  // namespace
}  // namespace brushlab::extraction
