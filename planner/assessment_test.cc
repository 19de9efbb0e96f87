// The assessment of a written sheet from its photo: the ink of an unevenly
// lit raster, and bad input.

#include "planner/assessment.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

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

// The report's stroke table: a row per stroke, its figures those of the
// stroke's areas (worked out here from the areas, not by the metrics'
// own code), every part's missed area and all but the crossing's outlying.
TEST(Assessment, ReportHasARowPerStrokeWithItsFigures) {
  Assessment a;
  a.registration.method = "markers";
  a.registration.summary = "10/10 markers";
  a.sheet.metrics = {200.0, 190.0, 180.0, 10.0, 20.0};
  a.characters.resize(1);
  a.characters[0].metrics = a.sheet.metrics;
  a.strokes.resize(2);
  a.strokes[0].metrics = {100.0, 95.0, 90.0, 5.0, 10.0};
  a.strokes[1].metrics = {100.0, 95.0, 90.0, 5.0, 10.0};
  for (int p = 0; p < kAssessedParts; ++p) {
    a.strokes[1].missed_mm2[p] = 1.0 + p;
    a.strokes[1].outlying_mm2[p] = 10.0 + p;
  }
  const std::string report = a.Report();
  std::vector<std::string> lines;
  std::istringstream in(report);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  // registration, levels, sheet, one character, the header, two strokes, the time.
  ASSERT_EQ(lines.size(), 8u) << report;
  EXPECT_EQ(lines[0], "registration (markers): 10/10 markers");
  std::istringstream row(lines[6]);
  int stroke = -1;
  double coverage = 0, outlying = 0, iou = 0;
  std::string bar;
  row >> stroke >> bar >> coverage >> outlying >> iou >> bar;
  EXPECT_EQ(stroke, 1);
  EXPECT_NEAR(coverage, 90.0 / 100.0, 5e-4);
  EXPECT_NEAR(outlying, 5.0 / 100.0, 5e-4);
  EXPECT_NEAR(iou, 90.0 / 105.0, 5e-4);
  std::vector<double> missed(kAssessedParts), outlying_by_part(kAssessedParts - 1);
  for (double& m : missed) row >> m;
  row >> bar;
  for (double& o : outlying_by_part) row >> o;
  EXPECT_EQ(bar, "|");
  EXPECT_EQ(missed, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(outlying_by_part, (std::vector<double>{10, 11, 12, 13, 14}));
}

}  // namespace
}  // namespace brushlab
