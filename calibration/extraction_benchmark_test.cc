// The benchmark's workflow: named scenarios, and one photo measured
// against the truth.

#include "calibration/extraction_benchmark.h"

#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/grid_plan.h"
#include "acquisition/synthetic_ink.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

Plan SmallPlan() {
  GridOptions grid;
  grid.inclinations_deg = {20};
  grid.pressures_mm = {5, 9};
  return MakeGridPlan(grid, LayoutOptions());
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

// Every planned stroke of the sheet is compared: on a sheet drawn without
// ink, every one is missing.
TEST(ExtractionBenchmark, ABlankSheetIsAllMissing) {
  const Plan plan = SmallPlan();
  const SheetMeasurement m = MeasureSheetPhoto(plan, 0, {}, BrushProfile(), SmallPhoto());
  ASSERT_EQ(m.errors.size(), plan.strokes.size());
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

}  // namespace
}  // namespace brushlab
