#include "planner/link_evaluation.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "acquisition/acquisition_run.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/virtual_robot.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "acquisition/virtual/virtual_time_robot.h"
#include "datasets/error.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "planner/plan_program.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// A record kept in memory: runs that need no file.
class MemoryStore : public RunRecordStore {
 public:
  const std::string& path() const override { return path_; }
  void Commit(const AcquisitionRecord& record) override { record_ = record; }

 private:
  std::string path_ = "(in memory)";
  AcquisitionRecord record_;
};

// A session file's record whose every commit (durable, as in `acquire run`)
// takes its wall-clock time on the virtual robot's clock too: the sender's
// own cost, at a machine running at its true speed.
class TimedSessionStore : public RunRecordStore {
 public:
  TimedSessionStore(const std::string& path, VirtualTimeRobot& robot)
      : path_(path), writer_(path), robot_(robot) {}
  const std::string& path() const override { return path_; }
  void Commit(const AcquisitionRecord& record) override {
    const auto start = Clock::now();
    writer_.Commit([&](h5::File& file) { WriteAcquisition(file, record); });
    const double took = std::chrono::duration<double>(Clock::now() - start).count();
    seconds_ += took;
    robot_.Pass(took);
  }
  // All commits' time, s.
  double seconds() const { return seconds_; }

 private:
  std::string path_;
  SessionWriter writer_;
  VirtualTimeRobot& robot_;
  double seconds_ = 0.0;
};

// A virtual robot served on loopback from a thread of this process.
std::unique_ptr<VirtualRobotServer> ServeRobot(const VirtualControllerOptions& controller,
                                               double time_scale, double latency_s) {
  VirtualRobotOptions options;
  options.time_scale = time_scale;
  options.link_latency_s = latency_s;
  options.controller = controller;
  return std::make_unique<VirtualRobotServer>(options);
}

VirtualControllerOptions ControllerFor(const VirtualControllerOptions& base,
                                       const LinkControllerOptions& link) {
  VirtualControllerOptions c = base;
  c.placement_sigma_along_mm = c.placement_sigma_across_mm = 0.0;
  c.planner_blocks = link.planner_blocks;
  c.rx_buffer_bytes = link.rx_buffer_bytes;
  c.acceleration_mm_per_s2 = link.acceleration_mm_per_s2;
  c.Check();
  return c;
}

VirtualControllerOptions PlanController(const PlanFileData& plan,
                                        const LinkControllerOptions& link) {
  VirtualControllerOptions c =
      ControllerFor(ControllerOptionsFor(LayoutOptions(), LoadBrushProfile(link.brush)), link);
  if (plan.has_sheet) {
    c.sheet_origin_x_mm = plan.sheet_origin_x_mm;
    c.sheet_origin_y_mm = plan.sheet_origin_y_mm;
    c.sheet_width_mm = plan.sheet_width_mm;
    c.sheet_height_mm = plan.sheet_height_mm;
  }
  return c;
}

// One run of `program` through the sender of acquisition_run.h on a virtual
// robot in virtual time.
struct VirtualTimeRun {
  ControllerStats stats;
  double machine_s = 0.0;
  std::string outcome;
};

VirtualTimeRun RunInVirtualTime(const VirtualControllerOptions& controller,
                                const VirtualTimeLinkOptions& link,
                                const std::vector<ProgramLineRecord>& program,
                                std::size_t num_strokes, RunOptions run) {
  VirtualTimeRobot robot(controller, link);
  MemoryStore store;
  ProgramJob job;
  job.stroke_sheets.assign(num_strokes, 0);
  run.robot = "virtual robot (virtual time)";
  run.open_transport = [&robot] { return robot.Connect(); };
  VirtualTimeRun result;
  try {
    result.outcome = RunProgram(store, job, program, run).outcome;
  } catch (const Error& e) {
    result.outcome = e.what();
  }
  result.stats = robot.controller().stats();
  result.machine_s = robot.now_s();
  return result;
}

// Touch-downs per stroke of the program drawn once, uninterrupted.
std::vector<int> ReferenceTouchdowns(const VirtualControllerOptions& options,
                                     const std::vector<ProgramLineRecord>& program,
                                     std::size_t num_strokes) {
  VirtualController controller(options);
  for (const ProgramLineRecord& line : program) {
    controller.ExecuteLine(line.text);
    controller.Receive("~");  // through the sheet changes
  }
  std::vector<int> touchdowns;
  for (std::size_t s = 0; s < num_strokes; ++s) {
    touchdowns.push_back(controller.TouchdownsOf(static_cast<int>(s)));
  }
  return touchdowns;
}

