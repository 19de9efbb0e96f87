// The plan job from a request to its files: outputs refused before any
// work, the plan file's record against the layout and the G-code file, the
// overlays read back by OpenCV, the methods planned beside it.

#include "planner/plan_job.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "datasets/error.h"
#include "datasets/model_file.h"
#include "modeling/model_io.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

class PlanJob : public ::testing::Test {
 protected:
  void SetUp() override {
    // A model fitted on the virtual robot's true fresh brush.
    FootprintData data = test::PlanPoints(test::DefaultPlan());
    test::SynthesizeVirtualBrush("fresh", &data);
    FitSummary fit;
    const FootprintModel model = FitFootprintModel(data, FitOptions(), &fit);
    ModelFileData file = MakeModelFileData(model, fit);
    file.brush = "virtual brush 'fresh'";
    WriteModelFile(dir_.File("model.h5"), file);
    request_.text = "永";
    request_.model_path = dir_.File("model.h5");
    options_.output = dir_.File("yong.h5");
    options_.check.robot_brush = "";
  }
  test::TempDir dir_;
  PlanRequest request_;
  PlanJobOptions options_;
};

TEST_F(PlanJob, RefusesAnExistingOutputBeforeAnyWork) {
  { std::ofstream(options_.output) << "not a plan"; }
  options_.gcode = dir_.File("yong.ngc");
  try {
    RunPlanJob(request_, options_);
    FAIL() << "replaced " << options_.output;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(options_.output + ": exists"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::ReadFileText(options_.output), "not a plan");
  EXPECT_FALSE(fs::exists(options_.gcode));
  // With replace, a file of another kind is still not replaced.
  options_.replace = true;
  EXPECT_THROW(RunPlanJob(request_, options_), Error);
  EXPECT_EQ(test::ReadFileText(options_.output), "not a plan");
  EXPECT_FALSE(fs::exists(options_.gcode));
}

TEST_F(PlanJob, NeedsExactlyOneSource) {
  request_.json_path = dir_.File("other.json");
  EXPECT_THROW(RunPlanJob(request_, options_), Error);
  request_.text.clear();
  request_.json_path.clear();
  EXPECT_THROW(RunPlanJob(request_, options_), Error);
  EXPECT_FALSE(fs::exists(options_.output));
}

TEST_F(PlanJob, WritesThePlanFileTheGcodeAndTheOverlays) {
  options_.gcode = dir_.File("yong.ngc");
  options_.images_dir = dir_.File("images");
  PlannerOptions width = options_.planner;
  width.method = PlannerMethod::kWidth;
  width.max_pressure_rate = 0.0;
  options_.compared = {width, options_.planner};  // the planner's own method: skipped
  const PlanJobSummary summary = RunPlanJob(request_, options_);

  const PlanFileData plan = ReadPlanFile(options_.output);
  EXPECT_EQ(plan.text, "永");
  // One character, centred on the layout's sheet.
  const LayoutOptions layout;
  ASSERT_EQ(plan.placements.size(), 1u);
  EXPECT_DOUBLE_EQ(plan.placements[0].x_mm, layout.sheet_width_mm / 2);
  EXPECT_DOUBLE_EQ(plan.placements[0].y_mm, layout.sheet_height_mm / 2);
  EXPECT_DOUBLE_EQ(plan.placements[0].size_mm, options_.passage.size_mm);
  ASSERT_TRUE(plan.has_sheet);
  EXPECT_DOUBLE_EQ(plan.sheet_origin_x_mm, layout.sheet_origin_x_mm);
  EXPECT_DOUBLE_EQ(plan.sheet_origin_y_mm, layout.sheet_origin_y_mm);
  // 永 has five strokes; a turn may split one into two.
  EXPECT_GE(plan.strokes.size(), 5u);
  EXPECT_EQ(plan.strokes.size(), summary.strokes);
  ASSERT_EQ(plan.poses.size(), plan.strokes.size());
  std::size_t samples = 0;
  for (std::size_t s = 0; s < plan.strokes.size(); ++s) {
    EXPECT_EQ(plan.poses[s].size(), plan.strokes[s].samples.size()) << "stroke " << s;
    samples += plan.strokes[s].samples.size();
  }
  EXPECT_EQ(samples, summary.samples);
  // What `brushlab write` streams is the G-code file, line for line.
  std::string joined;
  for (const ProgramLineRecord& line : plan.program) joined += line.text + "\n";
  EXPECT_EQ(joined, test::ReadFileText(options_.gcode));

  // The width method planned beside it, its own method not twice.
  ASSERT_EQ(summary.compared.size(), 1u);
  EXPECT_EQ(summary.compared[0].method, "width");
  int simulated_figures = 0;
  for (const PlanFigures& f : plan.figures) simulated_figures += f.kind == "simulated";
  EXPECT_EQ(simulated_figures, 2);
  // Width matching alone overshoots the outline (the paper's Fig. 10).
  EXPECT_GT(summary.compared[0].simulated.outlying(), summary.simulated.outlying());

  // No robot: the simulated overlay only, a PNG of the check's frame.
  ASSERT_EQ(summary.overlay_files.size(), 1u);
  const cv::Mat overlay = cv::imread(summary.overlay_files[0], cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(overlay.empty());
  EXPECT_EQ(overlay.channels(), 3);
  ASSERT_FALSE(plan.images.empty());
  EXPECT_EQ(overlay.cols, plan.images[0].width_px);
  EXPECT_EQ(overlay.rows, plan.images[0].height_px);
  EXPECT_NE(summary.Report().find("wrote " + options_.output + "\n"), std::string::npos);
}

TEST_F(PlanJob, WarnsWhenTheRobotHoldsAnotherBrushThanTheModels) {
  options_.check.robot_brush = "worn";
  options_.check.simulation.px_per_mm = 4.0;
  const PlanJobSummary summary = RunPlanJob(request_, options_);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_NE(summary.warnings[0].find("'worn'"), std::string::npos) << summary.warnings[0];
  ASSERT_TRUE(summary.written);
  EXPECT_EQ(summary.robot_brush, "worn");
}

}  // namespace
}  // namespace brushlab
