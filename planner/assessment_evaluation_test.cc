// The assessment's figure against the virtual robot's true ink, under the
// photo conditions of `assess evaluate`.

#include "planner/assessment_evaluation.h"

#include <gtest/gtest.h>

#include "datasets/error.h"
#include "tests/planned_glyph.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

TEST(AssessmentEvaluation, IouFromThePhotoIsTheTrueInksWithBlurUnevenLightNoiseAndLens) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  for (const std::string brush : {"fresh", "worn"}) {
    AssessmentEvaluationOptions options;
    options.writing.brush = brush;
    options.conditions = test::SmallPhotoConditions();
    ASSERT_EQ(options.conditions.size(), 2u);
    for (const AssessmentEvaluationRow& row : EvaluateAssessment(plan, path, options)) {
      EXPECT_NEAR(row.assessed.iou(), row.truth.iou(), 0.01) << brush << ", " << row.condition;
      EXPECT_NEAR(row.assessed.coverage(), row.truth.coverage(), 0.01) << brush << ", " << row.condition;
      EXPECT_NEAR(row.assessed.outlying(), row.truth.outlying(), 0.01) << brush << ", " << row.condition;
      // Pixel by pixel, not only in sum.
      EXPECT_LT(row.disagreement, 0.04) << brush << ", " << row.condition;
    }
  }
}

// The layout of a plan's program: the sheet where the plan says.
TEST(AssessmentEvaluation, PlanLayoutPutsTheSheetWhereThePlanSays) {
  PlanFileData plan;
  plan.has_sheet = true;
  plan.sheet_origin_x_mm = 12.5;
  plan.sheet_origin_y_mm = 33.0;
  plan.sheet_width_mm = 400.0;
  plan.sheet_height_mm = 290.0;
  const LayoutOptions layout = PlanLayout(plan);
  EXPECT_EQ(layout.sheet_origin_x_mm, 12.5);
  EXPECT_EQ(layout.sheet_origin_y_mm, 33.0);
  EXPECT_EQ(layout.sheet_width_mm, 400.0);
  EXPECT_EQ(layout.sheet_height_mm, 290.0);
  EXPECT_EQ(layout.brush_length_mm, LayoutOptions().brush_length_mm);
  // Nothing to write: a plan without a program is refused, naming its file.
  StrokeTrajectory stroke;
  stroke.outline = {Vec2(100, 100), Vec2(150, 100), Vec2(150, 110), Vec2(100, 110)};
  plan.strokes = {stroke};
  try {
    EvaluateAssessment(plan, "empty.h5", AssessmentEvaluationOptions());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty.h5: the plan has no robot program"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace brushlab
