#pragma once

// Acquisition runs against the virtual robot served from a thread of the
// test, over loopback TCP or a pseudo-terminal: the robot, and a fixture
// holding a session file of a grid plan with the check every run's test
// makes. The virtual robot's own count of what it drew is the ground truth:
// every completed stroke drawn exactly once, none drawn twice. Shared by
// acquisition/acquisition_run_test.cc (the library) and
// tests/acquire_cli_test.cc (`brushlab acquire run`).

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "acquisition/acquisition_run.h"
#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/virtual_robot.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab::test {

// Body and reference line: the touch-downs of one completely drawn stroke.
constexpr int kTouchdownsPerStroke = 2;

inline std::vector<ProgramLineRecord> ProgramOf(const Plan& plan) {
  return ToProgramRecords(MakeRobotProgram(plan));
}

// A virtual robot served from a thread of the test: over TCP, or over a
// pseudo-terminal as a serial port; instant unless `time_scale` says.
class ServedRobot {
 public:
  struct Options {
    VirtualControllerOptions faults;
    double time_scale = 0.0;
    bool serial = false;
  };

  // Holds a brush of the plan's length with no placement error, and the
  // faults of `options`.
  ServedRobot(const Plan& plan, const Options& options) : brush_(PlanBrush(plan)) {
    VirtualRobotOptions robot;
    robot.time_scale = options.time_scale;
    robot.controller = ControllerOptionsFor(plan, brush_);
    robot.controller.drop_at_line = options.faults.drop_at_line;
    robot.controller.error_at_line = options.faults.error_at_line;
    robot.controller.stall_at_line = options.faults.stall_at_line;
    robot.controller.reset_at_line = options.faults.reset_at_line;
    robot.controller.garble_at_line = options.faults.garble_at_line;
    robot.controller.cut_status_at_line = options.faults.cut_status_at_line;
    robot.controller.hard_limit_at_line = options.faults.hard_limit_at_line;
    server_ = std::make_unique<VirtualRobotServer>(
        robot, options.serial ? VirtualRobotTransport::kPseudoTerminal : VirtualRobotTransport::kTcp);
    address_ = options.serial ? server_->address() + "?baud=115200&dtr=off" : server_->address();
  }
  explicit ServedRobot(const Plan& plan, const VirtualControllerOptions& faults = {})
      : ServedRobot(plan, Options{faults, 0.0, false}) {}
  const std::string& address() const { return address_; }
  const BrushProfile& brush() const { return brush_; }
  // The controller's state, read under the server's lock: a killed client's
  // last lines may still be in the server's hands.
  int TouchdownsOf(int stroke) const {
    return server_->Locked([&](const VirtualController& c) { return c.TouchdownsOf(stroke); });
  }
  Pose6 pose() const {
    return server_->Locked([](const VirtualController& c) { return c.pose(); });
  }
  DrawnStroke Drawn(int stroke) const {
    return server_->Locked([&](const VirtualController& c) { return c.strokes().at(stroke); });
  }
  ControllerStats Stats() const {
    return server_->Locked([](const VirtualController& c) { return c.stats(); });
  }
  // The tip of the true brush is above the paper.
  bool BrushLifted() const {
    const Pose6 p = pose();
    return p.z - brush_.geometry.brush_length_mm * BrushAxis({p.a, p.b}).z > 0.0;
  }

 private:
  static BrushProfile PlanBrush(const Plan& plan) {
    BrushProfile brush;
    brush.geometry.brush_length_mm = LayoutOptions::FromNamedValues(plan.layout).brush_length_mm;
    brush.placement = {0.0, 0.0};
    return brush;
  }

  BrushProfile brush_;
  std::unique_ptr<VirtualRobotServer> server_;
  std::string address_;
};

class AcquisitionRunTest : public ::testing::Test {
 protected:
  void MakeSession(const GridOptions& grid = GridOptions()) {
    path_ = dir_.File("s.h5");
    plan_ = MakeGridPlan(grid, LayoutOptions());
    CreateSessionFile(path_, {}, plan_);
  }
  RunOptions Options(const std::string& robot) {
    RunOptions options;
    options.robot = robot;
    options.silence_timeout_s = 3.0;
    return options;
  }
  // The session's acquisition record; a client killed before its first
  // commit leaves none: every stroke pending.
  AcquisitionRecord Record() {
    AcquisitionRecord record =
        ReadAcquisition(OpenSessionFile(path_)).value_or(AcquisitionRecord{});
    if (record.strokes.empty()) record.strokes.assign(plan_.strokes.size(), StrokeRecord{});
    return record;
  }

  // Every completed stroke drawn exactly once; nothing drawn twice; the
  // session valid.
  void ExpectDrawnOnce(const ServedRobot& robot) {
    const AcquisitionRecord record = Record();
    for (std::size_t n = 0; n < record.strokes.size(); ++n) {
      const int touchdowns = robot.TouchdownsOf(static_cast<int>(n));
      switch (record.strokes[n].state) {
        case StrokeState::kCompleted:
          EXPECT_EQ(touchdowns, kTouchdownsPerStroke) << "stroke " << n;
          break;
        case StrokeState::kPending:
          EXPECT_EQ(touchdowns, 0) << "stroke " << n;
          break;
        default:
          EXPECT_LE(touchdowns, kTouchdownsPerStroke) << "stroke " << n;
      }
    }
    const ValidationReport report = ValidateFile(path_);
    EXPECT_TRUE(report.IsValid()) << (report.issues.empty() ? "" : report.issues[0].ToString());
  }

  TempDir dir_;
  std::string path_;
  Plan plan_;
};

}  // namespace brushlab::test
