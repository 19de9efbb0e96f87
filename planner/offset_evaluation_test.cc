#include "planner/offset_evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "datasets/error.h"
#include "planner/glyph_image.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

TEST(OffsetEvaluation, ABrushWithoutAnOffsetOrNoCharacterIsRefused) {
  OffsetEvaluationOptions options;
  options.scenario = FindNamedBenchmarkScenario("default");
  EXPECT_THAT(test::ErrorOf([&] { options.Check(); }),
              HasSubstr("gives the brush no sideways offset"));
  options = OffsetEvaluationOptions();
  options.size_mm = 0.0;
  EXPECT_THAT(test::ErrorOf([&] { options.Check(); }), HasSubstr("size_mm must be > 0"));
  EXPECT_THAT(test::ErrorOf([] { EvaluateOffsetCompensation({}, OffsetEvaluationOptions()); }),
              HasSubstr("no characters to plan"));
}

// On the misplaced sheets, against the virtual robot's truth: the offset
// brush's model finds the brush's true offset over the grid, and its plan,
// written by that brush, covers the target about as well as the centred
// brush's own, where the centred brush's plan written by the offset brush
// (nothing compensating) covers it worse.
TEST(OffsetEvaluation, ThePlannerCompensatesTheBrushsOffset) {
  OffsetEvaluationOptions options;
  // A grid of one sheet (the model's third order in d and theta still
  // over-determined) and a coarse comparison raster keep the test quick;
  // the offsets (0.2-0.5 mm) are still several of its pixels wide.
  options.calibration.grid.inclinations_deg = {5, 15, 25, 35, 45};
  options.calibration.grid.pressures_mm = {1, 3, 5, 7, 9, 11, 13, 15};
  options.check.simulation.px_per_mm = 5.0;
  const GlyphImageOptions glyph;
  options.size_mm = 60.0 / GlyphEmFraction(glyph);
  const OffsetEvaluation evaluation = EvaluateOffsetCompensation(GlyphCharacters("十", glyph), options);
  const ScenarioSummary& offset = evaluation.offset_session;
  EXPECT_GT(offset.true_offset_min_mm, 0.1);
  EXPECT_LT(offset.model_offset_error_mm, 0.15) << offset.Report();
  EXPECT_LT(offset.model_offset_rms_mm, 0.05) << offset.Report();
  EXPECT_EQ(evaluation.centred_session.true_offset_max_mm, 0.0);
  ASSERT_EQ(evaluation.rows.size(), 1u);
  const OffsetEvaluationRow& row = evaluation.rows[0];
  EXPECT_LT(std::abs(row.IouDifference()), 0.03) << evaluation.Report();
  EXPECT_LT(row.uncompensated.iou(), row.offset.iou()) << evaluation.Report();
  EXPECT_EQ(evaluation.MaxAbsIouDifference(), std::abs(row.IouDifference()));
}

}  // namespace
}  // namespace brushlab
