// The assessment's record in the plan file, read back through the public
// API (WriteAssessment, ReadAssessment).

#include "planner/assessment_file.h"

#include <gtest/gtest.h>

#include "datasets/schema.h"
#include "planner/assessment.h"
#include "planner/assessment_evaluation.h"
#include "tests/planned_glyph.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

TEST(AssessmentFile, StoredInThePlanFileAndReadBack) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  const RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  const VirtualSheet written =
      WriteAndPhotograph(plan, path, frame, VirtualWritingOptions(), test::SmallPhotoConditions().front().photo);
  const Assessment a = AssessPlanPhoto(plan, PlanSheet(plan, path), written.photo_bytes, "photo.jpg");
  WriteAssessment(path, a);
  const std::optional<Assessment> b = ReadAssessment(path);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->plan_id, plan.plan_id);
  EXPECT_EQ(b->ink.pixels, a.ink.pixels);
  EXPECT_EQ(b->target.pixels, a.target.pixels);
  EXPECT_NEAR(b->sheet.metrics.iou(), a.sheet.metrics.iou(), 1e-12);
  ASSERT_EQ(b->strokes.size(), plan.strokes.size());
  ASSERT_EQ(b->samples.size(), a.samples.size());
  double missed = 0.0;
  for (int p = 0; p < kAssessedParts; ++p) missed += b->sheet.missed_mm2[p];
  EXPECT_NEAR(missed, a.sheet.metrics.missed_mm2, 1e-6);
  // The plan itself is untouched, and the file, assessment included, is
  // what the schema documents.
  const PlanFileData again = ReadPlanFile(path);
  EXPECT_EQ(again.strokes.size(), plan.strokes.size());
  EXPECT_EQ(again.program.size(), plan.program.size());
  const ValidationReport report = ValidateFile(path);
  EXPECT_TRUE(report.IsValid()) << report.BriefReport();
  for (const ValidationIssue& issue : report.issues) ADD_FAILURE() << issue.ToString();
}

}  // namespace
}  // namespace brushlab
