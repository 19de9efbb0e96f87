// The refinement of a plan from the assessment of its photo, judged by the
// virtual robot's true ink.

#include "planner/plan_refinement.h"

#include <gtest/gtest.h>

#include "planner/assessment.h"
#include "planner/assessment_evaluation.h"
#include "tests/planned_glyph.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// The worn brush written with the fresh brush's plan; one refinement from
// the assessment of its photo brings the true ink closer to the target.
TEST(Refinement, FromTheAssessedPhotoTheWornBrushsTrueInkGetsCloser) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  VirtualWritingOptions worn;
  worn.brush = "worn";
  const RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  const Mask target = RasteriseTarget(plan.strokes, frame);
  const PhotoOptions photo = test::SmallPhotoConditions().front().photo;
  const VirtualSheet first = WriteAndPhotograph(plan, path, frame, worn, photo);
  const Assessment a = AssessPlanPhoto(plan, PlanSheet(plan, path), first.photo_bytes, "photo.jpg");
  PlanRefinementSummary summary;
  const PlanFileData refined = RefinePlan(plan, path, a, test::FreshBrushModel(), PlanRefinementOptions(), &summary);
  EXPECT_EQ(refined.parent_plan_id, plan.plan_id);
  EXPECT_EQ(refined.refinement, 1);
  EXPECT_GT(summary.changed, 0);
  const std::string refined_path = dir.File("guo-1.h5");
  WritePlanFile(refined_path, refined);
  const PlanFileData read = ReadPlanFile(refined_path);
  EXPECT_EQ(read.parent_plan_id, plan.plan_id);
  // Every sample within the model's training range.
  for (const StrokeTrajectory& s : read.strokes) {
    for (const PlannedSample& p : s.samples) {
      EXPECT_GE(p.pressure_mm, test::FreshBrushModel().pressure_range_mm().min - 1e-9);
      EXPECT_LE(p.pressure_mm, test::FreshBrushModel().pressure_range_mm().max + 1e-9);
      EXPECT_GE(p.inclination_deg, test::FreshBrushModel().inclination_range_deg().min - 1e-9);
    }
  }
  worn.seed = 2;
  const VirtualSheet second = WriteAndPhotograph(read, refined_path, frame, worn, photo);
  const double before = CompareMasks(target, first.true_ink).iou();
  const double after = CompareMasks(target, second.true_ink).iou();
  EXPECT_GT(after, before + 0.03) << "true IoU " << before << " -> " << after << "; "
                                  << summary.BriefReport();
}

}  // namespace
}  // namespace brushlab
