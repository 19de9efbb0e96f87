#pragma once

// The robot link's figures, measured on the virtual robot and printed by
// `brushlab robot evaluate` (never asserted as timings in tests):
//   - starvation: a plan's program written at given feeds over a link with
//     latency, by character counting and by waiting for each `ok`, in
//     virtual time (virtual_time_robot.h: the sender and the machine on one
//     event clock, so the figures are the protocol's, not the computer's
//     load): the times the planner ran empty with the brush on the paper
//     and more motion to come (the brush stands), the segments it ran
//     slower than more queued path allowed (GRBL slows before it runs dry),
//     and how much longer the brush stayed on the paper than with a planner
//     the sender keeps filled;
//   - interruptions: random kill -9 of the sender (`brushlab acquire run`,
//     `brushlab write`) and link drops over whole runs, checked against the
//     virtual robot's own count of what it drew: completed strokes lost,
//     strokes drawn twice, files that do not read back;
//   - time left: the sender's estimate at half-way against the time the rest
//     of the run really took, in virtual time (the machine's own time), or
//     in real time against a virtual robot running at a time scale.

#include <cstdint>
#include <string>
#include <vector>

#include "acquisition/grbl.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/virtual_controller.h"
#include "planner/plan_file.h"

namespace brushlab {

// The virtual robot's controller for the figures: GRBL 1.1's buffers.
struct LinkControllerOptions {
  int planner_blocks = 15;
  int rx_buffer_bytes = 128;
  // mm/s².
  double acceleration_mm_per_s2 = 500.0;
  // The true brush: a shipped profile name or a profile file.
  std::string brush = "fresh";
};

struct StarvationOptions {
  // The draw feeds the plan's strokes are written at, mm/s.
  std::vector<double> feeds_mm_per_s = {30.0, 60.0};
  // Latency of the link, each way, s.
  double latency_s = 0.005;
  // The serial line's rate, bit/s (GRBL 1.1's 115200); 0: no limit.
  int baud = 115200;
  std::vector<StreamingProtocol> protocols = {StreamingProtocol::kCharacterCounting,
                                              StreamingProtocol::kSendResponse};
  LinkControllerOptions controller;

  void Check() const;
};

struct StarvationRow {
  double feed_mm_per_s = 0.0;
  StreamingProtocol protocol = StreamingProtocol::kCharacterCounting;
  ControllerStats stats;
  // The brush's time on the paper (moving, or standing starved) when the
  // same program is written with a planner the sender keeps filled: the
  // same controller behind a link without latency or baud limit, s.
  double filled_paper_s = 0.0;
  // The write's machine time, s, and its outcome.
  double machine_s = 0.0;
  std::string outcome;

  // The brush's time on the paper, s, and how much of it the link cost
  // beyond a filled planner (the brush slowed or stopped by a short
  // planner; corners slow both runs alike), s.
  double PaperS() const { return stats.brush_down_s + stats.starved_s; }
  double SlowedS() const { return PaperS() - filled_paper_s; }
};

// Writes the plan's strokes (their samples as planned, the program made
// afresh at each feed) through the sender of acquisition_run.h on a
// virtual robot in virtual time.
std::vector<StarvationRow> EvaluateStarvation(const PlanFileData& plan,
                                              const StarvationOptions& options);
// EvaluateStarvation's rows as the table `brushlab robot evaluate` prints,
// under a header naming the plan (its file at `plan_path`), the link and
// the columns; lines ended by "\n".
std::string FormatStarvationTable(const std::string& plan_path, const PlanFileData& plan,
                                  const StarvationOptions& options);

struct InterruptionOptions {
  // Interruptions in all; each is a kill -9 of the sender or a link drop.
  // Runs that end by themselves before their interruption (a job's last
  // strokes) are not counted; at most three runs per interruption are made.
  int interruptions = 200;
  // Wall-clock budget for the interruptions, min: when it is spent the
  // figure counts what was done and the last job runs to its end.
  double budget_min = 30.0;
  // How long the last, uninterrupted run may take, min.
  double last_run_min = 10.0;
  // Fraction of them that are link drops.
  double drop_fraction = 0.5;
  // Each run is interrupted after a random delay in this range, ms.
  int min_delay_ms = 50;
  int max_delay_ms = 600;
  // The virtual robot's time scale when writing a plan (machine time runs
  // this many times slower than real time; 0: instant): a plan's few
  // strokes written instantly would mostly end before their interruption,
  // and at a time scale the interruptions land while lines are in flight
  // and the planner holds motion not yet run.
  double writing_time_scale = 0.01;
  // The acquisition job's grid (the default grid's session).
  GridOptions grid;
  // The brushlab executable the runs are made with.
  std::string brushlab_exe;
  // Where the sessions, plan copies and the runs' log go.
  std::string work_dir;
  std::uint64_t seed = 1;
  LinkControllerOptions controller;

  void Check() const;
};

struct InterruptionFigures {
  std::string job;  // "acquisition" (the default grid) or "writing" (a plan)
  int kills = 0;
  int drops = 0;
  int runs = 0;
  // The budget ran out before all the interruptions were made.
  bool budget_spent = false;
  // Wall-clock time of the whole figure, s.
  double seconds = 0.0;
  // Whole jobs done (a job done before the interruptions are spent starts
  // again on a fresh file and a fresh robot).
  int jobs = 0;
  int strokes_completed = 0;
  int strokes_interrupted = 0;
  // Strokes recorded completed and later not, or recorded completed but not
  // drawn whole by the robot.
  int completed_lost = 0;
  // Strokes the robot drew more than once (more touch-downs than one
  // drawing makes).
  int drawn_twice = 0;
  // Strokes the robot touched that the record calls pending.
  int unrecorded = 0;
  // Checks after which the file did not read back or validate.
  int invalid_files = 0;
  int checks = 0;

  std::string BriefReport() const;
};

// Interrupts runs of the grid's session (`acquire run`), or of the plan at
// `plan_path` (`write`, on copies of it) when given.
InterruptionFigures EvaluateInterruptions(const std::string& plan_path,
                                          const InterruptionOptions& options);

struct TimeLeftOptions {
  GridOptions grid;
  // 0: in virtual time: the machine at its true speed, the session file's
  // commits (durable, as in `acquire run`) taking their wall-clock time on
  // the same clock; else a virtual robot served in real time at this time
  // scale (machine time runs this many times slower than real time).
  double time_scale = 0.0;
  // The link, each way, s, and its rate, bit/s (0: no limit); virtual time
  // only.
  double latency_s = 0.005;
  int baud = 115200;
  std::string work_dir;
  LinkControllerOptions controller;

  void Check() const;
};

struct TimeLeftFigure {
  std::size_t strokes = 0;
  // Virtual time, or the real time scale.
  double time_scale = 0.0;
  // At the completion of the middle stroke: the sender's estimate of the
  // time left, s, and how long the rest really took, s.
  double estimate_s = 0.0;
  double actual_s = 0.0;
  // The time the sender's commits took up to then, s, and (virtual time)
  // in all, s.
  double commit_s = 0.0;
  double all_commits_s = 0.0;
  // The model's own figure then (machine time, s), and the machine time the
  // rest took, s.
  double model_s = 0.0;
  double total_s = 0.0;

  double Error() const { return actual_s > 0 ? (estimate_s - actual_s) / actual_s : 0.0; }
  std::string BriefReport() const;
};

TimeLeftFigure EvaluateTimeLeft(const TimeLeftOptions& options);

}  // namespace brushlab
