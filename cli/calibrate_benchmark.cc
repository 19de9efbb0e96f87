// calibrate benchmark: the footprint extraction measured against the
// virtual robot's ground truth (calibration/extraction_benchmark.h,
// calibration/benchmark_families.h).

#include <filesystem>
#include <iostream>
#include <memory>
#include <system_error>

#include "calibration/benchmark_families.h"
#include "calibration/extraction_benchmark.h"
#include "cli/commands.h"
#include "datasets/error.h"

namespace brushlab::cli {
namespace {

struct BenchmarkArgs {
  std::vector<std::string> scenarios = {"default", "hard", "placement"};
  std::vector<std::string> families;
  std::string split = "both";
  BenchmarkOptions options;
  FamilyRunOptions family;
  CLI::Option* scenario_option = nullptr;
};

void RunBenchmark(BenchmarkArgs& args) {
  // The close-ups' folder is made first: a photo whose close-ups cannot be
  // written must not be counted as one whose footprints were not found.
  if (!args.options.dump_dir.empty()) {
    std::error_code error;
    std::filesystem::create_directories(args.options.dump_dir, error);
    if (error || !std::filesystem::is_directory(args.options.dump_dir)) {
      throw Error("--dump " + args.options.dump_dir + ": cannot make the folder for the close-ups" +
                  (error ? " (" + error.message() + ")" : " (a file of that name exists)"));
    }
  }
  const auto print = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
  args.options.progress = print;
  const bool named = args.families.empty() || args.scenario_option->count() > 0;
  if (named) {
    for (const std::string& name : args.scenarios) {
      std::cout << RunBenchmarkScenario(FindNamedBenchmarkScenario(name), args.options).Report();
    }
  }
  if (args.families.empty()) return;
  if (args.families == std::vector<std::string>{"all"}) args.families = BenchmarkFamilyNames();
  args.family.splits = args.split == "both"
                           ? std::vector<BenchmarkSplit>{BenchmarkSplit::kTune, BenchmarkSplit::kHeldOut}
                           : std::vector<BenchmarkSplit>{StringToBenchmarkSplit(args.split)};
  args.family.bad_mm = args.options.bad_mm;
  args.family.extraction = args.options.extraction;
  args.family.progress = print;
  args.family.per_stroke = args.options.per_stroke;
  args.family.dump_dir = args.options.dump_dir;
  std::vector<FamilySummary> all;
  for (const std::string& family : args.families) {
    for (FamilySummary& s : RunBenchmarkFamily(family, args.family)) all.push_back(std::move(s));
  }
  std::cout << "\n" << FormatFamilyTable(all);
}

}  // namespace

void AddCalibrateBenchmark(CLI::App* calibrate) {
  auto args = std::make_shared<BenchmarkArgs>();
  CLI::App* bench = calibrate->add_subcommand(
      "benchmark",
      "Footprint extraction against the virtual robot's ground truth on freshly rendered photos: "
      "figures per named scenario, or per randomised family of photos.");
  std::string names;
  for (const BenchmarkScenario& s : NamedBenchmarkScenarios()) names += "\n  " + s.name + ": " + s.what;
  args->scenario_option = bench->add_option("--scenario", args->scenarios, "Named scenarios to run:" + names)
                              ->capture_default_str()
                              ->delimiter(',');
  std::string families;
  for (const std::string& f : BenchmarkFamilyNames()) {
    families += "\n  " + f + ": " + BenchmarkFamilyDescription(f);
  }
  bench->add_option("--family", args->families,
                    "Randomised families to run (all: every one); without --scenario, only them:" +
                        families)
      ->delimiter(',');
  bench->add_option("--split", args->split,
                    "The families' seeds: tune (to tune on), held-out (never tuned on) or both.")
      ->capture_default_str()
      ->check(CLI::IsMember({"tune", "held-out", "both"}));
  bench->add_option("--photos", args->family.photos, "Photos per family and split.")->capture_default_str();
  bench->add_option("--index", args->family.index,
                    "Only this photo of each family and split (reproduce one photo alone).");
  std::string effects;
  for (const std::string& e : MixedEffectNames()) effects += (effects.empty() ? "" : ", ") + e;
  bench->add_option("--without", args->family.without,
                    "The mixed family with these effects left at the default look, the photos "
                    "otherwise the same: what each effect costs (" + effects + ").")
      ->delimiter(',');
  bench->add_flag("--verbose", args->family.verbose,
                  "Print each family photo's drawn parameters and figures.");
  BenchmarkOptions& o = args->options;
  bench->add_option("--sheets", o.sheets, "Named scenarios: only the first N sheets (0 = all).")
      ->capture_default_str();
  bench->add_option("--bad-mm", o.bad_mm, "A footprint worse than this must be flagged.")
      ->capture_default_str();
  bench->add_option("--repeatability-mm", o.registration.repeatability_prior_mm,
                    "Named scenarios: the robot's repeatability given to the registration, mm "
                    "(as calibrate --repeatability-mm; by default the marks' scatter decides).");
  bench->add_flag("!--registered-path-across", o.registration.across_origin.enabled,
                  "Named scenarios: a registered sheet's origin across on the registered tool path "
                  "alone (as calibrate --registered-path-across; by default moved towards each "
                  "stroke's body by the robot's scatter).");
  bench->add_option("--seed", o.seed, "Named scenarios: seed of the photos and the placement errors.")
      ->capture_default_str();
  bench->add_flag("--per-stroke", o.per_stroke, "Print every stroke's vertex errors and the extraction's reasons.");
  bench->add_flag("--across-from-plan", o.extraction.across_from_plan,
                  "The footprint frame's origin across the stroke on the planned path, not the "
                  "body's centre line.");
  bench->add_flag("--refine", o.extraction.refine,
                  "Refine each outline by a model of its pixels (outline, levels, blur and halo "
                  "fitted at once).");
  bench->add_flag("!--no-refine-flagged", o.extraction.refine_flagged,
                  "Keep the tracing's irregular_outline flags as they are (by default the flagged "
                  "outlines are refined by a model of their pixels, and given back where it "
                  "explains the whole outline).");
  bench->add_flag("--bridge-narrow-bands", o.extraction.outline.bridge_narrow_bands,
                  "Where the band of body beside a footprint is narrower than a few blurs "
                  "(behind its widest part), bridge the outline there by a cubic through the "
                  "outline measured either side, instead of the edge found in the band.");
  bench->add_flag("!--no-unseen-tips", o.extraction.tip.unseen_tips,
                  "Treat every tip as its pixels placed it (by default a tip whose sides meet at "
                  "the outline's tip, or cut where the wedge is narrow, carries the sides' "
                  "extrapolation in its standard error and is flagged when that is loose).");
  bench->add_flag("--no-edge-noise-floor", [&o](std::int64_t) { o.extraction.dark.edge_noise_sigmas = 0; },
                  "Bound the dark region by edges over half the footprint's blurred step alone (by "
                  "default also over the gradient's own noise, measured on the body).");
  bench->add_flag("--tip-ink", o.extraction.tip.ink.enabled,
                  "Measure the ink along each tip's axis and flag a tip it goes on behind "
                  "(printed by --per-stroke as 'ink beyond').");
  bench->add_flag("--no-lens-fit", [&o](std::int64_t) { o.homography.lens.self_calibrate = false; },
                  "Named scenarios: fit no lens to the markers (a plain homography: the figures "
                  "without the lens model).");
  bench->add_option("--dump", o.dump_dir,
                    "Write a close-up per footprint, found or missing, to this folder: the photo in "
                    "the true footprint frame, the true outline and vertices (green) and the "
                    "extracted ones (red; none where missing).");
  bench->footer(
      "Examples:\n"
      "  brushlab calibrate benchmark                       # default, hard, placement\n"
      "  brushlab calibrate benchmark --scenario worn --sheets 1 --per-stroke\n"
      "  brushlab calibrate benchmark --scenario lens,default --sheets 3\n"
      "  brushlab calibrate benchmark --scenario lens --sheets 3 --no-lens-fit\n"
      "  brushlab calibrate benchmark --scenario registration   # sheet off and turned, brush offset\n"
      "  brushlab calibrate benchmark --family all          # every family, both splits, 3 photos each\n"
      "  brushlab calibrate benchmark --family sharp,ink --split tune --photos 6\n"
      "  brushlab calibrate benchmark --family ink --split held-out --index 3 --verbose\n"
      "  brushlab calibrate benchmark --family mixed --split tune --photos 4 --without brush,cockle");
  bench->callback([args] { RunBenchmark(*args); });
}

}  // namespace brushlab::cli
