// The assessment of a written sheet from its photo, against the virtual
// robot's true ink; its bad input; its record in the plan file; and the
// refinement from it, judged by the robot's true ink.

#include "planner/assessment.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/brush_profile.h"
#include "datasets/error.h"
#include "planner/assessment_evaluation.h"
#include "planner/assessment_file.h"
#include "planner/evaluation.h"
#include "planner/glyph_image.h"
#include "planner/plan_refinement.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

const FootprintModel& FreshModel() {
  static const FootprintModel model = [] {
    FootprintData data = test::PlanPoints(test::DefaultPlan());
    test::SynthesizeVirtualBrush("fresh", &data);
    return FitFootprintModel(data, FitOptions());
  }();
  return model;
}

// A plan of one glyph (国: a box with its hole, strokes crossing inside),
// written to `path` as `brushlab plan` writes it and read back.
PlanFileData PlanGlyph(const std::string& path, const std::string& glyph_text = "国") {
  const GlyphImageOptions glyph;
  const LayoutOptions layout;
  CharacterPlacement placement;
  placement.x_mm = layout.sheet_width_mm / 2.0;
  placement.y_mm = layout.sheet_height_mm / 2.0;
  placement.size_mm = 100.0 / GlyphEmFraction(glyph);
  const PassagePlan plan =
      PlanPassage(GlyphCharacters(glyph_text, glyph), {placement}, FreshModel(), PlannerOptions(), layout);
  PlanFileData file;
  file.text = glyph_text;
  file.character_source = "test glyph";
  file.placements = plan.placements;
  file.method = "inside";
  file.strokes = plan.strokes;
  for (const StrokeTrajectory& s : plan.strokes) {
    std::vector<std::array<double, 5>> poses;
    for (const PlannedSample& p : s.samples) {
      const Pose5 pose = SamplePose(p, layout);
      poses.push_back({pose.x_mm, pose.y_mm, pose.z_mm, pose.a_deg, pose.b_deg});
    }
    file.poses.push_back(std::move(poses));
  }
  for (const ProgramLine& line : ToProgramLines(plan.program)) {
    file.program.push_back({line.text, line.stroke, line.ends_stroke});
  }
  file.has_sheet = true;
  file.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  file.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  file.sheet_width_mm = layout.sheet_width_mm;
  file.sheet_height_mm = layout.sheet_height_mm;
  WritePlanFile(path, file, true);
  return ReadPlanFile(path);
}

// Smaller photos than robot sim's 24 MP keep the test quick; the sheet is
// still seen at about 6 px/mm.
std::vector<PhotoCondition> TestConditions() {
  std::vector<PhotoCondition> out;
  for (PhotoCondition c : AssessmentPhotoConditions()) {
    if (c.name != "all three" && c.name.find("lens") == std::string::npos) continue;
    c.photo.width_px = 3000;
    c.photo.height_px = 2000;
    out.push_back(c);
  }
  return out;
}

