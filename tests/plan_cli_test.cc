// `brushlab plan` run as a user runs it: a model fitted by `brushlab fit`
// from a session holding the virtual robot's true fresh-brush footprints,
// the plan of 永 checked against its target outline (simulated and written
// by the virtual robot), the plan file read with h5py-independent code, and
// every bad input ending in one clear line and exit code 1 (2 for usage).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_controller.h"
#include "acquisition/virtual/virtual_robot.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "datasets/h5.h"
#include "planner/plan_file.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class PlanCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const Plan plan = test::DefaultPlan();
    FootprintData data = test::PlanPoints(plan);
    test::SynthesizeVirtualBrush("fresh", &data);
    test::WriteSyntheticSession(dir_->File("truth.h5"), plan, data);
    std::string output;
    ASSERT_EQ(Run("fit truth.h5 -o model.h5", &output), 0) << output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static int Run(const std::string& args, std::string* output) {
    const std::string command = "cd '" + dir_->path().string() + "' && " BRUSHLAB_EXE " " + args;
    return test::RunCommand(command, output);
  }

  // The figure after `label` in the output ("coverage 0.97, ...").
  static double Figure(const std::string& output, const std::string& line_start,
                       const std::string& name) {
    const std::size_t at = output.find(line_start);
    if (at == std::string::npos) return -1;
    const std::string line = output.substr(at, output.find('\n', at) - at);
    std::smatch m;
    if (!std::regex_search(line, m, std::regex(name + " ([0-9.]+)"))) return -1;
    return std::stod(m[1].str());
  }

  static test::TempDir* dir_;
};

test::TempDir* PlanCli::dir_ = nullptr;

