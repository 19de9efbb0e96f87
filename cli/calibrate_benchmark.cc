// calibrate benchmark: the footprint extraction measured against the
// virtual robot's ground truth (calibration/extraction_benchmark.h).

#include <iostream>
#include <memory>

#include "calibration/extraction_benchmark.h"
#include "cli/commands.h"

namespace brushlab::cli {
namespace {

struct BenchmarkArgs {
  std::vector<std::string> scenarios = {"default", "hard", "placement"};
  BenchmarkOptions options;
};

void RunBenchmark(BenchmarkArgs& args) {
  args.options.progress = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
  for (const std::string& name : args.scenarios) {
    std::cout << RunBenchmarkScenario(FindNamedBenchmarkScenario(name), args.options).Report();
  }
}

}  // namespace

void AddCalibrateBenchmark(CLI::App* calibrate) {
  auto args = std::make_shared<BenchmarkArgs>();
  CLI::App* bench = calibrate->add_subcommand(
      "benchmark",
      "Footprint extraction against the virtual robot's ground truth on freshly rendered photos: "
      "figures per scenario.");
  std::string names;
  for (const BenchmarkScenario& s : NamedBenchmarkScenarios()) names += "\n  " + s.name + ": " + s.what;
  bench->add_option("--scenario", args->scenarios, "Scenarios to run:" + names)
      ->capture_default_str()
      ->delimiter(',');
  BenchmarkOptions& o = args->options;
  bench->add_option("--sheets", o.sheets, "Only the first N sheets (0 = all).")->capture_default_str();
  bench->add_option("--bad-mm", o.bad_mm, "A footprint worse than this must be flagged.")
      ->capture_default_str();
  bench->add_option("--seed", o.seed, "Seed of the photos and the placement errors.")
      ->capture_default_str();
  bench->add_flag("--per-stroke", o.per_stroke, "Print every stroke's vertex errors.");
  bench->add_flag("--across-from-plan", o.extraction.across_from_plan,
                  "The footprint frame's origin across the stroke on the planned path, not the "
                  "body's centre line.");
  bench->add_option("--dump", o.dump_dir,
                    "Write a close-up per footprint to this folder: the photo in the true footprint "
                    "frame, the true outline and vertices (green) and the extracted ones (red).");
  bench->footer(
      "Examples:\n"
      "  brushlab calibrate benchmark                       # default, hard, placement\n"
      "  brushlab calibrate benchmark --scenario worn --sheets 1 --per-stroke");
  bench->callback([args] { RunBenchmark(*args); });
}

}  // namespace brushlab::cli
