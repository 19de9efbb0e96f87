// Acquisition runs against the virtual robot over loopback
// (tests/served_robot.h): a full session, resumption after a dropped
// connection, a controller error and a kill -9 of the client, GRBL's
// buffers, and the bad inputs a run must survive, checked against the
// virtual robot's own count of what it drew.

#include "acquisition/acquisition_run.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "datasets/error.h"
#include "tests/served_robot.h"

namespace brushlab {
namespace {

using test::ProgramOf;
using test::ServedRobot;
using AcquisitionRun = test::AcquisitionRunTest;

TEST_F(AcquisitionRun, FullDefaultSessionOverLoopback) {
  MakeSession();
  // Every row of the plan is drawn: the grid's 150 strokes and the
  // registration marks the default layout adds.
  const std::size_t rows = plan_.strokes.size();
  ASSERT_GT(rows, plan_.grid.size());
  ServedRobot robot(plan_);
  std::size_t progress_calls = 0;
  RunOptions options = Options(robot.address());
  double model_left = 1e30;
  options.progress = [&](const RunProgress& p) {
    ++progress_calls;
    EXPECT_EQ(p.total, rows);
    EXPECT_EQ(p.completed, progress_calls);
    // The model's time left only shrinks, and ends near nothing (parking).
    EXPECT_GE(p.model_seconds_left, 0.0);
    EXPECT_LE(p.model_seconds_left, model_left + 1e-9);
    model_left = p.model_seconds_left;
  };
  const RunSummary summary = RunAcquisition(path_, ProgramOf(plan_), options);
  EXPECT_TRUE(summary.IsUsable()) << summary.BriefReport();
  EXPECT_EQ(summary.completed_now, rows);
  EXPECT_EQ(progress_calls, rows);
  EXPECT_LT(model_left, 60.0);
  const AcquisitionRecord record = Record();
  EXPECT_EQ(record.NumCompleted(), rows);
  ASSERT_EQ(record.runs.size(), 1u);
  EXPECT_EQ(record.runs[0].outcome, "completed");
  EXPECT_FALSE(record.runs[0].last_position.empty());
  ExpectDrawnOnce(robot);
  // The robot dwelt where the plan says, at the planned pressure and
  // inclination (true brush length = the plan's; no placement error here),
  // to the resolution of the program's numbers (1e-4 mm, 1e-4 deg).
  for (const PlannedStroke& s : plan_.strokes) {
    const DrawnStroke drawn = robot.Drawn(s.stroke);
    ASSERT_TRUE(drawn.dwelt) << s.stroke;
    EXPECT_EQ(drawn.sheet, s.sheet);
    EXPECT_NEAR(drawn.dwell_x_mm, s.x_mm, 1e-3) << s.stroke;
    EXPECT_NEAR(drawn.dwell_y_mm, s.y_mm, 1e-3) << s.stroke;
    EXPECT_NEAR(drawn.pressure_mm, s.pressure_mm, 1e-3) << s.stroke;
    EXPECT_NEAR(drawn.inclination_deg, s.inclination_deg, 1e-3) << s.stroke;
    EXPECT_NEAR(std::remainder(drawn.heading_deg - s.direction_deg, 360.0), 0.0, 1e-3);
  }
  // Running again without --resume is refused; with it there is nothing left.
  EXPECT_THROW(RunAcquisition(path_, ProgramOf(plan_), options), Error);
  options.resume = true;
  EXPECT_EQ(RunAcquisition(path_, ProgramOf(plan_), options).completed_now, 0u);
}

TEST_F(AcquisitionRun, ResumeAfterADroppedConnection) {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {2, 4, 6, 8};
  MakeSession(grid);
  const auto program = ProgramOf(plan_);
  std::uniform_int_distribution<int> line(20, static_cast<int>(program.size()) - 20);
  VirtualControllerOptions faults;
  faults.drop_at_line = line(test::Rng());
  ServedRobot robot(plan_, faults);
  try {
    RunAcquisition(path_, program, Options(robot.address()));
    FAIL() << "expected the run to stop";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("connection lost"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  AcquisitionRecord record = Record();
  ASSERT_EQ(record.runs.size(), 1u);
  EXPECT_EQ(record.runs[0].outcome, "connection lost");
  EXPECT_EQ(record.runs[0].last_acknowledged_line, faults.drop_at_line - 2);
  const std::size_t done = record.NumCompleted();
  EXPECT_LT(done, plan_.strokes.size());
  ExpectDrawnOnce(robot);

  RunOptions resume = Options(robot.address());
  resume.resume = true;
  const RunSummary summary = RunAcquisition(path_, program, resume);
  EXPECT_TRUE(summary.IsUsable());
  record = Record();
  EXPECT_EQ(record.runs.size(), 2u);
  EXPECT_TRUE(record.runs[1].resumed);
  EXPECT_EQ(record.NumCompleted() + summary.interrupted, plan_.strokes.size());
  EXPECT_LE(summary.interrupted, 1u);
  EXPECT_GE(record.NumCompleted(), done);
  ExpectDrawnOnce(robot);
}

TEST_F(AcquisitionRun, ResumeAfterAControllerError) {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {2, 4, 6};
  MakeSession(grid);
  const auto program = ProgramOf(plan_);
  VirtualControllerOptions faults;
  faults.error_at_line = static_cast<int>(program.size()) / 2;
  ServedRobot robot(plan_, faults);
  try {
    RunAcquisition(path_, program, Options(robot.address()));
    FAIL() << "expected the run to stop";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("error:20"), std::string::npos) << message;
    EXPECT_NE(message.find("line " + std::to_string(faults.error_at_line)), std::string::npos)
        << message;
  }
  EXPECT_EQ(Record().runs[0].outcome, "controller error");
  RunOptions resume = Options(robot.address());
  resume.resume = true;
  EXPECT_TRUE(RunAcquisition(path_, program, resume).IsUsable());
  ExpectDrawnOnce(robot);
}

TEST_F(AcquisitionRun, KillNineOfTheClientNeverLosesOrRedrawsAStroke) {
  GridOptions grid;
  grid.inclinations_deg = {10, 20, 30, 40, 50};
  grid.pressures_mm = {2, 4, 6, 8, 10, 12};
  MakeSession(grid);
  ServedRobot robot(plan_);
  // A run of these 30 strokes takes from half a second (idle machine) to
  // several: the kills land before, inside and after runs.
  std::uniform_int_distribution<int> delay_ms(20, 300);
  int killed_mid_run = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      RunOptions options = Options(robot.address());
      // The operator resumes once a run is on record (a client killed
      // before its first commit leaves none: then it starts afresh).
      options.resume = ReadAcquisition(OpenSessionFile(path_)).has_value();
      try {
        RunAcquisition(path_, ProgramOf(plan_), options);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "run %d ended: %s\n", attempt, e.what());
        _exit(1);
      }
      _exit(0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(test::Rng())));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    if (WIFSIGNALED(status) && Record().NumCompleted() < plan_.strokes.size()) ++killed_mid_run;
    ExpectDrawnOnce(robot);
  }
  EXPECT_GE(killed_mid_run, 1) << "no kill landed during a run: the test tested nothing";
  RunOptions options = Options(robot.address());
  options.resume = ReadAcquisition(OpenSessionFile(path_)).has_value();
  const RunSummary summary = RunAcquisition(path_, ProgramOf(plan_), options);
  EXPECT_TRUE(summary.IsUsable());
  const AcquisitionRecord record = Record();
  EXPECT_EQ(record.NumCompleted() + summary.interrupted, plan_.strokes.size());
  ExpectDrawnOnce(robot);
}