// Against the target outline (ground truth), loose bounds: the model's
// footprints cover the character and stay near it; the virtual robot's true
// brush, which is not the model, writes it nearly as well.
TEST_F(PlanCli, PlansYongAndWritesItWithTheVirtualRobot) {
  std::string output;
  ASSERT_EQ(Run("plan 永 --model model.h5 -o yong.h5 --gcode yong.ngc", &output), 0) << output;
  const double sim_cov = Figure(output, "simulated", "coverage");
  const double sim_out = Figure(output, "simulated", "outlying");
  const double sim_iou = Figure(output, "simulated", "IoU");
  const double robot_iou = Figure(output, "written by the virtual robot", "IoU");
  EXPECT_GT(sim_cov, 0.85) << output;
  EXPECT_LT(sim_out, 0.15) << output;
  EXPECT_GT(sim_iou, 0.75) << output;
  EXPECT_GT(robot_iou, 0.7) << output;

  const PlanFileData plan = ReadPlanFile(dir_->File("yong.h5"));
  EXPECT_EQ(plan.text, "永");
  // Five strokes, some written in parts (split at sharp turns).
  ASSERT_GE(plan.strokes.size(), 5u);
  EXPECT_EQ(plan.strokes.back().stroke, 4);
  EXPECT_EQ(plan.method, "inside");
  EXPECT_EQ(plan.model_sha256.size(), 64u);
  for (const StrokeTrajectory& s : plan.strokes) {
    EXPECT_GT(s.samples.size(), 5u);
    for (const PlannedSample& p : s.samples) {
      EXPECT_GE(p.inclination_deg, 5.0 - 1e-9);
      EXPECT_LE(p.inclination_deg, 20.0 + 1e-9);
      EXPECT_GE(p.pressure_mm, 0.0);
    }
  }
  // The schema knows plan files: the plan `brushlab plan` wrote is valid
  // with nothing undocumented, and `dataset info` shows what it holds.
  ASSERT_EQ(Run("dataset validate yong.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("yong.h5: brushlab.plan v2, valid (0 errors, 0 warnings)"));
  ASSERT_EQ(Run("dataset info yong.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("brushlab plan"));
  EXPECT_THAT(output, HasSubstr("text         永 (hanzi-writer-data"));
  EXPECT_THAT(output, HasSubstr("strokes      " + std::to_string(plan.strokes.size()) +
                                " planned for 1 character"));
  EXPECT_THAT(output, HasSubstr("check        robot (inside, brush fresh)"));
  EXPECT_THAT(output, HasSubstr("writing      not written"));

  // The G-code is the acquisition writer's: its header and a stroke block.
  std::ifstream in(dir_->File("yong.ngc"));
  std::stringstream gcode;
  gcode << in.rdbuf();
  EXPECT_THAT(gcode.str(), HasSubstr("brushlab robot program"));
  EXPECT_THAT(gcode.str(), HasSubstr(": character 1 stroke 5"));
  EXPECT_THAT(gcode.str(), HasSubstr("M2"));

  // The paper's methods are planned beside it; the report shows all three.
  ASSERT_EQ(Run("report plan yong.h5 -o report", &output), 0) << output;
  std::ifstream page(dir_->File("report/index.html"));
  std::stringstream html;
  html << page.rdbuf();
  for (const char* m : {"<th>width", "<th>paper", "<th>inside (this plan)"}) {
    EXPECT_THAT(html.str(), HasSubstr(m));
  }
  EXPECT_TRUE(fs::exists(dir_->File("report/robot.png")));
  EXPECT_TRUE(fs::exists(dir_->File("report/width-robot.png")));
  // The default method beats width matching alone on the robot, as the
  // paper's improvement does (its Fig. 10).
  const double width_iou = Figure(output, "width robot", "IoU");
  EXPECT_GT(robot_iou, width_iou + 0.1) << output;
}

// The check on the virtual robot's photo (side view, blur, uneven light,
// noise), rectified, agrees with the check on its top view.
TEST_F(PlanCli, ChecksThePhotoOfTheSheet) {
  std::string top, photo;
  ASSERT_EQ(Run("plan 永 --model model.h5 -o top.h5 --no-compare", &top), 0) << top;
  ASSERT_EQ(Run("plan 永 --model model.h5 -o photo.h5 --no-compare --photo", &photo), 0) << photo;
  const double top_iou = Figure(top, "written by the virtual robot", "IoU");
  const double photo_iou = Figure(photo, "written by the virtual robot", "IoU");
  EXPECT_GT(photo_iou, 0.7) << photo;
  EXPECT_NEAR(photo_iou, top_iou, 0.05) << top << photo;
}

TEST_F(PlanCli, PassageInColumns) {
  std::string output;
  ASSERT_EQ(Run("plan --text 永和 --model model.h5 -o passage.h5 --size-mm 60 --robot-brush none",
                &output),
            0)
      << output;
  const PlanFileData plan = ReadPlanFile(dir_->File("passage.h5"));
  ASSERT_EQ(plan.placements.size(), 2u);
  // One column: the second character below the first.
  EXPECT_DOUBLE_EQ(plan.placements[0].x_mm, plan.placements[1].x_mm);
  EXPECT_GT(plan.placements[0].y_mm, plan.placements[1].y_mm);
}

// A virtual robot served from a thread of the test, the sheet where the
// plan file says, with the faults of `faults`.
class PlanRobot {
 public:
  PlanRobot(const PlanFileData& plan, const VirtualControllerOptions& faults) {
    BrushProfile brush = LoadBrushProfile("fresh");
    brush.placement = {0.0, 0.0};
    VirtualRobotOptions robot;
    robot.time_scale = 0.0;
    robot.controller = ControllerOptionsFor(LayoutOptions(), brush);
    robot.controller.sheet_origin_x_mm = plan.sheet_origin_x_mm;
    robot.controller.sheet_origin_y_mm = plan.sheet_origin_y_mm;
    robot.controller.drop_at_line = faults.drop_at_line;
    options_ = robot.controller;
    server_ = std::make_unique<VirtualRobotServer>(robot);
  }
  const std::string& address() const { return server_->address(); }
  int TouchdownsOf(int stroke) const {
    return server_->Locked([&](const VirtualController& c) { return c.TouchdownsOf(stroke); });
  }
  std::vector<InkTrace> Ink() const {
    return server_->Locked([](const VirtualController& c) {
      const auto it = c.ink().find(0);
      return it == c.ink().end() ? std::vector<InkTrace>{} : it->second;
    });
  }
  const VirtualControllerOptions& options() const { return options_; }

 private:
  VirtualControllerOptions options_;
  std::unique_ptr<VirtualRobotServer> server_;
};

// `brushlab write`: the plan's program streamed to the virtual robot, the
// link dropped half-way, `--resume`; the record in the plan file against
// what the robot drew (ground truth: the same program drawn once, in one go,
// by another controller), and the ink where the plan put the tool point.
TEST_F(PlanCli, WritesThePlanOnTheRobotAndResumes) {
  std::string output;
  ASSERT_EQ(Run("plan 永 --model model.h5 -o w.h5 --no-compare --robot-brush none", &output), 0)
      << output;
  const PlanFileData plan = ReadPlanFile(dir_->File("w.h5"));
  ASSERT_FALSE(plan.program.empty());
  ASSERT_TRUE(plan.has_sheet);
  EXPECT_FALSE(plan.writing.has_value());
  VirtualControllerOptions faults;
  faults.drop_at_line = static_cast<int>(plan.program.size()) / 2;
  const PlanRobot robot(plan, faults);
  EXPECT_EQ(Run("write w.h5 --robot " + robot.address() + " --yes", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("connection lost"));
  EXPECT_THAT(output, HasSubstr("--resume"));
  EXPECT_EQ(Run("write w.h5 --robot " + robot.address() + " --yes", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("use --resume"));
  ASSERT_EQ(Run("write w.h5 --robot " + robot.address() + " --yes --resume", &output), 0)
      << output;

  const PlanFileData written = ReadPlanFile(dir_->File("w.h5"));
  ASSERT_TRUE(written.writing.has_value());
  const AcquisitionRecord& record = *written.writing;
  // The refused run left no record.
  ASSERT_EQ(record.runs.size(), 2u);
  EXPECT_EQ(record.runs[0].outcome, "connection lost");
  EXPECT_EQ(record.runs[1].outcome, "completed");
  EXPECT_TRUE(record.runs[1].resumed);
  VirtualControllerOptions no_faults = robot.options();
  no_faults.drop_at_line = 0;
  VirtualController once(no_faults);
  for (const ProgramLineRecord& line : plan.program) once.ExecuteLine(line.text);
  std::size_t interrupted = 0;
  ASSERT_EQ(record.strokes.size(), plan.strokes.size());
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const int reference = once.TouchdownsOf(static_cast<int>(k));
    EXPECT_GT(reference, 0) << k;
    const StrokeState state = record.strokes[k].state;
    if (state == StrokeState::kCompleted) {
      EXPECT_EQ(robot.TouchdownsOf(static_cast<int>(k)), reference) << "stroke " << k;
    } else {
      EXPECT_EQ(state, StrokeState::kInterrupted) << "stroke " << k;
      EXPECT_LE(robot.TouchdownsOf(static_cast<int>(k)), reference) << "stroke " << k;
      ++interrupted;
    }
  }
  EXPECT_LE(interrupted, 1u);
  // The ink lies where the plan put the tool point (the sheet's origin in
  // the file is the one the poses were made with): every planned sample of
  // a completed stroke has ink within a sample step of it.
  const std::vector<InkTrace> ink = robot.Ink();
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    if (record.strokes[k].state != StrokeState::kCompleted) continue;
    for (const PlannedSample& p : plan.strokes[k].samples) {
      double nearest = 1e9;
      for (const InkTrace& trace : ink) {
        if (trace.stroke != static_cast<int>(k)) continue;
        for (const ContactSample& c : trace.samples) {
          nearest = std::min(nearest, std::hypot(c.x_mm - p.tool.x(), c.y_mm - p.tool.y()));
        }
      }
      if (p.pressure_mm > 0.05) {
        EXPECT_LT(nearest, 0.3) << "stroke " << k;
      }
    }
  }

  // The writing record is part of the plan file's schema.
  ASSERT_EQ(Run("dataset validate w.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("valid (0 errors, 0 warnings)"));
  ASSERT_EQ(Run("dataset info w.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("written in 2 runs (last: completed)"));

  // A plan file damaged outside brushlab: the samples of one stroke
  // disagree in number, a table lacks a field.
  fs::copy_file(dir_->File("w.h5"), dir_->File("damaged.h5"));
  {
    h5::File file = h5::File::Open(dir_->File("damaged.h5"), h5::File::Access::kReadWrite);
    file.Remove("/strokes/1/arc_mm");
    file.Write<double>("/strokes/1/arc_mm", {2}, {0.0, 1.0}, "mm");
    h5::Table runs = file.OpenDataset("/writing/runs").ReadTable();
    h5::Table without;
    for (const h5::Column& c : runs.columns()) {
      if (c.name == "outcome") continue;
      std::visit(
          [&](const auto& v) {
            if constexpr (std::is_same_v<typename std::decay_t<decltype(v)>::value_type,
                                         std::string>) {
              without.Add(c.name, v);
            } else {
              without.Add(c.name, v, c.units);
            }
          },
          c.values);
    }
    file.WriteTable("/writing/runs", without);
    file.Close();
  }
  EXPECT_EQ(Run("dataset validate damaged.h5", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("error: /strokes/1/arc_mm: dimension 0 is 2, but S<k>"));
  EXPECT_THAT(output, HasSubstr("error: /writing/runs: missing field 'outcome'"));

  // A plan without a program.
  PlanFileData old = plan;
  old.program.clear();
  WritePlanFile(dir_->File("old.h5"), old);
  EXPECT_EQ(Run("write old.h5 --robot " + robot.address() + " --yes", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("old.h5: the plan has no robot program"));
}

TEST_F(PlanCli, BadInputIsOneClearLine) {
  const auto refused = [](const std::string& args, const std::string& message, int code = 1) {
    std::string output;
    EXPECT_EQ(Run(args, &output), code) << args << "\n" << output;
    EXPECT_THAT(output, HasSubstr(message)) << args;
  };
  refused("plan A --model model.h5 -o a.h5", "'A' (U+0041) is not in hanzi-writer-data");
  refused("plan 永 --model missing.h5 -o a.h5", "missing.h5");
  {
    std::ofstream bad(dir_->File("bad.json"));
    bad << R"({"strokes": ["M 0 0 L 10 0 Q 5"], "medians": [[[0, 0], [5, 5]]]})";
  }
  refused("plan --json bad.json --model model.h5 -o a.h5", "bad.json: stroke 1: bad SVG path");
  refused("plan 永 --model model.h5 -o a.h5 --size-mm 600", "off the sheet");
  refused("plan 永 --model model.h5 -o a.h5 --method fastest", "unknown planner method 'fastest'");
  refused("plan 永 --model model.h5", "plan needs --model MODEL and -o PLAN", 2);
  // plan evaluate-offset takes the planner's flags as plan does, checked
  // before any session is drawn.
  refused("plan evaluate-offset --method fastest", "unknown planner method 'fastest'");
  refused("plan evaluate-offset --lambda 1,2", "--lambda '1,2': expected");
  EXPECT_FALSE(fs::exists(dir_->File("a.h5")));
}

}  // namespace
}  // namespace brushlab
