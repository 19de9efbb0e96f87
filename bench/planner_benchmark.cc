// The planner (issue 7): one character of about 10 strokes planned, both
// stages (width matching and the improvement), at most 20 ms; every
// character of hanzi-writer-data planned in at most 5 minutes on the 2-core
// machine (BM_PlanAllCharacters, run it with
// --benchmark_filter=PlanAll); the simulation of one character at 10 px/mm
// in at most 10 ms. The model is fitted on the virtual robot's true fresh
// brush over the default grid.

#include <benchmark/benchmark.h>

#include <filesystem>

#include "acquisition/grid_plan.h"
#include "planner/character.h"
#include "planner/evaluation.h"
#include "planner/simulation.h"
#include "planner/trajectory.h"
#include "tests/synthetic_brush.h"

namespace brushlab {
namespace {

const FootprintModel& Model() {
  static const FootprintModel model = [] {
    FootprintData data = test::PlanPoints(test::DefaultPlan());
    test::SynthesizeVirtualBrush("fresh", &data);
    return FitFootprintModel(data, FitOptions());
  }();
  return model;
}

Character Placed(const std::string& name) {
  CharacterPlacement placement;
  placement.x_mm = 210;
  placement.y_mm = 148.5;
  return PlaceCharacter(LoadHanziCharacter(name, FindHanziDataDir()), placement);
}

// 国: 8 strokes with turns, hooks and a crossing; 德: 15 strokes.
void BM_PlanCharacter(benchmark::State& state, const std::string& name, PlannerMethod method) {
  const std::vector<Character> characters{Placed(name)};
  PlannerOptions options;
  options.method = method;
  for (auto _ : state) {
    std::vector<StrokeTrajectory> strokes = PlanCharacters(characters, Model(), options);
    benchmark::DoNotOptimize(strokes.data());
  }
  state.SetLabel(name + " " + std::to_string(characters[0].strokes.size()) + " strokes, " +
                 PlannerMethodToString(method));
}
BENCHMARK_CAPTURE(BM_PlanCharacter, guo_inside, std::string("国"), PlannerMethod::kInside)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCharacter, guo_paper, std::string("国"), PlannerMethod::kPaper)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCharacter, de_inside, std::string("德"), PlannerMethod::kInside)
    ->Unit(benchmark::kMillisecond);

// Rasterising target and sweep and comparing them, 10 px/mm.
void BM_SimulateCharacter(benchmark::State& state) {
  const std::vector<StrokeTrajectory> strokes =
      PlanCharacters({Placed("国")}, Model(), PlannerOptions());
  SimulationOptions options;
  for (auto _ : state) {
    const RasterFrame frame = FrameFor(strokes, options);
    const Mask target = RasteriseTarget(strokes, frame);
    const Mask sweep = RasteriseSweep(strokes, frame);
    benchmark::DoNotOptimize(CompareMasks(target, sweep));
  }
}
BENCHMARK(BM_SimulateCharacter)->Unit(benchmark::kMillisecond);

// Every character of the data, loaded and planned (default method), once.
void BM_PlanAllCharacters(benchmark::State& state) {
  const std::string dir = FindHanziDataDir();
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() == ".json" && stem != "package" && SplitUtf8(stem).size() == 1) {
      names.push_back(stem);
    }
  }
  CharacterPlacement placement;
  placement.x_mm = 210;
  placement.y_mm = 148.5;
  std::size_t strokes = 0;
  for (auto _ : state) {
    for (const std::string& name : names) {
      const Character c = PlaceCharacter(LoadHanziCharacter(name, dir), placement);
      strokes += PlanCharacters({c}, Model(), PlannerOptions()).size();
    }
  }
  state.SetLabel(std::to_string(names.size()) + " characters, " + std::to_string(strokes) +
                 " strokes planned");
}
BENCHMARK(BM_PlanAllCharacters)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace brushlab

BENCHMARK_MAIN();