// The serial path: the same protocol over a pseudo-terminal.
TEST_F(AcquisitionRun, SerialPortSession) {
  GridOptions grid;
  grid.inclinations_deg = {10, 40};
  grid.pressures_mm = {3, 12};
  MakeSession(grid);
  const ServedRobot robot(plan_, ServedRobot::Options{{}, 0.0, /*serial=*/true});
  RunOptions options = Options(robot.address());
  options.connect_timeout_s = 1.0;
  const RunSummary summary = RunAcquisition(path_, ProgramOf(plan_), options);
  EXPECT_TRUE(summary.IsUsable()) << summary.BriefReport();
  // The 2 x 2 grid and its sheet's registration marks.
  EXPECT_EQ(Record().NumCompleted(), plan_.strokes.size());
  ExpectDrawnOnce(robot);
}

// Character counting against GRBL's buffers: a stroke of 60 short segments
// keeps the planner full (15 blocks) and the receive buffer never
// overflows (no byte dropped), with more than one line in flight.
TEST_F(AcquisitionRun, CharacterCountingFillsThePlannerWithoutOverflow) {
  GridOptions grid;
  grid.inclinations_deg = {10};
  grid.pressures_mm = {4};
  MakeSession(grid);
  const ServedRobot robot(plan_, ServedRobot::Options{{}, /*time_scale=*/0.2, false});
  const PlannedStroke& s = plan_.strokes[0];
  const auto number = [](double v) { return std::to_string(v); };
  const double touch = ToolPointZ(0, 0, robot.brush().geometry.brush_length_mm);
  const double pressed = ToolPointZ(2, 0, robot.brush().geometry.brush_length_mm);
  const double x0 = s.x_mm + 40.0, y = s.y_mm + 50.0;  // the default sheet origin
  std::vector<ProgramLineRecord> program = {
      {"G21 G90 G94", -1, false},
      {"(stroke 0: 60 short segments, sheet 0)", 0, false},
      {"G0 X" + number(x0) + " Y" + number(y) + " Z" + number(touch + 10), 0, false},
      {"G1 Z" + number(touch) + " F300", 0, false},
      {"G1 Z" + number(pressed) + " F300", 0, false}};
  for (int i = 1; i <= 60; ++i) {
    program.push_back({"G1 X" + number(x0 - 0.5 * i) + " Y" + number(y) + " F600", 0, false});
  }
  program.push_back({"G0 Z" + number(touch + 10), 0, false});
  program.push_back({"G4 P0.01", 0, true});
  program.push_back({"M2", -1, false});
  EXPECT_TRUE(RunAcquisition(path_, program, Options(robot.address())).IsUsable());
  const ControllerStats stats = robot.Stats();
  EXPECT_EQ(stats.max_blocks_queued, 15);
  EXPECT_EQ(stats.rx_bytes_dropped, 0);
  EXPECT_LE(stats.rx_max_bytes, 127);
  EXPECT_GT(stats.rx_max_bytes, 40);  // more than one line in flight
  EXPECT_EQ(Record().NumCompleted(), 1u);
  EXPECT_EQ(robot.TouchdownsOf(0), 1);
}

