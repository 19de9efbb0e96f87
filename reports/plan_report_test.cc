// The plan report against the plan file it formats: every figure the file
// holds shown with its exact value, summary.csv holding the same, the
// images decoded by OpenCV at their size, one plot per stroke with a point
// per sample.

#include "reports/plan_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "datasets/error.h"
#include "datasets/model_file.h"
#include "modeling/model_io.h"
#include "planner/plan_job.h"
#include "reports/svg_plot.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class PlanReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    FootprintData data = test::PlanPoints(test::DefaultPlan());
    test::SynthesizeVirtualBrush("fresh", &data);
    FitSummary fit;
    const FootprintModel model = FitFootprintModel(data, FitOptions(), &fit);
    WriteModelFile(dir_->File("model.h5"), MakeModelFileData(model, fit));
    PlanRequest request;
    request.text = "永";
    request.model_path = dir_->File("model.h5");
    PlanJobOptions options;
    options.output = dir_->File("yong.h5");
    options.check.robot_brush = "";
    PlannerOptions width = options.planner;
    width.method = PlannerMethod::kWidth;
    width.max_pressure_rate = 0.0;
    options.compared = {width};
    RunPlanJob(request, options);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static test::TempDir* dir_;
};
test::TempDir* PlanReport::dir_ = nullptr;

TEST_F(PlanReport, ShowsEveryFigureOfThePlanFile) {
  const std::string path = dir_->File("yong.h5");
  const PlanFileData plan = ReadPlanFile(path);
  ASSERT_GE(plan.figures.size(), 2u);
  const std::string out = dir_->File("report");
  const std::vector<std::string> written = WritePlanReport(plan, path, out);
  const std::string html = test::ReadFileText(out + "/index.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<th>inside (this plan)</th>"), std::string::npos);
  EXPECT_NE(html.find("<th>width</th>"), std::string::npos);
  const std::string csv = test::ReadFileText(out + "/summary.csv");
  for (const PlanFigures& f : plan.figures) {
    for (double value : {f.metrics.coverage(), f.metrics.outlying(), f.metrics.iou()}) {
      EXPECT_NE(html.find("data-value=\"" + svg::Exact(value) + "\""), std::string::npos)
          << f.method << " " << f.kind;
    }
    std::ostringstream row;
    row << f.method << "," << f.kind << "," << f.brush << "," << f.metrics.coverage() << ","
        << f.metrics.outlying() << "," << f.metrics.iou() << "," << f.metrics.target_mm2 << "\n";
    EXPECT_NE(csv.find(row.str()), std::string::npos) << csv;
  }
  EXPECT_EQ(Count(csv, "\n"), plan.figures.size() + 1);
  // Every overlay as a PNG of the image's size, shown on the page.
  for (const PlanImage& image : plan.images) {
    std::string file = image.name;
    std::replace(file.begin(), file.end(), '/', '-');
    const cv::Mat png = cv::imread(out + "/" + file + ".png", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << file;
    EXPECT_EQ(png.cols, image.width_px);
    EXPECT_EQ(png.rows, image.height_px);
    EXPECT_EQ(png.channels(), 3);
    EXPECT_NE(html.find("src=\"" + file + ".png\""), std::string::npos);
  }
  EXPECT_EQ(written.size(), plan.images.size() + 2);
  // One plot per stroke, d and θ with a point per sample each.
  std::size_t plotted = 0;
  for (const StrokeTrajectory& s : plan.strokes) plotted += s.samples.size() >= 2 ? 1 : 0;
  EXPECT_EQ(Count(html, "<svg "), plotted);
  EXPECT_EQ(Count(html, "<polyline "), 2 * plotted);
  const std::regex polyline("<polyline points=\"([^\"]*)\"");
  std::vector<std::size_t> points;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), polyline); it != std::sregex_iterator(); ++it) {
    points.push_back(Count((*it)[1].str(), ","));
  }
  std::size_t k = 0;
  for (const StrokeTrajectory& s : plan.strokes) {
    if (s.samples.size() < 2) continue;
    ASSERT_LT(k + 1, points.size());
    EXPECT_EQ(points[k], s.samples.size());
    EXPECT_EQ(points[k + 1], s.samples.size());
    k += 2;
  }
}

// The gestures the plan was made with and its corner pauses, as the plan
// file records them.
TEST_F(PlanReport, SaysWhichGesturesThePlanUses) {
  const std::string path = dir_->File("yong.h5");
  PlanFileData plan = ReadPlanFile(path);
  const std::string out = dir_->File("report-gestures");
  WritePlanReport(plan, path, out);
  EXPECT_THAT(test::ReadFileText(out + "/index.html"),
              HasSubstr("<p>Gestures: corner lift, no hook flick, no corner pause, no inclination "
                        "gesture.</p>"));
  for (auto& [name, value] : plan.options) {
    if (name == "hook_flick_mm") value = 10.0;
    if (name == "corner_pause_s") value = 0.5;
  }
  plan.strokes[0].samples[1].dwell_s = 0.5;
  plan.strokes[1].samples[2].dwell_s = 0.5;
  const std::string paused = dir_->File("report-paused");
  WritePlanReport(plan, path, paused);
  EXPECT_THAT(test::ReadFileText(paused + "/index.html"),
              HasSubstr("<p>Gestures: corner lift, hook flick within 10 mm, corner pause 0.5 s at 2 "
                        "samples (1.0 s), no inclination gesture.</p>"));
}

TEST_F(PlanReport, FormatsTheFiguresOneLineEach) {
  const PlanFileData plan = ReadPlanFile(dir_->File("yong.h5"));
  const std::string text = FormatPlanFigures(plan);
  EXPECT_EQ(Count(text, "\n"), plan.figures.size() + 1);
  for (const PlanFigures& f : plan.figures) {
    EXPECT_NE(text.find(f.method + " " + f.kind), std::string::npos) << text;
    EXPECT_NE(text.find(": " + f.metrics.BriefReport() + "\n"), std::string::npos) << text;
  }
  EXPECT_NE(text.find("samples outside the model's training range"), std::string::npos);
}

TEST_F(PlanReport, NamesTheFolderItCannotCreate) {
  const std::string path = dir_->File("yong.h5");
  { std::ofstream(dir_->File("a-file")) << "x"; }
  try {
    WritePlanReport(ReadPlanFile(path), path, dir_->File("a-file") + "/report");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a-file/report"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace brushlab