// One job of the interruption figure: a file, a robot and what was drawn
// once.
struct Job {
  std::string path;
  bool writing = false;
  std::unique_ptr<VirtualRobotServer> robot;
  std::vector<int> reference;
  std::set<std::size_t> completed;
};

std::optional<AcquisitionRecord> ReadRecord(const Job& job) {
  if (job.writing) return ReadPlanFile(job.path).writing;
  return ReadAcquisition(OpenSessionFile(job.path));
}

bool FileIsValid(const Job& job) {
  if (!job.writing) return ValidateFile(job.path).IsValid();
  try {
    const PlanFileData plan = ReadPlanFile(job.path);
    return !plan.writing || plan.writing->strokes.size() == plan.strokes.size();
  } catch (const Error&) {
    return false;
  }
}

pid_t Spawn(const InterruptionOptions& options, const Job& job, bool resume,
            const std::string& log) {
  std::vector<std::string> args = {options.brushlab_exe};
  if (job.writing) {
    args.push_back("write");
  } else {
    args.push_back("acquire");
    args.push_back("run");
  }
  for (const std::string& a : {job.path, std::string("--robot"), job.robot->address(),
                               std::string("--yes"), std::string("--connect-timeout-s"),
                               std::string("2"), std::string("--silence-timeout-s"),
                               std::string("3")}) {
    args.push_back(a);
  }
  if (resume) args.push_back("--resume");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw Error("cannot fork a run of " + options.brushlab_exe);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits for `pid` up to `timeout`; kills it after that. True if it exited
// by itself.
bool Reap(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  int status = 0;
  while (Clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return false;
}

}  // namespace

void StarvationOptions::Check() const {
  if (feeds_mm_per_s.empty()) throw Error("name at least one feed");
  for (double f : feeds_mm_per_s) {
    if (!(f > 0)) throw Error("feeds must be > 0 mm/s");
  }
  if (!(latency_s >= 0)) throw Error("latency_s must be >= 0");
  if (baud < 0) throw Error("baud must be >= 0 (0: no limit)");
  if (protocols.empty()) throw Error("name at least one streaming protocol");
}

void InterruptionOptions::Check() const {
  if (interruptions < 1) throw Error("interruptions must be at least 1");
  if (!(drop_fraction >= 0 && drop_fraction <= 1)) throw Error("drop_fraction must be in [0, 1]");
  if (!(writing_time_scale >= 0)) throw Error("writing_time_scale must be >= 0 (0: instant)");
  if (!(budget_min > 0) || !(last_run_min > 0)) {
    throw Error("budget_min and last_run_min must be > 0");
  }
  if (min_delay_ms < 0 || max_delay_ms < min_delay_ms) {
    throw Error("the delays must satisfy 0 <= min_delay_ms <= max_delay_ms");
  }
  if (brushlab_exe.empty()) throw Error("brushlab_exe is not set");
  if (work_dir.empty()) throw Error("work_dir is not set");
}

std::vector<StarvationRow> EvaluateStarvation(const PlanFileData& plan,
                                              const StarvationOptions& options) {
  options.Check();
  if (!plan.has_sheet || plan.poses.size() != plan.strokes.size()) {
    throw Error("the plan file does not say where its sheet lies or has no poses: plan it again "
                "with this brushlab");
  }
  const VirtualControllerOptions controller = PlanController(plan, options.controller);
  VirtualTimeLinkOptions link;
  link.latency_s = options.latency_s;
  link.baud = options.baud;
  std::vector<StarvationRow> rows;
  for (double feed : options.feeds_mm_per_s) {
    LayoutOptions layout;
    layout.draw_feed_mm_per_min = feed * 60.0;
    layout.sheet_origin_x_mm = plan.sheet_origin_x_mm;
    layout.sheet_origin_y_mm = plan.sheet_origin_y_mm;
    const std::vector<ProgramLineRecord> program =
        ToProgramRecords(MakePlanProgram(plan.strokes, layout));
    RunOptions run;
    run.motion.acceleration_mm_per_s2 = options.controller.acceleration_mm_per_s2;
    const VirtualTimeRun filled =
        RunInVirtualTime(controller, VirtualTimeLinkOptions(), program, plan.strokes.size(), run);
    if (filled.outcome != "completed") {
      throw Error("the plan's program at " + std::to_string(feed) +
                  " mm/s did not run on the virtual robot: " + filled.outcome);
    }
    for (StreamingProtocol protocol : options.protocols) {
      run.protocol = protocol;
      const VirtualTimeRun written =
          RunInVirtualTime(controller, link, program, plan.strokes.size(), run);
      StarvationRow row;
      row.feed_mm_per_s = feed;
      row.protocol = protocol;
      row.stats = written.stats;
      row.filled_paper_s = filled.stats.brush_down_s + filled.stats.starved_s;
      row.machine_s = written.machine_s;
      row.outcome = written.outcome;
      rows.push_back(row);
    }
  }
  return rows;
}

std::string InterruptionFigures::BriefReport() const {
  std::ostringstream out;
  out << job << ": " << kills + drops << " interruptions (" << kills << " kill -9, " << drops
      << " link drops) over " << runs << " runs, " << jobs << " whole job(s): "
      << strokes_completed << " strokes completed, " << strokes_interrupted
      << " interrupted; " << completed_lost << " completed strokes lost, " << drawn_twice
      << " drawn twice, " << unrecorded << " drawn unrecorded, " << invalid_files << " of "
      << checks << " checks found the file invalid; " << static_cast<int>(seconds) << " s"
      << (budget_spent ? " (the time budget ran out first)" : "");
  return out.str();
}

InterruptionFigures EvaluateInterruptions(const std::string& plan_path,
                                          const InterruptionOptions& options) {
  options.Check();
  fs::create_directories(options.work_dir);
  const std::string log = (fs::path(options.work_dir) / "runs.log").string();
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<int> delay(options.min_delay_ms, options.max_delay_ms);
  std::bernoulli_distribution drop(options.drop_fraction);
  InterruptionFigures figures;
  figures.job = plan_path.empty() ? "acquisition" : "writing";
  PlanFileData plan;
  if (!plan_path.empty()) {
    plan = ReadPlanFile(plan_path);
    if (plan.program.empty()) throw Error(plan_path + ": the plan has no robot program");
    plan.writing.reset();
    plan.plan_id.clear();
  }
  int serial = 0;
  const auto make_job = [&] {
    auto job = std::make_unique<Job>();
    const std::string name = std::to_string(serial++);
    std::vector<ProgramLineRecord> program;
    VirtualControllerOptions controller;
    std::size_t strokes = 0;
    if (plan_path.empty()) {
      job->path = (fs::path(options.work_dir) / ("session-" + name + ".h5")).string();
      const Plan grid = MakeGridPlan(options.grid, LayoutOptions());
      CreateSessionFile(job->path, {}, grid);
      controller = ControllerFor(ControllerOptionsFor(grid, LoadBrushProfile(options.controller.brush)),
                                 options.controller);
      program = ToProgramRecords(MakeRobotProgram(grid));
      strokes = grid.strokes.size();
    } else {
      job->writing = true;
      job->path = (fs::path(options.work_dir) / ("plan-" + name + ".h5")).string();
      WritePlanFile(job->path, plan, /*replace=*/true);
      controller = PlanController(plan, options.controller);
      program = plan.program;
      strokes = plan.strokes.size();
    }
    job->reference = ReferenceTouchdowns(controller, program, strokes);
    job->robot = ServeRobot(
        controller, job->writing ? options.writing_time_scale : 0.0, 0.0);
    return job;
  };
  // Checks the file against the robot; true when the job is done.
  const auto check = [&](Job& job) {
    ++figures.checks;
    if (!FileIsValid(job)) ++figures.invalid_files;
    AcquisitionRecord record;
    try {
      record = ReadRecord(job).value_or(AcquisitionRecord{});
    } catch (const Error&) {
      ++figures.invalid_files;
    }
    const std::size_t n = job.reference.size();
    if (record.strokes.empty()) record.strokes.assign(n, StrokeRecord{});
    const std::vector<int> touchdowns = job.robot->Locked([&](const VirtualController& c) {
      std::vector<int> t;
      for (std::size_t s = 0; s < n; ++s) t.push_back(c.TouchdownsOf(static_cast<int>(s)));
      return t;
    });
    std::set<std::size_t> completed;
    std::size_t done = 0;
    for (std::size_t s = 0; s < n && s < record.strokes.size(); ++s) {
      const StrokeState state = record.strokes[s].state;
      if (touchdowns[s] > job.reference[s]) ++figures.drawn_twice;
      if (state == StrokeState::kCompleted) {
        completed.insert(s);
        if (touchdowns[s] != job.reference[s]) ++figures.completed_lost;
      }
      if (state == StrokeState::kPending && touchdowns[s] > 0) ++figures.unrecorded;
      done += state == StrokeState::kCompleted || state == StrokeState::kInterrupted;
    }
    for (std::size_t s : job.completed) figures.completed_lost += completed.count(s) == 0;
    job.completed = completed;
    if (done < n) return false;
    figures.strokes_completed += static_cast<int>(completed.size());
    figures.strokes_interrupted += static_cast<int>(n - completed.size());
    ++figures.jobs;
    return true;
  };
  const auto has_record = [&](const Job& job) {
    try {
      return ReadRecord(job).has_value();
    } catch (const Error&) {
      return true;
    }
  };

  const auto lines_received = [](Job& job) {
    return job.robot->Locked([](const VirtualController& c) { return c.lines_received(); });
  };
  const auto started = Clock::now();
  const auto budget_end =
      started + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(60.0 * options.budget_min));
  std::unique_ptr<Job> job = make_job();
  while (figures.kills + figures.drops < options.interruptions &&
         figures.runs < 3 * options.interruptions) {
    if (Clock::now() >= budget_end) {
      figures.budget_spent = true;
      break;
    }
    job->robot->ClearDrop();
    const int before = lines_received(*job);
    const pid_t pid = Spawn(options, *job, has_record(*job), log);
    // The delay counts from the run's first line at the robot (starting
    // brushlab and opening the file take a while on a busy machine).
    const auto give_up = Clock::now() + std::chrono::seconds(20);
    int status = 0;
    bool exited = false;
    while (lines_received(*job) == before && Clock::now() < give_up && !exited) {
      exited = ::waitpid(pid, &status, WNOHANG) == pid;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay(rng)));
    const bool interrupt_by_drop = drop(rng);
    if (!exited) exited = ::waitpid(pid, &status, WNOHANG) == pid;
    if (exited) {
      // It ended by itself (nothing left, the job's last strokes done
      // within the delay, or it could not start): no interruption.
    } else if (interrupt_by_drop) {
      job->robot->DropConnection();
      Reap(pid, std::chrono::seconds(20));
      ++figures.drops;
    } else {
      ::kill(pid, SIGKILL);
      Reap(pid, std::chrono::seconds(5));
      ++figures.kills;
    }
    ++figures.runs;
    if (check(*job)) job = make_job();
  }
  // The last job, to its end without interruption.
  const auto last_run = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::duration<double>(60.0 * options.last_run_min));
  for (int attempt = 0; attempt < 3; ++attempt) {
    const pid_t pid = Spawn(options, *job, has_record(*job), log);
    Reap(pid, last_run);
    ++figures.runs;
    if (check(*job)) break;
  }
  figures.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return figures;
}

