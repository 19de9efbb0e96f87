// plan evaluate-offset: the planner's compensation of a brush's sideways
// offset on the virtual robot (planner/offset_evaluation.h).

#include <iostream>
#include <memory>

#include "calibration/extraction_benchmark.h"
#include "cli/commands.h"
#include "cli/planner_options.h"
#include "planner/character.h"
#include "planner/offset_evaluation.h"

namespace brushlab::cli {
namespace {

struct OffsetArgs {
  std::string scenario = "misplaced";
  std::string chars = "永";
  std::string data_dir;
  bool verbose = false;
  PlannerArgs planner;
  OffsetEvaluationOptions options;
};

void RunOffsetEvaluation(OffsetArgs& args) {
  args.options.scenario = FindNamedBenchmarkScenario(args.scenario);
  args.options.planner = MakePlannerOptions(args.planner);
  if (args.verbose) args.options.progress = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
  const std::vector<Character> em = LoadHanziCharacters(args.chars, FindHanziDataDir(args.data_dir));
  std::cout << EvaluateOffsetCompensation(em, args.options).Report();
}

}  // namespace

void AddPlanOffsetEvaluateCommand(CLI::App* plan) {
  auto args = std::make_shared<OffsetArgs>();
  CLI::App* command = plan->add_subcommand(
      "evaluate-offset",
      "A brush printing beside its axis, compensated by the planner: two calibration sessions on "
      "the virtual robot (the brush offset, the same brush centred), a model fitted to each, its "
      "offset against the brush's over the grid, then each character planned from each model and "
      "written by the robot holding that brush; the IoU of each writing and their difference.");
  std::string names;
  for (const BenchmarkScenario& s : NamedBenchmarkScenarios()) {
    if (s.offset_u_mm != 0.0 || s.offset_u_per_pressure != 0.0 || s.offset_u_per_inclination != 0.0) {
      names += "\n  " + s.name + ": " + s.what;
    }
  }
  command->add_option("--scenario", args->scenario, "The sessions' benchmark scenario (with an offset brush):" + names)
      ->capture_default_str();
  command->add_option("--seed", args->options.seed, "Seed of the sessions' photos and the robot's repeatability.")
      ->capture_default_str();
  command->add_option("--chars", args->chars, "Characters to plan and write, each alone.")->capture_default_str();
  command->add_option("--data-dir", args->data_dir, "hanzi-writer-data's folder.");
  command->add_option("--size-mm", args->options.size_mm, "Em box side, mm.")->capture_default_str();
  command->add_option("--px-per-mm", args->options.check.simulation.px_per_mm, "Resolution of the comparison.")
      ->capture_default_str();
  command->add_option("--writing-seed", args->options.check.writing.seed,
                      "Seed of the writing robot's placement errors (the same for every writing).")
      ->capture_default_str();
  command->add_flag("--verbose", args->verbose, "Print the sessions' progress and each character's figures.");
  // The planner's flags as `plan` and `plan evaluate` take them.
  AddPlannerOptions(command, args->planner);
  command->footer(
      "Examples:\n"
      "  brushlab plan evaluate-offset                       # misplaced sheets, 永\n"
      "  brushlab plan evaluate-offset --chars 永和九年 --seed 7\n"
      "  brushlab plan evaluate-offset --scenario registration --verbose\n"
      "  brushlab plan evaluate-offset --method width --step-mm 0.25   # the planner's flags as plan's");
  command->callback([args] { RunOffsetEvaluation(*args); });
}

}  // namespace brushlab::cli