// Bad answers in the middle of a stroke: the run stops with the brush
// lifted, records what happened in words with the line, and --resume
// finishes without drawing any stroke twice.
TEST_F(AcquisitionRun, ControllerFaultsMidStrokeStopLiftedAndResume) {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {3, 6};
  struct Case {
    std::string name;
    int VirtualControllerOptions::*fault;
    std::string outcome;
    std::string words;
    double time_scale;
  };
  const std::vector<Case> cases = {
      {"error", &VirtualControllerOptions::error_at_line, "controller error", "error:20", 0.0},
      {"limit", &VirtualControllerOptions::hard_limit_at_line, "alarm", "ALARM:1", 0.0},
      {"reset", &VirtualControllerOptions::reset_at_line, "", "reset", 0.0},
      {"garble", &VirtualControllerOptions::garble_at_line, "controller error", "garbage", 0.0},
      // Status is asked every second while waiting: a slower machine.
      {"cut", &VirtualControllerOptions::cut_status_at_line, "controller error", "cut-off", 0.05},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    path_ = dir_.File(c.name + ".h5");
    plan_ = MakeGridPlan(grid, LayoutOptions());
    CreateSessionFile(path_, {}, plan_);
    const auto program = ProgramOf(plan_);
    // A line of stroke 1's body, the brush on the paper.
    std::size_t line = 0;
    while (line < program.size() && !(program[line].stroke == 1 &&
                                      program[line].text.find("G1") == 0 &&
                                      program[line].text.find("Z") != std::string::npos)) {
      ++line;
    }
    line += 2;
    ASSERT_LT(line, program.size());
    VirtualControllerOptions faults;
    faults.*c.fault = static_cast<int>(line) + 1;
    const ServedRobot robot(plan_, ServedRobot::Options{faults, c.time_scale, false});
    try {
      RunAcquisition(path_, program, Options(robot.address()));
      FAIL() << "expected the run to stop";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
    }
    const AcquisitionRecord record = Record();
    if (!c.outcome.empty()) {
      EXPECT_EQ(record.runs.back().outcome, c.outcome);
    }
    EXPECT_NE(record.runs.back().message.find("line "), std::string::npos)
        << record.runs.back().message;
    EXPECT_NE(record.runs.back().message.find("the brush is lifted"), std::string::npos)
        << record.runs.back().message;
    EXPECT_TRUE(robot.BrushLifted());
    ExpectDrawnOnce(robot);
    RunOptions resume = Options(robot.address());
    resume.resume = true;
    const RunSummary summary = RunAcquisition(path_, program, resume);
    EXPECT_TRUE(summary.IsUsable()) << summary.BriefReport();
    EXPECT_EQ(Record().NumCompleted() + summary.interrupted, plan_.strokes.size());
    ExpectDrawnOnce(robot);
  }
}

