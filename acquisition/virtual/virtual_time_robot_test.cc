#include "acquisition/virtual/virtual_time_robot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "acquisition/acquisition_run.h"
#include "acquisition/kinematics.h"

namespace brushlab {
namespace {

using std::chrono::milliseconds;

// A record kept in memory.
class MemoryStore : public RunRecordStore {
 public:
  const std::string& path() const override { return path_; }
  void Commit(const AcquisitionRecord& record) override { record_ = record; }
  const AcquisitionRecord& record() const { return record_; }

 private:
  std::string path_ = "(in memory)";
  AcquisitionRecord record_;
};

// The link's clock follows the bytes: each way, the latency and 10 bits a
// byte at the baud rate.
TEST(VirtualTimeRobot, BytesTakeTheLinksTime) {
  VirtualTimeLinkOptions link;
  link.latency_s = 0.005;
  link.baud = 115200;
  VirtualTimeRobot robot({}, link);
  GrblClient client(robot.Connect());
  const double byte_s = 10.0 / 115200;
  // "\r\nGrbl 1.1h ['$' for help]\r\n"
  const std::string greeting = VirtualController::Greeting();
  EXPECT_EQ(client.AwaitGreeting(milliseconds(1000)), greeting);
  EXPECT_NEAR(robot.now_s(), 0.005 + (greeting.size() + 4) * byte_s, 1e-9);
  const double sent = robot.now_s();
  const GrblReply reply = client.Execute("G21");
  EXPECT_EQ(reply.kind, GrblReply::Kind::kOk);
  // "G21\n" there, "ok\r\n" back.
  EXPECT_NEAR(robot.now_s() - sent, 2 * 0.005 + 8 * byte_s, 1e-9);
}

// A move runs in machine time while the sender waits: the G4 after it is
// answered once the trapezoid is over (10 mm at 10 mm/s, 500 mm/s²: 1.02 s).
TEST(VirtualTimeRobot, MachineTimePassesWhileTheSenderWaits) {
  VirtualTimeLinkOptions link;
  link.latency_s = 0.002;
  VirtualTimeRobot robot({}, link);
  GrblClient client(robot.Connect());
  client.AwaitGreeting(milliseconds(1000));
  ASSERT_EQ(client.Execute("G1 X10 Y0 Z100 F600").kind, GrblReply::Kind::kOk);
  const double parsed = robot.now_s();
  ASSERT_EQ(client.Execute("G4 P0").kind, GrblReply::Kind::kOk);
  // The move began when its line arrived, 2 ms before its `ok` came back;
  // the G4 was sent when the `ok` came, and its `ok` left when the move
  // ended.
  const double move_s = 10.0 / 10.0 + 10.0 / 500.0;
  EXPECT_NEAR(robot.now_s(), parsed - 0.002 + move_s + 0.002, 0.002);
  EXPECT_NEAR(robot.controller().pose().x, 10.0, 1e-9);
  // A status report in between does not disturb it.
  const auto status = client.QueryStatus(milliseconds(100));
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->state, "Idle");
}

// One stroke of many 0.5 mm segments at 60 mm/s (8.3 ms each), the brush
// pressed 2 mm into the paper.
std::vector<ProgramLineRecord> SegmentedStroke(int segments) {
  const RollPitch ab = RollPitchFor(10, 0);
  const double pressed = ToolPointZ(2, 10, 40);
  std::vector<ProgramLineRecord> program;
  program.push_back({"G21 G90 G94", -1, false});
  program.push_back({"(stroke 0: test, sheet 0)", 0, false});
  program.push_back({"G0 X100 Y100 Z" + std::to_string(pressed + 20) + " A" +
                         std::to_string(ab.roll_deg) + " B" + std::to_string(ab.pitch_deg),
                     0, false});
  program.push_back({"G1 Z" + std::to_string(pressed) + " F600", 0, false});
  for (int i = 1; i <= segments; ++i) {
    // A gentle arc: corners of about 0.6 degree, taken near full speed.
    const double angle = 0.01 * i;
    program.push_back({"G1 X" + std::to_string(100 + 50 * std::sin(angle)) + " Y" +
                           std::to_string(150 - 50 * std::cos(angle)) + " F3600",
                       0, false});
  }
  program.push_back({"G0 Z60", 0, false});
  program.push_back({"G4 P0.01", 0, true});
  program.push_back({"M2", -1, false});
  return program;
}

struct Written {
  RunSummary summary;
  ControllerStats stats;
  AcquisitionRecord record;
};

Written Write(const VirtualTimeLinkOptions& link, StreamingProtocol protocol) {
  VirtualControllerOptions controller;
  controller.brush_length_mm = 40;
  VirtualTimeRobot robot(controller, link);
  MemoryStore store;
  ProgramJob job;
  job.stroke_sheets = {0};
  RunOptions run;
  run.robot = "virtual time";
  run.open_transport = [&robot] { return robot.Connect(); };
  run.protocol = protocol;
  Written written;
  written.summary = RunProgram(store, job, SegmentedStroke(300), run);
  written.stats = robot.controller().stats();
  written.record = store.record();
  return written;
}

// Over a link with 5 ms latency each way at 115200 baud, character
// counting keeps GRBL's 15-block planner filled: the brush never stands on
// the paper, and it stays there no longer than with a sender that has no
// latency at all. Waiting for each `ok` (a round trip and a line's time on
// the wire for every 8.3 ms segment) slows the brush on the paper, at most
// segments.
TEST(VirtualTimeRobot, CharacterCountingKeepsThePlannerFilled) {
  VirtualTimeLinkOptions slow;
  slow.latency_s = 0.005;
  slow.baud = 115200;
  const Written filled = Write({}, StreamingProtocol::kCharacterCounting);
  const Written counted = Write(slow, StreamingProtocol::kCharacterCounting);
  const Written waited = Write(slow, StreamingProtocol::kSendResponse);
  for (const Written* w : {&filled, &counted, &waited}) {
    EXPECT_EQ(w->summary.outcome, "completed");
    ASSERT_EQ(w->record.strokes.size(), 1u);
    EXPECT_EQ(w->record.strokes[0].state, StrokeState::kCompleted);
  }
  const auto paper_s = [](const Written& w) { return w.stats.brush_down_s + w.stats.starved_s; };
  // 150 mm of arc at 60 mm/s, and the plunge's last 2 mm at 10 mm/s, the
  // lift's first at the rapid rate.
  EXPECT_GT(paper_s(filled), 2.5 + 0.2);
  EXPECT_LT(paper_s(filled), 2.5 + 0.2 + 0.2);
  EXPECT_EQ(filled.stats.starved_moments, 0);
  EXPECT_EQ(counted.stats.starved_moments, 0);
  EXPECT_EQ(counted.stats.slowed_blocks, 0);
  // GRBL's planner slows the brush rather than run dry: the segments come
  // one a round trip, and it must be able to stop at the end of the last.
  EXPECT_EQ(waited.stats.starved_moments, 0);
  EXPECT_GT(waited.stats.slowed_blocks, 150);
  EXPECT_NEAR(paper_s(counted), paper_s(filled), 0.01);
  EXPECT_GT(paper_s(waited), 1.3 * paper_s(filled));
}

// Strokes alike: travel, a pressed line of `segments` 0.5 mm segments, a
// dwell, up; each stroke's G4 its end.
std::vector<ProgramLineRecord> AlikeStrokes(int strokes, int segments) {
  std::vector<ProgramLineRecord> program = {{"G21 G90 G94", -1, false}};
  for (int s = 0; s < strokes; ++s) {
    const double y = 100 + 10 * s;
    const std::string ys = " Y" + std::to_string(y);
    program.push_back({"(stroke " + std::to_string(s) + ": test, sheet 0)", s, false});
    program.push_back({"G0 X100" + ys + " Z60", s, false});
    program.push_back({"G1 Z30 F1200", s, false});
    for (int i = 1; i <= segments; ++i) {
      program.push_back({"G1 X" + std::to_string(100 + 0.5 * i) + ys + " F1800", s, false});
    }
    program.push_back({"G4 P1", s, false});
    program.push_back({"G0 Z60", s, false});
    program.push_back({"G4 P0.01", s, true});
  }
  program.push_back({"M2", -1, false});
  return program;
}

// A store whose commits take `commit_s` of the link's time.
class SlowStore : public MemoryStore {
 public:
  SlowStore(VirtualTimeRobot& robot, double commit_s) : robot_(robot), commit_s_(commit_s) {}
  void Commit(const AcquisitionRecord& record) override {
    robot_.Pass(commit_s_);
    MemoryStore::Commit(record);
  }

