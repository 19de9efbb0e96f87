// The footprint model's budgets (issue 6): fit one session (150 footprints,
// 16 coordinates, order 3,3) <= 1 ms; evaluate 1,000,000 (d, θ) points
// <= 0.5 s (with derivatives, into a freshly allocated output); a refit of
// 1000 archived sessions (150,000 footprints) with 5-fold cross-validation
// over orders (1,1)..(5,5) <= 5 s, reading the files included
// (BM_RefitArchive). Times are wall-clock: evaluation uses every core.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>

#include "modeling/footprint_model.h"
#include "modeling/model_selection.h"
#include "modeling/robust_fit.h"
#include "modeling/session_fit.h"
#include "modeling/synthetic.h"
#include "modeling/training_set.h"
#include "tests/synthetic_brush.h"

namespace brushlab {
namespace {

FootprintData Grid(int sessions, double sigma = 0.02) {
  SyntheticGridOptions grid;
  grid.sessions = sessions;
  FootprintData data = SynthesizeGrid(grid);
  SynthesizeFootprints(SynthesizeModel(SyntheticModelOptions()), &data);
  SynthesizeNoise(sigma, 3, &data);
  return data;
}

void BM_FitOneSession(benchmark::State& state) {
  const FootprintData data = Grid(1);
  FitOptions options;
  options.order_d = static_cast<int>(state.range(0));
  options.order_theta = static_cast<int>(state.range(0));
  for (auto _ : state) {
    FitSummary summary;
    FootprintModel model = FitFootprintModel(data, options, &summary);
    benchmark::DoNotOptimize(model);
  }
}
BENCHMARK(BM_FitOneSession)->Arg(3)->Arg(5)->Unit(benchmark::kMicrosecond);

void BM_Evaluate(benchmark::State& state) {
  const FootprintModel model = SynthesizeModel(SyntheticModelOptions());
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> d(1.0, 15.0), t(5.0, 50.0);
  std::vector<double> qd(n), qt(n);
  for (std::size_t k = 0; k < n; ++k) {
    qd[k] = d(rng);
    qt[k] = t(rng);
  }
  EvaluateOptions options;
  options.derivatives = state.range(1) != 0;
  const bool reuse = state.range(2) != 0;
  ModelPrediction reused;
  // Warm-up: the output storage is allocated (and page-faulted) once.
  if (reuse) model.EvaluateInto(qd, qt, options, &reused);
  for (auto _ : state) {
    if (reuse) {
      model.EvaluateInto(qd, qt, options, &reused);
      benchmark::DoNotOptimize(reused);
    } else {
      ModelPrediction p = model.Evaluate(qd, qt, options);
      benchmark::DoNotOptimize(p);
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
BENCHMARK(BM_Evaluate)
    ->ArgNames({"points", "derivatives", "reuse"})
    ->Args({1000000, 1, 0})
    ->Args({1000000, 0, 0})
    ->Args({1000000, 1, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_CrossValidate(benchmark::State& state) {
  const FootprintData data = Grid(static_cast<int>(state.range(0)));
  CrossValidationOptions options;
  for (auto _ : state) {
    CrossValidationSummary cv = CrossValidateOrders(data, options);
    benchmark::DoNotOptimize(cv);
  }
}
BENCHMARK(BM_CrossValidate)
    ->ArgName("sessions")
    ->Arg(1)
    ->Arg(100)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);

void BM_RobustFitOneSession(benchmark::State& state) {
  FootprintData data = Grid(1);
  data.coordinates_mm(10, 1) += 2.0;
  RobustFitOptions options;
  for (auto _ : state) {
    FootprintModel model = RobustFitFootprintModel(data, FitOptions(), options);
    benchmark::DoNotOptimize(model);
  }
}
BENCHMARK(BM_RobustFitOneSession)->Unit(benchmark::kMillisecond);

// Reading N session files' plans and final footprints (no images).
void BM_ReadSessions(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("brushlab_modeling_bench_" + std::to_string(n));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const Plan plan = test::DefaultPlan();
  std::vector<std::string> paths;
  for (int s = 0; s < n; ++s) {
    FootprintData data = test::PlanPoints(plan);
    SynthesizeFootprints(SynthesizeModel(SyntheticModelOptions()), &data);
    paths.push_back((dir / ("s" + std::to_string(s) + ".h5")).string());
    test::WriteSyntheticSession(paths.back(), plan, data);
  }
  for (auto _ : state) {
    TrainingSet set = ReadTrainingSet(paths);
    benchmark::DoNotOptimize(set);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReadSessions)->ArgName("sessions")->Arg(50)->Unit(benchmark::kMillisecond);

// N session files of the default grid with synthetic final footprints, in a
// temporary folder, written once per run of the benchmark program.
std::vector<std::string> Archive(int n) {
  static std::map<int, std::vector<std::string>> archives;
  if (archives.count(n)) return archives[n];
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("brushlab_refit_bench_" + std::to_string(n));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const Plan plan = test::DefaultPlan();
  const FootprintModel truth = SynthesizeModel(SyntheticModelOptions());
  std::vector<std::string> paths;
  for (int s = 0; s < n; ++s) {
    FootprintData data = test::PlanPoints(plan);
    SynthesizeFootprints(truth, &data);
    SynthesizeNoise(0.03, static_cast<std::uint64_t>(s + 1), &data);
    paths.push_back((dir / ("session-" + std::to_string(s) + ".h5")).string());
    test::WriteSyntheticSession(paths.back(), plan, data);
  }
  return archives[n] = paths;
}

// What `brushlab fit ARCHIVE/ -o MODEL --order auto` does: read every
// session's plan and final footprints, 5-fold cross-validation over
// (1,1)..(5,5), the least-squares fit of the chosen order.
void BM_RefitArchive(benchmark::State& state) {
  const std::vector<std::string> paths = Archive(static_cast<int>(state.range(0)));
  SessionFitOptions options;
  options.auto_order = true;
  for (auto _ : state) {
    const TrainingSet set = ReadTrainingSet(paths);
    SessionFit fit = FitTrainingSet(set, options);
    benchmark::DoNotOptimize(fit);
    state.counters["footprints"] = static_cast<double>(set.data.size());
  }
  std::filesystem::remove_all(std::filesystem::path(paths.front()).parent_path());
}
BENCHMARK(BM_RefitArchive)
    ->ArgName("sessions")
    ->Arg(1000)
    ->Iterations(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace brushlab

BENCHMARK_MAIN();
