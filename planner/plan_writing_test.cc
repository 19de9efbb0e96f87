#include "planner/plan_writing.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "datasets/error.h"
#include "planner/plan_file.h"
#include "planner/plan_program.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

// Two straight strokes of constant (d, θ), their footprints small squares
// about the tool points, on the layout's sheet.
std::vector<StrokeTrajectory> TwoStrokes() {
  std::vector<StrokeTrajectory> strokes;
  for (int k = 0; k < 2; ++k) {
    StrokeTrajectory s;
    s.stroke = k;
    for (int i = 0; i < 20; ++i) {
      PlannedSample p;
      p.tool = Vec2(100 + i, 100 + 30 * k);
      p.centre = p.tool;
      p.heading_deg = 0;
      p.pressure_mm = 2.0;
      p.inclination_deg = 8.0;
      for (int v = 0; v < 8; ++v) {
        p.footprint[static_cast<std::size_t>(v)] =
            p.tool + Vec2(std::cos(0.785398 * v), std::sin(0.785398 * v));
      }
      s.samples.push_back(p);
    }
    s.outline = {Vec2(99, 99 + 30 * k), Vec2(121, 99 + 30 * k), Vec2(121, 101 + 30 * k)};
    s.median = {Vec2(100, 100 + 30 * k), Vec2(119, 100 + 30 * k)};
    strokes.push_back(s);
  }
  return strokes;
}

class PlanWriting : public ::testing::Test {
 protected:
  void SetUp() override {
    PlanFileData plan;
    plan.text = "二";
    plan.method = "inside";
    plan.strokes = TwoStrokes();
    plan.program = ToProgramRecords(MakePlanProgram(plan.strokes, layout_));
    plan.has_sheet = true;
    plan.sheet_origin_x_mm = layout_.sheet_origin_x_mm;
    plan.sheet_origin_y_mm = layout_.sheet_origin_y_mm;
    plan.sheet_width_mm = layout_.sheet_width_mm;
    plan.sheet_height_mm = layout_.sheet_height_mm;
    WritePlanFile(path_, plan);
  }

  test::TempDir dir_;
  LayoutOptions layout_;
  std::string path_ = dir_.File("plan.h5");
};

// The virtual robot (instant machine time) writes both strokes, touching
// down once for each; the plan file records them completed.
TEST_F(PlanWriting, TheRobotWritesEveryStrokeAndThePlanRecordsIt) {
  VirtualRobotOptions robot;
  robot.time_scale = 0.0;
  robot.controller = ControllerOptionsFor(layout_, ShippedBrushProfile("fresh"));
  VirtualRobotServer server(robot);
  RunOptions options;
  options.robot = server.address();
  int progress = 0;
  options.progress = [&](const RunProgress&) { ++progress; };
  const RunSummary summary = WritePlan(path_, options);
  EXPECT_EQ(summary.completed_now, 2u);
  EXPECT_EQ(summary.total, 2u);
  EXPECT_EQ(progress, 2);
  const int drawn = server.Locked([](const VirtualController& c) {
    int touched_once = 0;
    for (const auto& [stroke, s] : c.strokes()) touched_once += s.touchdowns == 1;
    return touched_once;
  });
  EXPECT_EQ(drawn, 2);
  server.Stop();

  const PlanFileData back = ReadPlanFile(path_);
  ASSERT_TRUE(back.writing.has_value());
  EXPECT_EQ(back.writing->NumCompleted(), 2u);
  ASSERT_EQ(back.writing->strokes.size(), 2u);
  for (const StrokeRecord& s : back.writing->strokes) EXPECT_EQ(s.state, StrokeState::kCompleted);
  EXPECT_EQ(back.writing->runs.size(), 1u);
  // The plan itself is as it was.
  EXPECT_EQ(back.strokes.size(), 2u);
  EXPECT_EQ(back.program.size(), ReadPlanFile(path_).program.size());
}

TEST_F(PlanWriting, TheSheetsPlacementForTheOperator) {
  EXPECT_EQ(PlanSheetPlacement(path_),
            "sheet 420 x 297 mm, lower-left corner at x 40, y 50 mm of the machine frame");
  PlanFileData no_sheet;
  no_sheet.strokes = TwoStrokes();
  WritePlanFile(dir_.File("no_sheet.h5"), no_sheet);
  EXPECT_EQ(PlanSheetPlacement(dir_.File("no_sheet.h5")), "");
}

TEST_F(PlanWriting, APlanWithoutAProgramOrARobotIsRefused) {
  PlanFileData no_program;
  no_program.strokes = TwoStrokes();
  WritePlanFile(dir_.File("old.h5"), no_program);
  RunOptions options;
  options.robot = "tcp://127.0.0.1:1";
  try {
    WritePlan(dir_.File("old.h5"), options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("old.h5: the plan has no robot program (/program)"));
  }
  // Nobody listens: the run fails and says so; the plan records no stroke completed.
  options.connect_timeout_s = 0.5;
  EXPECT_THROW(WritePlan(path_, options), Error);
  const PlanFileData back = ReadPlanFile(path_);
  EXPECT_TRUE(!back.writing.has_value() || back.writing->NumCompleted() == 0);
}

}  // namespace
}  // namespace brushlab