 private:
  VirtualTimeRobot& robot_;
  double commit_s_;
};

// At half-way the time left is the machine's time for the rest plus the
// commits still to come: with commits as long as a stroke's motion, the
// estimate still meets the time the rest really took (the virtual clock).
TEST(VirtualTimeRobot, TimeLeftCountsTheSendersCommits) {
  for (const double commit_s : {0.0, 3.0}) {
    VirtualTimeLinkOptions link;
    link.latency_s = 0.005;
    VirtualTimeRobot robot({}, link);
    SlowStore store(robot, commit_s);
    ProgramJob job;
    job.stroke_sheets.assign(8, 0);
    RunOptions run;
    run.robot = "virtual time";
    run.open_transport = [&robot] { return robot.Connect(); };
    double estimate_s = -1, half_s = 0;
    run.progress = [&](const RunProgress& p) {
      if (p.completed == 4 && estimate_s < 0) {
        estimate_s = p.seconds_left;
        half_s = robot.now_s();
        EXPECT_NEAR(p.commit_s, 8 * commit_s, 1e-6);  // 2 per stroke once streaming
      }
    };
    ASSERT_EQ(RunProgram(store, job, AlikeStrokes(8, 100), run).outcome, "completed");
    const double actual_s = robot.now_s() - half_s;
    EXPECT_GT(actual_s, 4 * (2 * commit_s + 2.0));
    EXPECT_NEAR(estimate_s, actual_s, 0.02 * actual_s) << "commits of " << commit_s << " s";
  }
}

}  // namespace
}  // namespace brushlab
