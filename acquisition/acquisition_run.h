#pragma once

// Streaming a robot program to a GRBL controller, recording every completed
// stroke durably: a session's grid (`brushlab acquire run`) or a plan's
// characters (`brushlab write`, planner/plan_writing.h).
//
// The lines go out by GRBL's character-counting protocol (grbl.h), code
// lines without their comments and spaces, so that the controller's
// planner buffer stays filled while the brush is on the paper. A GRBL `ok` only means a line was parsed into the planner, so a
// stroke counts as completed when the controller acknowledges the line that
// ends it (a G4 after all its motion: GRBL answers a G4 only once every
// motion before it has finished and the dwell is over). Before a stroke's
// first byte is sent, every line before it is acknowledged and the stroke is
// recorded as started; after its ending line is acknowledged, as completed.
// Either record is committed (the file's crash-safe write) before anything
// else goes out, so a crash, kill -9 or lost connection never loses a
// completed stroke, never marks an unfinished one as done, and at most one
// stroke is ever under way. Program pauses (M0) are met the same way: every
// line before them acknowledged, the operator asked, then cycle start.
//
// A run that cannot go on stops with the brush lifted where the link still
// works: an operator stop (Ctrl-C), an `error:N`, an `ALARM:N`, the
// controller's greeting mid-run (it reset itself), a cut-off status report
// or a reply that is none of the protocol's. The stop is a feed hold, a wait
// until the machine stands still (Hold:0), a soft reset (which keeps the
// position at a standstill and drops the queued lines), `$X` if the
// controller is in alarm, and a relative lift of lift_mm; what happened is
// recorded in words with the line. After a lost connection the position is
// unknown: the run records the last acknowledged line and the last reported
// position and sends nothing more.
//
// Resuming is the operator's explicit step: it waits for the machine to
// stand still (or resets it), re-homes ($H), sends the program's preamble
// again (modal state G21/G90/feed mode, lift, inking), turns strokes left
// started into interrupted ones (possibly half drawn; never drawn twice) and
// continues with the first pending stroke.
//
// Progress and time left come from acknowledged lines and the motion-time
// model of motion_time.h, not from lines sent: at each completed stroke (a
// moment at which the machine has run every acknowledged line) the model's
// time of the lines still to run, scaled by how long the machine took for
// the model's time since the first stroke this run completed (what comes
// before it happens once: travel from a start the model does not know,
// homing, the first inking), plus the sender's own cost still to
// come (the record's commits, two a stroke, at the mean cost measured so
// far). The machine's time is the run's time without the commits and the
// operator's pauses: at a fast virtual robot the commits would otherwise
// pass for slow motion. Every time is read on the link's clock
// (Transport::Now).

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/grbl.h"
#include "acquisition/motion_time.h"
#include "datasets/session.h"

namespace brushlab {

struct RunProgress {
  std::size_t completed = 0;  // strokes completed, all runs
  std::size_t total = 0;
  int stroke = -1;            // the stroke just completed
  // Time left, s, < 0 when unknown: the model's, scaled by this run's pace,
  // and the commits still to come.
  double seconds_left = -1;
  // The model's own figure, s.
  double model_seconds_left = -1;
  // Time since the run began streaming, without the operator's pauses, s.
  double elapsed_s = 0;
  // Of that, the time the record's commits took, s.
  double commit_s = 0;
};

struct RunOptions {
  // tcp://HOST:PORT or serial:///dev/ttyX?baud=115200[&dtr=off].
  std::string robot;
  // When set, the run talks through the link this returns instead of
  // opening `robot` (which then only names it in the record): the virtual
  // robot in virtual time (virtual_time_robot.h), for figures and tests.
  std::function<std::unique_ptr<Transport>()> open_transport;
  // Continue an interrupted run (see above).
  bool resume = false;
  // Re-home before resuming; without it `confirm` must vouch for the position.
  bool home_on_resume = true;
  // Seconds to wait for the connection.
  double connect_timeout_s = 5.0;
  // No byte from the controller for this long, while status is asked every
  // second, means it is gone, s.
  double silence_timeout_s = 10.0;
  StreamingProtocol protocol = StreamingProtocol::kCharacterCounting;
  // The controller's receive buffer, bytes; 0: what its first status report
  // says when idle (Bf), else GRBL 1.1's 128.
  int rx_buffer_bytes = 0;
  // For the time-left figure: the machine's acceleration and rates.
  MotionTimeOptions motion;
  // How far the brush is lifted when a run stops, mm (relative, G91): the
  // grid's deepest pressure (15 mm) and a safe height of 10 mm.
  double lift_mm = 25.0;
  // Set (e.g. by Ctrl-C) to stop: feed hold, lift the brush, record.
  const std::atomic<bool>* stop = nullptr;
  // Called after every completed stroke.
  std::function<void(const RunProgress&)> progress;
  // Asks the operator to act (change the sheet at a program pause, confirm
  // the position on resume); returns false to stop the run. Unset: go on.
  std::function<bool(const std::string& request)> confirm;

  void Check() const;
};

struct RunSummary {
  std::size_t completed_before = 0;  // strokes completed by earlier runs
  std::size_t completed_now = 0;     // by this run
  std::size_t interrupted = 0;       // strokes left interrupted, all runs
  std::size_t total = 0;
  std::string outcome;
  double seconds = 0.0;
  // What the link found worth telling (a serial open that reset the board).
  std::vector<std::string> notes;

  bool IsUsable() const { return outcome == "completed"; }
  std::string BriefReport() const;
};

// Where a run's record lives.
class RunRecordStore {
 public:
  virtual ~RunRecordStore() = default;
  // The file, for messages.
  virtual const std::string& path() const = 0;
  // Durable on return (a crash-safe write of the file).
  virtual void Commit(const AcquisitionRecord& record) = 0;
};

// What is to be drawn.
struct ProgramJob {
  // The sheet of every stroke the program draws (its size is the number of
  // strokes).
  std::vector<int> stroke_sheets;
  // What earlier runs recorded, if any.
  std::optional<AcquisitionRecord> existing;
};

// Streams `program` (the record's stored program when resuming) to the
// robot, committing to `store`. Throws brushlab::Error, with everything
// done so far recorded, when the run cannot finish: unreachable robot,
// controller error or alarm (naming the line and the controller's message),
// lost connection, operator stop.
RunSummary RunProgram(RunRecordStore& store, const ProgramJob& job,
                      const std::vector<ProgramLineRecord>& program, const RunOptions& options);

// RunProgram on a session file: the plan's strokes, the record in
// /acquisition.
RunSummary RunAcquisition(const std::string& session_path,
                          const std::vector<ProgramLineRecord>& program, const RunOptions& options);

// Whether a line is a program pause (M0 or M1 outside comments).
bool IsProgramPause(const std::string& line);

}  // namespace brushlab