std::string FormatStarvationTable(const std::string& plan_path, const PlanFileData& plan,
                                  const StarvationOptions& options) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2);
  out << "starvation: " << plan_path << " (" << plan.text << ", " << plan.strokes.size()
      << " strokes) written by the virtual robot in virtual time, " << options.latency_s * 1000.0
      << " ms latency each way, "
      << (options.baud > 0 ? std::to_string(options.baud) + " baud" : "no baud limit")
      << ", GRBL 1.1 buffers (15 blocks, 128 bytes)\n";
  out << "starved: the planner empty with the brush on the paper and more motion to "
         "come (the brush stands); slowed: segments the brush ran, on the paper, slower "
         "than more queued path allowed\n";
  out << "feed mm/s | protocol           | starved | standing s | slowed segments | "
         "slowed s | brush on paper s | beyond a filled planner s | machine s\n";
  for (const StarvationRow& row : EvaluateStarvation(plan, options)) {
    out << std::setw(9) << row.feed_mm_per_s << " | " << std::left << std::setw(18)
        << StreamingProtocolToString(row.protocol) << std::right << " | " << std::setw(7)
        << row.stats.starved_moments << " | " << std::setw(10) << row.stats.starved_s << " | "
        << std::setw(15) << row.stats.slowed_blocks << " | " << std::setw(8) << row.stats.slowed_s
        << " | " << std::setw(16) << row.PaperS() << " | " << std::setw(25) << row.SlowedS()
        << " | " << std::setw(9) << row.machine_s
        << (row.outcome == "completed" ? "" : "  (" + row.outcome + ")") << "\n";
  }
  return out.str();
}

