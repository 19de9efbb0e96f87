// The benchmark's workflow: named scenarios, and one photo measured
// against the truth.

#include "calibration/extraction_benchmark.h"

#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/grid_plan.h"
#include "calibration/benchmark_families.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

// The bit of irregular_outline (footprint_extraction.h).
constexpr int kIrregularOutlineBit = 5;
static_assert((1u << kIrregularOutlineBit) == kFlagIrregularOutline);

Plan SmallPlan() {
  GridOptions grid;
  grid.inclinations_deg = {20};
  grid.pressures_mm = {5, 9};
  LayoutOptions layout;
  layout.registration_marks = 1;
  return MakeGridPlan(grid, layout);
}

PhotoOptions SmallPhoto() {
  PhotoOptions o;
  o.width_px = 3000;
  o.height_px = 2000;
  return o;
}

TEST(ExtractionBenchmark, UnknownScenarioNamesTheKnownOnes) {
  try {
    FindNamedBenchmarkScenario("sunny");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no scenario 'sunny' (there are default, hard"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(FindNamedBenchmarkScenario("camera").photo.width_px, 4240);
}

// Every planned grid stroke of the sheet is compared (registration marks
// apart): on a sheet drawn without ink, every one is missing, and the sheet
// is not registered.
TEST(ExtractionBenchmark, ABlankSheetIsAllMissing) {
  const Plan plan = SmallPlan();
  const SheetMeasurement m = MeasureSheetPhoto(plan, 0, {}, BrushProfile(), SmallPhoto());
  std::size_t grid = 0;
  for (const PlannedStroke& s : plan.strokes) grid += s.role == StrokeRole::kGrid;
  ASSERT_EQ(m.errors.size(), grid);
  EXPECT_EQ(m.registration.status, RegistrationStatus::kFallback);
  for (const FootprintTruthError& e : m.errors) {
    EXPECT_FALSE(e.found);
    EXPECT_TRUE(std::isnan(e.worst_mm));
  }
}

// The footprints of a small photo (6 MP) are near their truth, and the
// comparison is of the stroke it names.
TEST(ExtractionBenchmark, AMeasuredSheetComparesEachStrokeWithItsTruth) {
  const Plan plan = SmallPlan();
  const SheetMeasurement m =
      MeasureSheetPhoto(plan, 0, SynthesizePlanInk(plan, 0), BrushProfile(), SmallPhoto());
  ASSERT_EQ(m.errors.size(), 2u);
  for (std::size_t i = 0; i < m.errors.size(); ++i) {
    EXPECT_EQ(m.errors[i].stroke, m.strokes[i].stroke);
    ASSERT_TRUE(m.errors[i].found) << m.extracted[i].why;
    EXPECT_LT(m.errors[i].worst_mm, 0.5);
  }
  EXPECT_THROW(MeasureSheetPhoto(plan, 5, {}, BrushProfile(), SmallPhoto()), Error);
}

// The camera scenario's soft, noisy photo from the other side: the tracing
// finds the edges of many outlines only part of the way round and flags
// them. Refining those by a model of their pixels gives back the ones it
// explains all round, and none of them is then far from the true brush.
TEST(ExtractionBenchmark, FlaggedOutlinesTheModelExplainsAreGivenBack) {
  BenchmarkOptions o;
  o.sheets = 1;
  o.extraction.refine_flagged = false;
  const BenchmarkScenario camera = FindNamedBenchmarkScenario("camera");
  const TruthComparisonSummary traced = RunBenchmarkScenario(camera, o).figures;
  o.extraction.refine_flagged = true;
  const TruthComparisonSummary refined = RunBenchmarkScenario(camera, o).figures;
  // Outlines flagged for their tracing: the case at hand.
  ASSERT_GT(traced.flag_counts[kIrregularOutlineBit], 10) << traced.BriefReport();
  EXPECT_EQ(refined.found, traced.found);
  // A third of them at least are given back: the verdict refuses an
  // outline whose tip the model does not explain, however much of the rest
  // it does (on this sheet about 10 of 26).
  EXPECT_GE(refined.unflagged, traced.unflagged + traced.flag_counts[kIrregularOutlineBit] / 3) << refined.BriefReport();
  EXPECT_EQ(refined.silent_bad, 0) << refined.BriefReport();
  EXPECT_LT(refined.unflagged_p95_mm, 0.4) << refined.BriefReport();
  // The footprints given back are nearly as accurate as the traced ones:
  // on this soft photo the model's edges sit about 0.01 mm further off.
  EXPECT_LT(refined.median_mm, traced.median_mm + 0.02) << refined.BriefReport();
}

// The brush family's bent and lopsided tips: the tip model doubts many
// of them (its cut ahead of the outline's tip) on footprints no worse than
// the unflagged ones. A model of the pixels that explains the whole
// outline, its tip with it, answers those doubts along the tip's axis:
// some are given back, none far from the true brush; a back flat across
// the wedge (a doubt about where the tip lies aside) is not answered.
TEST(ExtractionBenchmark, TipDoubtsAlongItsAxisTheModelExplainsAreGivenBack) {
  const DrawnPhoto p = DrawBenchmarkPhoto("brush", BenchmarkSplit::kTune, 0);
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  const std::vector<InkTrace> ink = SynthesizePlanInk(plan, p.sheet);
  ExtractionOptions o;
  o.refine_flagged = false;
  const SheetMeasurement traced = MeasureSheetPhoto(plan, p.sheet, ink, p.brush, p.photo, o);
  o.refine_flagged = true;
  const SheetMeasurement refined = MeasureSheetPhoto(plan, p.sheet, ink, p.brush, p.photo, o);
  ASSERT_EQ(traced.extracted.size(), refined.extracted.size());
  int tip_doubted = 0, given_back = 0;
  for (std::size_t i = 0; i < traced.extracted.size(); ++i) {
    const FootprintExtraction& t = traced.extracted[i];
    const FootprintExtraction& r = refined.extracted[i];
    if (t.found && t.why.find("the back is flat") != std::string::npos) {
      EXPECT_NE(r.flags, 0u) << "stroke " << r.stroke << ": a tip placed aside answered along its axis";
    }
    const bool along_axis = t.why.find("the tip model cuts") != std::string::npos;
    if (!(t.found && t.flags == kFlagIrregularOutline && along_axis)) continue;
    ++tip_doubted;
    if (!(r.found && r.flags == 0)) continue;
    ++given_back;
    EXPECT_LT(refined.errors[i].worst_mm, 0.5) << "stroke " << r.stroke;
  }
  // The case at hand.
  ASSERT_GT(tip_doubted, 2);
  EXPECT_GT(given_back, 0);
  for (std::size_t i = 0; i < refined.extracted.size(); ++i) {
    if (refined.extracted[i].found && refined.extracted[i].flags == 0) {
      EXPECT_LT(refined.errors[i].worst_mm, 0.5) << "stroke " << refined.extracted[i].stroke << ": silent";
    }
  }
}

}  // namespace
}  // namespace brushlab
