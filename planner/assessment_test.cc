// The assessment of a written sheet from its photo: the ink of an unevenly
// lit raster, and bad input.

#include "planner/assessment.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/brush_profile.h"
#include "datasets/error.h"
#include "planner/assessment_evaluation.h"
#include "planner/assessment_file.h"
#include "tests/planned_glyph.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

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
  const PlanFileData plan = test::PlanGlyphFile(path);
  const auto before = std::filesystem::last_write_time(path);
  RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  PhotoOptions photo = test::SmallPhotoConditions().front().photo;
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

}  // namespace
}  // namespace brushlab
