#pragma once

// Streaming a session's robot program to a GRBL controller, recording every
// completed stroke durably in the session (`brushlab acquire run`).
//
// A GRBL `ok` only means a line was queued, so a stroke counts as completed
// when the controller acknowledges the line that ends it (a G4 after all its
// motion: GRBL answers a G4 only once every motion before it has finished
// and the dwell is over). Before a stroke's first line is sent, the stroke
// is recorded as started; after its ending line is acknowledged, as
// completed. Either record is committed before the next line goes out, so a
// crash, kill -9 or lost connection never loses a completed stroke and never
// marks an unfinished one as done.
//
// After a lost connection the position is unknown: the run stops, records
// the last acknowledged line and the last reported position, and sends
// nothing more. Resuming is the operator's explicit step: it re-homes ($H),
// sends the program's preamble again (modal state G21/G90/feed mode, lift,
// inking), turns strokes left started into interrupted ones (possibly half
// drawn; never drawn twice) and continues with the first pending stroke.

#include <atomic>
#include <functional>
#include <string>

#include "datasets/session.h"

namespace brushlab {

struct RunProgress {
  std::size_t completed = 0;  // strokes completed in the session, all runs
  std::size_t total = 0;
  int stroke = -1;            // the stroke just completed
  double seconds_left = -1;   // estimate, < 0 when unknown
};

struct RunOptions {
  // tcp://HOST:PORT or serial:///dev/ttyX?baud=115200[&dtr=off].
  std::string robot;
  // Continue an interrupted session (see above).
  bool resume = false;
  // Re-home before resuming; without it `confirm` must vouch for the position.
  bool home_on_resume = true;
  // Seconds to wait for the connection.
  double connect_timeout_s = 5.0;
  // No byte from the controller for this long, while status is asked every
  // second, means it is gone, s.
  double silence_timeout_s = 10.0;
  // Set (e.g. by Ctrl-C) to stop: feed hold, lift the brush, record.
  const std::atomic<bool>* stop = nullptr;
  // Called after every completed stroke.
  std::function<void(const RunProgress&)> progress;
  // Asks the operator to act (change the sheet at a program pause, confirm
  // the position on resume); returns false to stop the run. Unset: go on.
  std::function<bool(const std::string& request)> confirm;
};

struct RunSummary {
  std::size_t completed_before = 0;  // strokes completed by earlier runs
  std::size_t completed_now = 0;     // by this run
  std::size_t interrupted = 0;       // strokes left interrupted, all runs
  std::size_t total = 0;
  std::string outcome;
  double seconds = 0.0;

  bool IsUsable() const { return outcome == "completed"; }
  std::string BriefReport() const;
};

// Streams `program` (the session's stored program when resuming) to the
// robot. Throws brushlab::Error, with everything done so far recorded in
// the session, when the run cannot finish: unreachable robot, controller
// error or alarm (naming the line and the controller's message), lost
// connection, operator stop.
RunSummary RunAcquisition(const std::string& session_path,
                          const std::vector<ProgramLineRecord>& program, const RunOptions& options);

}  // namespace brushlab
