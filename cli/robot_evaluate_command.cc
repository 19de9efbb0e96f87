// robot evaluate: the robot link's figures on the virtual robot
// (planner/link_evaluation.h).

#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "datasets/error.h"
#include "planner/link_evaluation.h"
#include "planner/plan_file.h"

namespace brushlab::cli {
namespace {

struct EvaluateArgs {
  std::string figures = "starvation,interruptions,time-left";
  std::string plan_file;
  std::string work_dir = "robot-evaluation";
  double latency_ms = 5.0;
  int baud = 115200;
  std::vector<double> feeds = {30.0, 60.0};
  std::vector<std::string> interruption_jobs = {"acquisition", "writing"};
  InterruptionOptions interruptions;
  TimeLeftOptions time_left;
};

std::string SelfExecutable() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw Error("cannot find the brushlab executable: " + error.message());
  return self.string();
}

void RunEvaluate(EvaluateArgs& args) {
  std::set<std::string> figures;
  std::stringstream in(args.figures);
  for (std::string name; std::getline(in, name, ',');) {
    if (name != "starvation" && name != "interruptions" && name != "time-left") {
      throw Error("--figures: '" + name + "' is not starvation, interruptions or time-left");
    }
    figures.insert(name);
  }
  const bool need_plan = figures.count("starvation") > 0;
  if (need_plan && args.plan_file.empty()) {
    throw Error("the starvation figure needs --plan PLAN.h5 (from brushlab plan, e.g. of 永)");
  }
  if (figures.count("starvation")) {
    StarvationOptions options;
    options.feeds_mm_per_s = args.feeds;
    options.latency_s = args.latency_ms / 1000.0;
    options.baud = args.baud;
    options.Check();
    std::cout << FormatStarvationTable(args.plan_file, ReadPlanFile(args.plan_file), options);
  }
  if (figures.count("interruptions")) {
    InterruptionOptions options = args.interruptions;
    options.brushlab_exe = SelfExecutable();
    // The default grid's session, then the plan when there is one.
    std::vector<std::string> jobs;
    for (const std::string& kind : args.interruption_jobs) {
      if (kind == "acquisition") {
        jobs.push_back("");
      } else if (kind == "writing") {
        if (args.plan_file.empty()) {
          if (args.interruption_jobs.size() == 1) {
            throw Error("--interruption-jobs writing needs --plan PLAN.h5");
          }
          continue;
        }
        jobs.push_back(args.plan_file);
      } else {
        throw Error("--interruption-jobs: '" + kind + "' is not acquisition or writing");
      }
    }
    for (const std::string& plan : jobs) {
      options.work_dir = (std::filesystem::path(args.work_dir) /
                          (plan.empty() ? "acquisition" : "writing")).string();
      std::cout << EvaluateInterruptions(plan, options).BriefReport() << std::endl;
    }
  }
  if (figures.count("time-left")) {
    TimeLeftOptions options = args.time_left;
    options.latency_s = args.latency_ms / 1000.0;
    options.baud = args.baud;
    options.work_dir = (std::filesystem::path(args.work_dir) / "time-left").string();
    std::cout << EvaluateTimeLeft(options).BriefReport() << std::endl;
  }
}

}  // namespace

void AddRobotEvaluateCommand(CLI::App* robot) {
  auto evaluate = std::make_shared<EvaluateArgs>();
  CLI::App* evaluate_command = robot->add_subcommand(
      "evaluate", "Print the robot link's figures, measured on the virtual robot: starvation of "
                  "the planner, kill -9 and link drops, the time-left estimate.");
  evaluate_command->add_option("--figures", evaluate->figures,
                               "Which: starvation, interruptions, time-left (comma-separated).")
      ->capture_default_str();
  evaluate_command->add_option("--plan", evaluate->plan_file,
                               "A plan file (brushlab plan) to write: starvation, and the "
                               "interruptions of brushlab write.");
  evaluate_command->add_option("--work-dir", evaluate->work_dir,
                               "Folder for the sessions, plan copies and the runs' log.")
      ->capture_default_str();
  evaluate_command->add_option("--latency-ms", evaluate->latency_ms,
                               "starvation, time-left: the link's latency each way.")
      ->capture_default_str();
  evaluate_command->add_option("--baud", evaluate->baud,
                               "starvation, time-left: the serial line's rate, bit/s (0: no "
                               "limit).")
      ->capture_default_str();
  evaluate_command->add_option("--feeds", evaluate->feeds, "starvation: draw feeds, mm/s.")
      ->delimiter(',')
      ->capture_default_str();
  evaluate_command->add_option("--interruptions", evaluate->interruptions.interruptions,
                               "interruptions: how many, per job (acquisition, writing).")
      ->capture_default_str();
  evaluate_command->add_option("--interruption-jobs", evaluate->interruption_jobs,
                               "interruptions: which jobs, acquisition (the default grid) and "
                               "writing (--plan).")
      ->delimiter(',')
      ->capture_default_str();
  evaluate_command->add_option("--writing-time-scale",
                               evaluate->interruptions.writing_time_scale,
                               "interruptions: the virtual robot's time scale when writing (0: "
                               "instant).")
      ->capture_default_str();
  evaluate_command->add_option("--budget-min", evaluate->interruptions.budget_min,
                               "interruptions: wall-clock budget per job kind, min (what was "
                               "done by then is counted).")
      ->capture_default_str();
  evaluate_command->add_option("--seed", evaluate->interruptions.seed,
                               "interruptions: seed of the delays and of kill or drop.")
      ->capture_default_str();
  evaluate_command->add_option("--time-scale", evaluate->time_left.time_scale,
                               "time-left: 0 measures in virtual time; else the virtual robot "
                               "runs in real time at this time scale (0.02: 50 times faster).")
      ->capture_default_str();
  evaluate_command->footer(
      "Examples:\n"
      "  brushlab plan 永 --model model.h5 -o yong.h5\n"
      "  brushlab robot evaluate --plan yong.h5                      # all three figures\n"
      "  brushlab robot evaluate --figures starvation --plan yong.h5 --feeds 30,45,60\n"
      "  brushlab robot evaluate --figures interruptions --interruptions 50\n"
      "  brushlab robot evaluate --figures interruptions --interruption-jobs writing --plan yong.h5\n"
      "  brushlab robot evaluate --figures time-left                 # in virtual time\n"
      "  brushlab robot evaluate --figures time-left --time-scale 0.02   # real time, 50x");
  evaluate_command->callback([evaluate] { RunEvaluate(*evaluate); });
}

}  // namespace brushlab::cli