void TimeLeftOptions::Check() const {
  if (!(time_scale >= 0)) throw Error("time_scale must be >= 0 (0: virtual time)");
  if (!(latency_s >= 0)) throw Error("latency_s must be >= 0");
  if (baud < 0) throw Error("baud must be >= 0 (0: no limit)");
  if (work_dir.empty()) throw Error("work_dir is not set");
}

std::string TimeLeftFigure::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << "time left at half-way (" << strokes / 2 << " of "
      << strokes << " strokes, ";
  if (time_scale > 0) {
    out << "real time at time scale " << std::setprecision(3) << time_scale
        << std::setprecision(1);
  } else {
    out << "virtual time";
  }
  out << "): estimated " << estimate_s << " s, took " << actual_s << " s (" << std::showpos
      << 100.0 * Error() << std::noshowpos << " %); the model alone said " << model_s
      << " s of machine time";
  out << "; the sender's commits had taken " << commit_s << " s";
  if (time_scale <= 0) out << " (" << all_commits_s << " s in all)";
  return out.str();
}

TimeLeftFigure EvaluateTimeLeft(const TimeLeftOptions& options) {
  options.Check();
  const Plan grid = MakeGridPlan(options.grid, LayoutOptions());
  const VirtualControllerOptions controller =
      ControllerFor(ControllerOptionsFor(grid, LoadBrushProfile(options.controller.brush)),
                    options.controller);
  const std::vector<ProgramLineRecord> program = ToProgramRecords(MakeRobotProgram(grid));
  TimeLeftFigure figure;
  figure.strokes = grid.strokes.size();
  figure.time_scale = options.time_scale;
  RunOptions run;
  run.motion.acceleration_mm_per_s2 = options.controller.acceleration_mm_per_s2;
  bool seen = false;
  const auto at_half = [&](const RunProgress& p) {
    if (seen || p.completed != p.total / 2) return false;
    seen = true;
    figure.estimate_s = p.seconds_left;
    figure.model_s = p.model_seconds_left;
    figure.commit_s = p.commit_s;
    return true;
  };
  fs::create_directories(options.work_dir);
  const std::string path = (fs::path(options.work_dir) / "time-left.h5").string();
  fs::remove(path);
  CreateSessionFile(path, {}, grid);
  if (options.time_scale <= 0) {
    VirtualTimeLinkOptions link;
    link.latency_s = options.latency_s;
    link.baud = options.baud;
    VirtualTimeRobot robot(controller, link);
    TimedSessionStore store(path, robot);
    ProgramJob job;
    for (const PlannedStroke& s : grid.strokes) job.stroke_sheets.push_back(s.sheet);
    run.robot = "virtual robot (virtual time)";
    run.open_transport = [&robot] { return robot.Connect(); };
    double half_s = 0.0;
    run.progress = [&](const RunProgress& p) {
      if (at_half(p)) half_s = robot.now_s();
    };
    const RunSummary summary = RunProgram(store, job, program, run);
    if (!summary.IsUsable()) throw Error("the time-left run did not complete: " + summary.outcome);
    figure.actual_s = robot.now_s() - half_s;
    figure.total_s = robot.controller().stats().machine_time_s;
    figure.all_commits_s = store.seconds();
    return figure;
  }
  const std::unique_ptr<VirtualRobotServer> robot =
      ServeRobot(controller, options.time_scale, options.latency_s);
  Clock::time_point half;
  run.robot = robot->address();
  run.progress = [&](const RunProgress& p) {
    if (at_half(p)) half = Clock::now();
  };
  RunAcquisition(path, program, run);
  figure.actual_s = std::chrono::duration<double>(Clock::now() - half).count();
  figure.total_s = robot->Locked([](const VirtualController& c) { return c.stats().machine_time_s; });
  return figure;
}

}  // namespace brushlab
