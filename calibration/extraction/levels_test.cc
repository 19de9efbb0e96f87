#include "calibration/extraction/levels.h"

#include <cmath>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

TEST(MeasureLevels, BodyAndFootprintLevelsTheTipAndTheNoise) {
  for (const double blur : {0.6, 1.5, 3.0}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kLevels);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    const Levels& l = run.levels;
    EXPECT_NEAR(l.body, d.body_level, 0.01) << blur;
    EXPECT_NEAR(l.dwell, d.dwell_level, 0.01) << blur;
    // The centre line's step at the wedge's apex (its blur rounds it
    // forward a little).
    EXPECT_NEAR(run.patch.V(l.r_tip), d.v_tip_mm, 0.4) << blur;
    EXPECT_NEAR(l.pixel_noise, d.noise, 0.25 * d.noise) << blur;
    EXPECT_NEAR(l.contrast_snr, (d.body_level - d.dwell_level) / d.noise, 0.3 * (d.body_level - d.dwell_level) / d.noise);
    EXPECT_NEAR(l.edge_se_mm, std::sqrt(3.5449077 * run.blur.max_px) / l.contrast_snr / d.s, 1e-12);
    EXPECT_EQ(run.flags.bits(), 0u) << run.flags.why();
    // The run along the centre line, on the body's centre column.
    EXPECT_NEAR(run.patch.U(l.run.cu), d.body_u_mm, 0.5 / d.s);
    EXPECT_NEAR(run.patch.V(l.run.r_front), d.v_wide_mm + d.front_mm, 0.15);
    EXPECT_NEAR(run.patch.V(l.run.r_back), d.v_start_mm, 0.15);
  }
}

TEST(MeasureLevels, LowContrastFlagged) {
  SyntheticStroke d;
  d.dwell_level = d.body_level - 0.04;
  d.noise = 0.02;
  d.blur_px = 2.0;
  const testing::StageRun run = RunStages(d, Stage::kLevels);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  EXPECT_TRUE(run.flags.bits() & kFlagLowContrast) << run.flags.why();
  EXPECT_GT(run.levels.edge_se_mm, ExtractionOptions().max_edge_se_mm);
  EXPECT_NEAR(run.levels.body - run.levels.dwell, 0.04, 0.015);
}

TEST(MeasureLevels, MissingWithoutADarkerFootprint) {
  SyntheticStroke d;
  d.dwell_level = d.body_level;
  d.noise = 0.01;
  const testing::StageRun run = RunStages(d, Stage::kLevels);
  EXPECT_TRUE(run.flags.missing());
  EXPECT_TRUE(run.flags.bits() & kFlagLowContrast);
}

}  // namespace
}  // namespace brushlab::extraction