TEST_F(AcquisitionRun, UnreachableRobotFailsInSeconds) {
  MakeSession();
  // A port nobody listens on: bound here and held for the whole test (so no
  // test running beside this one can take it), but never listened on, so a
  // connection to it is refused.
  const int probe = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(probe, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(probe, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  socklen_t length = sizeof(address);
  getsockname(probe, reinterpret_cast<sockaddr*>(&address), &length);
  struct ClosePort {
    int fd;
    ~ClosePort() { close(fd); }
  } hold{probe};
  const auto start = std::chrono::steady_clock::now();
  try {
    RunAcquisition(path_, ProgramOf(plan_),
                   Options("tcp://127.0.0.1:" + std::to_string(ntohs(address.sin_port))));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_EQ(Record().runs.back().outcome, "connection lost");
  EXPECT_THROW(RunAcquisition(path_, ProgramOf(plan_), Options("ftp://robot")), Error);
}

// A TCP peer that accepts and then answers every line with `answer` (or
// nothing at all).
class FakeController {
 public:
  explicit FakeController(std::string answer) : answer_(std::move(answer)) {
    server_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(server_, reinterpret_cast<sockaddr*>(&address), sizeof(address));
    listen(server_, 1);
    socklen_t length = sizeof(address);
    getsockname(server_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] {
      const int client = accept(server_, nullptr, nullptr);
      char buffer[1024];
      while (!stop_) {
        const ssize_t n = recv(client, buffer, sizeof(buffer), MSG_DONTWAIT);
        if (n == 0) break;
        if (n > 0 && !answer_.empty()) send(client, answer_.data(), answer_.size(), MSG_NOSIGNAL);
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      close(client);
    });
  }
  ~FakeController() {
    stop_ = true;
    shutdown(server_, SHUT_RDWR);
    thread_.join();
    close(server_);
  }
  std::string address() const { return "tcp://127.0.0.1:" + std::to_string(port_); }

 private:
  std::string answer_;
  int server_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(AcquisitionRun, GarbageAndSilenceAreClearErrors) {
  MakeSession();
  {
    FakeController garbage("what?\r\nhuh\r\n");
    RunOptions options = Options(garbage.address());
    options.connect_timeout_s = 0.5;
    try {
      RunAcquisition(path_, ProgramOf(plan_), options);
      FAIL() << "expected an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("garbage"), std::string::npos) << e.what();
    }
  }
  {
    FakeController silent("");
    RunOptions options = Options(silent.address());
    options.connect_timeout_s = 0.5;
    options.silence_timeout_s = 1.0;
    options.resume = true;
    const auto start = std::chrono::steady_clock::now();
    try {
      RunAcquisition(path_, ProgramOf(plan_), options);
      FAIL() << "expected an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("stopped answering"), std::string::npos) << e.what();
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  }
  const AcquisitionRecord record = Record();
  EXPECT_EQ(record.NumCompleted(), 0u);
  EXPECT_TRUE(ValidateFile(path_).IsValid());
}

TEST_F(AcquisitionRun, StalledControllerIsALostConnection) {
  GridOptions grid;
  grid.inclinations_deg = {10};
  grid.pressures_mm = {2, 4};
  MakeSession(grid);
  VirtualControllerOptions faults;
  faults.stall_at_line = 30;
  ServedRobot robot(plan_, faults);
  RunOptions options = Options(robot.address());
  options.silence_timeout_s = 1.0;
  try {
    RunAcquisition(path_, ProgramOf(plan_), options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("stopped answering"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Record().runs.back().outcome, "connection lost");
}

TEST_F(AcquisitionRun, NothingToResumeAndBrokenSessions) {
  MakeSession();
  RunOptions options = Options("tcp://127.0.0.1:1");
  options.resume = true;
  try {
    RunAcquisition(path_, ProgramOf(plan_), options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nothing to resume"), std::string::npos) << e.what();
  }
  {
    h5::File file = h5::File::Open(path_, h5::File::Access::kReadWrite);
    file.Remove("/plan/strokes");
    file.Close();
  }
  try {
    RunAcquisition(path_, {}, Options("tcp://127.0.0.1:1"));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/plan/strokes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace brushlab
