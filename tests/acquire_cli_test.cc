// `brushlab acquire run` as a user runs it, against the virtual robot over
// loopback (tests/served_robot.h); the run's library behaviour is tested
// beside it (acquisition/acquisition_run_test.cc).

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "tests/served_robot.h"

namespace brushlab {
namespace {

using test::ProgramOf;
using test::ServedRobot;
using AcquisitionCli = test::AcquisitionRunTest;

// Ctrl-C of `brushlab acquire run`: feed hold, brush lifted, run recorded
// as stopped, and a resume finishes the session.
TEST_F(AcquisitionCli, CtrlCHoldsLiftsAndRecords) {
  GridOptions grid;
  grid.inclinations_deg = {10, 20};
  grid.pressures_mm = {2, 4, 6};
  MakeSession(grid);
  const ServedRobot robot(plan_, ServedRobot::Options{{}, /*time_scale=*/0.05, false});  // ~1 s a stroke
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    execl(BRUSHLAB_EXE, BRUSHLAB_EXE, "acquire", "run", path_.c_str(), "--robot",
          robot.address().c_str(), "--yes", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Interrupt once the run is under way: a stroke done, others to go.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    const auto record = ReadAcquisition(OpenSessionFile(path_));
    if (record && record->NumCompleted() >= 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(child, SIGINT);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  AcquisitionRecord record = Record();
  EXPECT_EQ(record.runs.back().outcome, "stopped");
  EXPECT_LT(record.NumCompleted(), plan_.strokes.size());
  // The brush is off the paper.
  const Pose6 pose = robot.pose();
  const Axis3 axis = BrushAxis({pose.a, pose.b});
  EXPECT_GT(pose.z - robot.brush().geometry.brush_length_mm * axis.z, 0.0);
  RunOptions options = Options(robot.address());
  options.resume = true;
  const RunSummary summary = RunAcquisition(path_, ProgramOf(plan_), options);
  EXPECT_TRUE(summary.IsUsable());
  record = Record();
  EXPECT_EQ(record.NumCompleted() + summary.interrupted, plan_.strokes.size());
  ExpectDrawnOnce(robot);
}

}  // namespace
}  // namespace brushlab