TEST(Assessment, IouFromThePhotoIsTheTrueInksWithBlurUnevenLightNoiseAndLens) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = PlanGlyph(path);
  for (const std::string brush : {"fresh", "worn"}) {
    AssessmentEvaluationOptions options;
    options.writing.brush = brush;
    options.conditions = TestConditions();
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

TEST(Assessment, TwoLevelsOfAnUnevenlyLitRasterGiveTheInkWhereverTheLightIs) {
  RasterFrame frame;
  frame.width_px = 400;
  frame.height_px = 300;
  frame.px_per_mm = 10.0;
  std::vector<float> grey(static_cast<std::size_t>(frame.width_px) * frame.height_px);
  Mask truth;
  truth.frame = frame;
  truth.pixels.assign(grey.size(), 0);
  for (int r = 0; r < frame.height_px; ++r) {
    for (int c = 0; c < frame.width_px; ++c) {
      // Light falling from 230 to 110 across the raster; a bar of ink 8 mm
      // wide at 30 % of the paper, whose two halves lie in the bright and
      // the dark part: Otsu's single threshold would take the dark paper
      // for ink.
      const double light = 230.0 - 120.0 * c / frame.width_px;
      const bool ink = r >= 110 && r < 190;
      const std::size_t i = static_cast<std::size_t>(r) * frame.width_px + c;
      grey[i] = static_cast<float>(light * (ink ? 0.3 : 1.0));
      truth.pixels[i] = ink ? 1 : 0;
    }
  }
  InkLevels levels;
  const Mask ink = SegmentInk(frame, grey, InkSegmentationOptions(), "test raster", &levels);
  EXPECT_NEAR(levels.paper, 1.0, 0.05);
  EXPECT_NEAR(levels.ink / levels.paper, 0.3, 0.05);
  const CoverageMetrics m = CompareMasks(truth, ink);
  EXPECT_GT(m.iou(), 0.99) << m.BriefReport();
}

TEST(Assessment, BadInputIsRefusedAndNothingIsWritten) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = PlanGlyph(path);
  const auto before = std::filesystem::last_write_time(path);
  RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  PhotoOptions photo = TestConditions().front().photo;
  const VirtualSheet written = WriteAndPhotograph(plan, path, frame, VirtualWritingOptions(), photo);
  const SheetPlan sheet = PlanSheet(plan, path);

  // A photo of another sheet: the default grid's second sheet's markers.
  const Plan grid = MakeGridPlan(GridOptions(), LayoutOptions());
  ASSERT_GE(grid.sheets.size(), 2u);
  const BrushProfile profile = LoadBrushProfile("fresh");
  const RenderedPhoto other = RenderSheetPhoto(grid.sheets[1], {}, profile, photo);
  EXPECT_THROW(AssessPlanPhoto(plan, sheet, EncodePhoto(other.image, PhotoFormat::kPng), "other.png"),
               Error);
  // A photo without markers.
  SheetPlan bare = sheet;
  bare.markers.clear();
  const RenderedPhoto blank = RenderSheetPhoto(bare, {}, profile, photo);
  try {
    AssessPlanPhoto(plan, sheet, EncodePhoto(blank.image, PhotoFormat::kPng), "blank.png");
    ADD_FAILURE() << "a photo without markers was assessed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("blank.png"), std::string::npos) << e.what();
  }
  // The plan's sheet with no ink on it.
  const RenderedPhoto unwritten = RenderSheetPhoto(sheet, {}, profile, photo);
  EXPECT_THROW(AssessPlanPhoto(plan, sheet, EncodePhoto(unwritten.image, PhotoFormat::kPng), "unwritten.png"),
               Error);
  // A plan without targets.
  PlanFileData no_targets = plan;
  for (StrokeTrajectory& s : no_targets.strokes) s.outline.clear();
  EXPECT_THROW(AssessPlanPhoto(no_targets, sheet, written.photo_bytes, "photo.jpg"), Error);
  // An assessment of another plan is not written into this one.
  Assessment a = AssessPlanPhoto(plan, sheet, written.photo_bytes, "photo.jpg");
  a.plan_id = "another";
  EXPECT_THROW(WriteAssessment(path, a), Error);
  EXPECT_EQ(std::filesystem::last_write_time(path), before);
  EXPECT_FALSE(ReadAssessment(path).has_value());
}

TEST(Assessment, StoredInThePlanFileAndReadBack) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = PlanGlyph(path);
  const RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  const VirtualSheet written =
      WriteAndPhotograph(plan, path, frame, VirtualWritingOptions(), TestConditions().front().photo);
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
  // The plan itself is untouched.
  const PlanFileData again = ReadPlanFile(path);
  EXPECT_EQ(again.strokes.size(), plan.strokes.size());
  EXPECT_EQ(again.program.size(), plan.program.size());
}

// The worn brush written with the fresh brush's plan; one refinement from
// the assessment of its photo brings the true ink closer to the target.
TEST(Refinement, FromTheAssessedPhotoTheWornBrushsTrueInkGetsCloser) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = PlanGlyph(path);
  VirtualWritingOptions worn;
  worn.brush = "worn";
  const RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  const Mask target = RasteriseTarget(plan.strokes, frame);
  const PhotoOptions photo = TestConditions().front().photo;
  const VirtualSheet first = WriteAndPhotograph(plan, path, frame, worn, photo);
  const Assessment a = AssessPlanPhoto(plan, PlanSheet(plan, path), first.photo_bytes, "photo.jpg");
  PlanRefinementSummary summary;
  const PlanFileData refined = RefinePlan(plan, path, a, FreshModel(), PlanRefinementOptions(), &summary);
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
      EXPECT_GE(p.pressure_mm, FreshModel().pressure_range_mm().min - 1e-9);
      EXPECT_LE(p.pressure_mm, FreshModel().pressure_range_mm().max + 1e-9);
      EXPECT_GE(p.inclination_deg, FreshModel().inclination_range_deg().min - 1e-9);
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
