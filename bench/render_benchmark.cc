// Rendering one sheet photo of the default grid (issue 3: at most 2 s on one
// core for 24 MP): the first sheet of MakeGridPlan(GridOptions(),
// LayoutOptions()) with its ~57 strokes and reference lines, synthesised as an
// ideal robot draws them, photographed with the default PhotoOptions.

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/synthetic_ink.h"

namespace brushlab {
namespace {

struct DefaultSheet {
  Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  std::vector<InkTrace> traces = SynthesizePlanInk(plan, 0);
  BrushProfile profile = ShippedBrushProfile("fresh");
};

const DefaultSheet& Sheet() {
  static const DefaultSheet sheet;
  return sheet;
}

void SetOneThread() { cv::setNumThreads(1); }

// The photo as pixels (Image8), default options: 6000 x 4000 RGB.
void BM_RenderSheetPhoto(benchmark::State& state) {
  SetOneThread();
  const DefaultSheet& sheet = Sheet();
  PhotoOptions options;
  options.color = state.range(0) != 0;
  for (auto _ : state) {
    RenderedPhoto photo = RenderSheetPhoto(sheet.plan.sheets[0], sheet.traces, sheet.profile, options);
    benchmark::DoNotOptimize(photo.image.pixels.data());
  }
  state.counters["strokes"] = static_cast<double>(sheet.traces.size() / 2);
  state.counters["megapixels"] = options.width_px * options.height_px / 1e6;
}
BENCHMARK(BM_RenderSheetPhoto)->ArgName("color")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()->UseRealTime();

// The same photo encoded as the JPEG file the virtual robot writes.
void BM_RenderSheetPhotoJpeg(benchmark::State& state) {
  SetOneThread();
  const DefaultSheet& sheet = Sheet();
  const PhotoOptions options;
  for (auto _ : state) {
    RenderedPhoto photo = RenderSheetPhoto(sheet.plan.sheets[0], sheet.traces, sheet.profile, options);
    std::vector<std::uint8_t> bytes = EncodePhoto(photo.image, options.format, options.jpeg_quality);
    benchmark::DoNotOptimize(bytes.data());
    state.counters["jpeg_MB"] = static_cast<double>(bytes.size()) / 1e6;
  }
}
BENCHMARK(BM_RenderSheetPhotoJpeg)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// The clean top view at 20 px/mm (tests' ground truth), for comparison.
void BM_RenderTopView(benchmark::State& state) {
  SetOneThread();
  const DefaultSheet& sheet = Sheet();
  for (auto _ : state) {
    RenderedPhoto view = RenderTopView(sheet.plan.sheets[0], sheet.traces, sheet.profile);
    benchmark::DoNotOptimize(view.image.pixels.data());
  }
}
BENCHMARK(BM_RenderTopView)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
}  // namespace brushlab

BENCHMARK_MAIN();
