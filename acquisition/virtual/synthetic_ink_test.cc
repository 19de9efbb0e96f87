#include "acquisition/virtual/synthetic_ink.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_controller.h"
#include "acquisition/virtual/virtual_robot.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;

struct UnitVector {
  double x, y;
};

Plan SmallPlan() {
  GridOptions grid;
  grid.inclinations_deg = {5, 30};
  grid.pressures_mm = {2, 6};
  return MakeGridPlan(grid, LayoutOptions());
}

// The stroke body from the planned start to the dwell position, the
// insertion ramping over its first third, then its reference line to the
// right of travel at the layout's offset and length.
TEST(SyntheticInk, StrokesAndReferenceLinesWhereThePlanPutsThem) {
  const Plan plan = SmallPlan();
  const LayoutOptions layout;
  const std::vector<InkTrace> traces = SynthesizePlanInk(plan, 0);
  ASSERT_EQ(traces.size(), 2 * plan.strokes.size());
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const PlannedStroke& s = plan.strokes[k];
    // The grid's strokes; the registration marks are shorter strokes of
    // their own layout.
    if (s.role != StrokeRole::kGrid) continue;
    const UnitVector along{std::cos(s.direction_deg * kDeg), std::sin(s.direction_deg * kDeg)};
    const InkTrace& body = traces[2 * k];
    const InkTrace& reference = traces[2 * k + 1];
    EXPECT_EQ(body.stroke, s.stroke);
    EXPECT_EQ(reference.stroke, s.stroke);
    // 50 mm at 0.5 mm a sample, both ends included.
    ASSERT_EQ(body.samples.size(), 101u);
    const ContactSample& start = body.samples.front();
    const ContactSample& dwell = body.samples.back();
    EXPECT_NEAR(start.x_mm, s.x_mm - s.length_mm * along.x, 1e-9);
    EXPECT_NEAR(start.y_mm, s.y_mm - s.length_mm * along.y, 1e-9);
    EXPECT_EQ(start.pressure_mm, 0.0);
    EXPECT_NEAR(dwell.x_mm, s.x_mm, 1e-9);
    EXPECT_NEAR(dwell.y_mm, s.y_mm, 1e-9);
    EXPECT_EQ(dwell.pressure_mm, s.pressure_mm);
    EXPECT_EQ(dwell.dwell_s, layout.dwell_s);
    // A third of the way along: full pressure; a sixth: half.
    const double third = body.samples[34].pressure_mm, sixth = body.samples[17].pressure_mm;
    EXPECT_EQ(third, s.pressure_mm);
    EXPECT_NEAR(sixth, 0.5 * s.pressure_mm, 0.02 * s.pressure_mm);
    for (const ContactSample& c : body.samples) {
      EXPECT_EQ(c.inclination_deg, s.inclination_deg);
      EXPECT_EQ(c.heading_deg, s.direction_deg);
    }
    ASSERT_EQ(reference.samples.size(), 2u);
    const UnitVector right{along.y, -along.x};
    const auto offset = [&](const ContactSample& c) {
      return (c.x_mm - s.x_mm) * right.x + (c.y_mm - s.y_mm) * right.y;
    };
    const auto beside = [&](const ContactSample& c) {
      return (c.x_mm - s.x_mm) * along.x + (c.y_mm - s.y_mm) * along.y;
    };
    EXPECT_NEAR(offset(reference.samples[0]), layout.reference_offset_mm, 1e-9);
    EXPECT_NEAR(offset(reference.samples[1]), layout.reference_offset_mm + layout.reference_length_mm, 1e-9);
    EXPECT_NEAR(beside(reference.samples[0]), 0.0, 1e-9);
    EXPECT_NEAR(beside(reference.samples[1]), 0.0, 1e-9);
  }
}

// The same strokes drawn by the virtual controller from the grid's G-code
// (no placement error): each stroke's dwell lies where the synthetic ink
// puts it, at the same insertion and inclination.
TEST(SyntheticInk, DwellsAreWhereTheVirtualControllerDrawsTheProgram) {
  const Plan plan = SmallPlan();
  VirtualControllerOptions options = ControllerOptionsFor(plan, ShippedBrushProfile("fresh"));
  options.placement_sigma_along_mm = options.placement_sigma_across_mm = 0.0;
  VirtualController controller(options);
  for (const ProgramLine& line : ToProgramLines(MakeRobotProgram(plan))) {
    const std::vector<std::string> replies = controller.ExecuteLine(line.text);
    ASSERT_FALSE(replies.empty());
    ASSERT_EQ(replies.back(), "ok") << line.text;
  }
  SyntheticInkOptions no_references;
  no_references.reference_lines = false;
  const std::vector<InkTrace> synthetic = SynthesizePlanInk(plan, 0, no_references);
  ASSERT_EQ(synthetic.size(), plan.strokes.size());
  ASSERT_EQ(controller.ink().count(0), 1u);
  for (const InkTrace& want : synthetic) {
    // The controller's dwell of this stroke: its longest still sample.
    const ContactSample* dwell = nullptr;
    for (const InkTrace& t : controller.ink().at(0)) {
      if (t.stroke != want.stroke) continue;
      for (const ContactSample& c : t.samples) {
        if (dwell == nullptr || c.dwell_s > dwell->dwell_s) dwell = &c;
      }
    }
    ASSERT_NE(dwell, nullptr) << "stroke " << want.stroke << " not drawn";
    const ContactSample& end = want.samples.back();
    EXPECT_NEAR(dwell->x_mm, end.x_mm, 1e-6) << "stroke " << want.stroke;
    EXPECT_NEAR(dwell->y_mm, end.y_mm, 1e-6) << "stroke " << want.stroke;
    // The program writes z and the angles to 4 decimals.
    EXPECT_NEAR(dwell->pressure_mm, end.pressure_mm, 1e-4) << "stroke " << want.stroke;
    EXPECT_NEAR(dwell->inclination_deg, end.inclination_deg, 1e-4) << "stroke " << want.stroke;
    EXPECT_NEAR(dwell->dwell_s, end.dwell_s, 1e-6) << "stroke " << want.stroke;
  }
}

TEST(SyntheticInk, BadOptionsAndSheetsAreRefused) {
  const Plan plan = SmallPlan();
  try {
    SynthesizePlanInk(plan, 1);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("the plan has no sheet 1 (it has 1)"));
  }
  EXPECT_THROW(SynthesizePlanInk(plan, -1), Error);
  SyntheticInkOptions ramp;
  ramp.pressure_ramp_fraction = 0.0;
  EXPECT_THROW(SynthesizePlanInk(plan, 0, ramp), Error);
  SyntheticInkOptions step;
  step.sample_step_mm = -1;
  EXPECT_THROW(step.Check(), Error);
  SyntheticInkOptions tilt;
  tilt.reference_inclination_deg = 90;
  EXPECT_THROW(tilt.Check(), Error);
  SyntheticInkOptions dwell;
  dwell.dwell_s = 1.5;
  EXPECT_EQ(SynthesizePlanInk(plan, 0, dwell).front().samples.back().dwell_s, 1.5);
}

}  // namespace
}  // namespace brushlab
