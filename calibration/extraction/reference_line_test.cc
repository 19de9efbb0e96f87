#include "calibration/extraction/reference_line.h"

#include <cmath>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

TEST(FindReferenceLine, ItsCentreAlongAndItsNearEnd) {
  for (const double v : {-1.3, 0.2, 2.5}) {
    SyntheticStroke d;
    d.reference_v_mm = v;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kBody);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    EXPECT_NEAR(run.line.v_mm, v, 0.01);
    EXPECT_NEAR(run.line.end_offset_across_mm, d.reference_end_mm - d.reference_offset_mm, 0.03);
  }
}

TEST(FindReferenceLine, NoneWhereNoneIsDrawn) {
  SyntheticStroke d;
  d.reference = false;
  const testing::StageRun run = RunStages(d, Stage::kBody);
  EXPECT_TRUE(std::isnan(run.line.v_mm));
  EXPECT_TRUE(std::isnan(run.line.end_offset_across_mm));
  EXPECT_EQ(run.flags.bits(), kFlagReferenceNotFound);
  EXPECT_EQ(run.dwell.v_mm, 0.0);
}

TEST(PlaceDwell, TheOriginOnTheCentreLineAndTheLineInTheSheetFrame) {
  SyntheticStroke d;
  d.body_u_mm = 0.2;
  const testing::StageRun run = RunStages(d, Stage::kBody);
  ASSERT_FALSE(run.flags.missing());
  EXPECT_EQ(run.flags.bits(), 0u) << run.flags.why();
  EXPECT_NEAR(run.dwell.u_path_mm, 0.2, 0.01);
  EXPECT_EQ(run.dwell.u_origin_mm, run.dwell.u_path_mm);
  EXPECT_EQ(run.dwell.v_mm, run.line.v_mm);
  // The stroke goes along +y from (100, 50): +u is +x.
  EXPECT_NEAR(run.dwell.x_mm, 100.0 + run.dwell.u_path_mm, 1e-9);
  EXPECT_NEAR(run.dwell.y_mm, 50.0 + run.dwell.v_mm, 1e-9);
  ExtractionOptions plan;
  plan.across_from_plan = true;
  FlagCollector flags;
  const DwellPosition on_plan = PlaceDwell(d.Stroke(), run.sides, run.line, plan, &flags);
  EXPECT_EQ(on_plan.u_origin_mm, 0.0);
  EXPECT_NEAR(on_plan.x_mm, 100.0, 1e-9);
}

TEST(PlaceDwell, FlagsAFarBodyAndADisagreeingLine) {
  SyntheticStroke d;
  d.body_u_mm = 0.6;  // beyond max_across_offset_mm
  // The plan puts the line's near end at 0.5 mm; it is drawn from 4.3 mm,
  // 3.2 mm from the body's centre line: beyond reference_tolerance_mm.
  d.reference_offset_mm = 0.5;
  d.reference_length_mm = 9.5;
  const testing::StageRun run = RunStages(d, Stage::kBody);
  ASSERT_FALSE(run.flags.missing());
  EXPECT_EQ(run.flags.bits(), kFlagFarFromPlan | kFlagReferenceDisagrees) << run.flags.why();
  EXPECT_NE(run.flags.why().find("across from the planned path"), std::string::npos);
  EXPECT_NEAR(run.dwell.reference_end_offset_across_mm, 3.8, 0.03);
}

TEST(PlaceDwell, ARegisteredOriginAdmitsAnAsymmetricBrushsOffsetByItsWidth) {
  // An 8 mm wide body whose centre line stands 1.3 mm aside of the
  // registered path: an asymmetric brush (a = 0.33), not a misplaced
  // stroke; 3 mm aside is more than any brush's asymmetry.
  ExtractionOptions registered;
  registered.origin_from_stroke = true;
  for (const double u : {1.3, -1.3, 3.0}) {
    SyntheticStroke d;
    d.body_width_mm = 8.0;
    d.body_u_mm = u;
    d.reference = false;
    const testing::StageRun run = RunStages(d, Stage::kBody);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    EXPECT_NEAR(run.sides.full_width_mm, 8.0, 0.05);
    FlagCollector flags;
    const DwellPosition dwell = PlaceDwell(d.Stroke(), run.sides, run.line, registered, &flags);
    EXPECT_EQ(dwell.u_origin_mm, 0.0);
    EXPECT_NEAR(dwell.u_path_mm, u, 0.02);
    EXPECT_EQ(flags.bits(), std::abs(u) < 2.0 ? 0u : kFlagFarFromPlan) << u << ": " << flags.why();
  }
}

}  // namespace
}  // namespace brushlab::extraction
