#include "planner/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "planner/glyph_image.h"
#include "tests/synthetic_brush.h"

namespace brushlab {
namespace {

// A character of one bar in em units: `length` x `width` about the em
// box's centre (512, 388), horizontal or vertical, its median inset 60
// units from the ends.
Character Bar(const std::string& name, bool vertical, double length = 624, double width = 100) {
  const auto at = [&](double along, double across) {
    return vertical ? Vec2(512 + across, 388 + along) : Vec2(512 + along, 388 + across);
  };
  CharacterStroke s;
  const double l = 0.5 * length, w = 0.5 * width;
  s.outline = {at(-l, -w), at(l, -w), at(l, w), at(-l, w)};
  s.median = {at(-l + 60, 0), at(l - 60, 0)};
  Character c;
  c.name = name;
  c.source = "test";
  c.strokes = {s};
  return c;
}

TEST(PlanPassage, PlacesPlansAndProgramsEveryStroke) {
  const std::vector<Character> em = {Bar("一", false), Bar("丨", true)};
  const std::vector<CharacterPlacement> placements = {{300, 150, 100}, {150, 150, 80}};
  const LayoutOptions layout;
  const PassagePlan plan = PlanPassage(em, placements, test::FreshBrushModel(), PlannerOptions(), layout);
  ASSERT_EQ(plan.characters.size(), 2u);
  // Em units to the sheet: the em box's centre at the placement, size / 1024 mm a unit.
  for (std::size_t c = 0; c < 2; ++c) {
    const double mm_per_unit = placements[c].size_mm / 1024.0;
    const Vec2& corner = em[c].strokes[0].outline[0];
    const Vec2 expected(placements[c].x_mm + (corner.x() - 512) * mm_per_unit,
                        placements[c].y_mm + (corner.y() - 388) * mm_per_unit);
    EXPECT_NEAR((plan.characters[c].strokes[0].outline[0] - expected).norm(), 0.0, 1e-9);
  }
  ASSERT_EQ(plan.strokes.size(), 2u);
  EXPECT_EQ(plan.strokes[1].character, 1);
  int stroke_blocks = 0, inking_blocks = 0;
  for (const ProgramBlock& b : plan.program.blocks) {
    stroke_blocks += b.kind == ProgramBlock::Kind::kStroke;
    inking_blocks += b.kind == ProgramBlock::Kind::kInking;
  }
  EXPECT_EQ(stroke_blocks, 2);
  EXPECT_EQ(inking_blocks, 2);
  // Off the sheet: the error names the character and stroke.
  try {
    PlanPassage({em[0]}, {{405, 150, 100}}, test::FreshBrushModel(), PlannerOptions(), layout);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("character 1 stroke 1"), std::string::npos) << e.what();
  }
}

// The check of a bar 4.9 mm wide: its target is the bar's area; the
// model's sweep and the virtual robot's ink (the true brush the model was
// fitted on) cover it nearly whole.
TEST(CheckPlan, TargetIsTheBarAndBothInksCoverIt) {
  const LayoutOptions layout;
  const PassagePlan plan = PlanPassage({Bar("一", false, 624, 50)}, {{210, 150, 100}}, test::FreshBrushModel(),
                                       PlannerOptions(), layout);
  PlanCheckOptions options;
  options.writing.placement_error = false;
  const PlanCheck check = CheckPlan(plan, layout, options);
  const double mm = 100.0 / 1024.0;
  const double area = 624 * mm * 50 * mm;
  const double perimeter = 2 * (624 + 50) * mm;
  // The raster's rim: under a pixel along the perimeter.
  EXPECT_NEAR(check.target.AreaMm2(), area, perimeter / check.frame.px_per_mm);
  EXPECT_NEAR(check.simulated_metrics.target_mm2, check.target.AreaMm2(), 1e-9);
  // What the model's sweep misses lies at the bar's square ends, which a
  // droplet cannot fill; along its body it misses nothing. Its ink beyond
  // the bar is the width margin and the inside tolerance along both edges
  // (PlannerOptions) and the raster's rim.
  const PartCosts& costs = check.simulated_costs;
  EXPECT_LT(costs.missed_total_mm2[static_cast<int>(StrokePart::kBody)], 0.01 * area);
  EXPECT_GT(check.simulated_metrics.coverage(), 0.9) << check.simulated_metrics.BriefReport();
  EXPECT_LT(check.simulated_metrics.outlying(), 0.1) << check.simulated_metrics.BriefReport();
  ASSERT_TRUE(check.written_metrics.has_value());
  EXPECT_GT(check.written_metrics->coverage(), 0.9) << check.written_metrics->BriefReport();
  EXPECT_LT(check.written_metrics->outlying(), 0.12) << check.written_metrics->BriefReport();
  options.robot_brush = "";
  EXPECT_FALSE(CheckPlan(plan, layout, options).written_metrics.has_value());
}

// Width matching alone (paper IV.A) lets footprints stick out at the ends;
// the default method keeps them inside: less ink outside the target. The
// CSV holds the same figures.
TEST(EvaluatePlanner, ComparesMethodsPerCharacterAndWritesThemAsCsv) {
  EvaluationOptions options;
  options.methods = {PlannerMethod::kWidth, PlannerMethod::kInside};
  options.check.robot_brush = "";
  std::vector<std::pair<std::size_t, std::size_t>> progress;
  const std::vector<MethodEvaluation> e = EvaluatePlanner(
      {Bar("一", false), Bar("丨", true, 500, 80)}, test::FreshBrushModel(), LayoutOptions(), options,
      [&](std::size_t done, std::size_t total) { progress.emplace_back(done, total); });
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(progress.back(), (std::pair<std::size_t, std::size_t>{4, 4}));
  EXPECT_EQ(e[0].method, PlannerMethod::kWidth);
  for (const MethodEvaluation& m : e) {
    ASSERT_EQ(m.characters, (std::vector<std::string>{"一", "丨"}));
    ASSERT_EQ(m.simulated.size(), 2u);
    EXPECT_TRUE(m.written.empty());
    EXPECT_NEAR(m.MeanSimulated(&CoverageMetrics::iou),
                0.5 * (m.simulated[0].iou() + m.simulated[1].iou()), 1e-12);
    EXPECT_GT(m.samples, 100);
  }
  EXPECT_LT(e[1].MeanSimulated(&CoverageMetrics::outlying), e[0].MeanSimulated(&CoverageMetrics::outlying));

  std::istringstream csv(EvaluationCsv(e));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "method,character,sim_coverage,sim_outlying,sim_iou,robot_coverage,robot_outlying,robot_iou");
  int rows = 0;
  for (; std::getline(csv, line); ++rows) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    ASSERT_GE(fields.size(), 5u) << line;
    const MethodEvaluation& m = e[static_cast<std::size_t>(rows / 2)];
    EXPECT_EQ(fields[0], PlannerMethodToString(m.method));
    EXPECT_EQ(fields[1], m.characters[static_cast<std::size_t>(rows % 2)]);
    EXPECT_NEAR(std::stod(fields[2]), m.simulated[static_cast<std::size_t>(rows % 2)].coverage(), 1e-4);
    EXPECT_NEAR(std::stod(fields[4]), m.simulated[static_cast<std::size_t>(rows % 2)].iou(), 1e-4);
  }
  EXPECT_EQ(rows, 4);
}

// A model fitted on the virtual robot's true fresh brush; the plans of the
// glyphs cover their targets (holes not counted as ink to cover).
TEST(EvaluatePlanner, PlansCoverTheGlyphsOfAFont) {
  FootprintData data = test::PlanPoints(test::DefaultPlan());
  test::SynthesizeVirtualBrush("fresh", &data);
  const FootprintModel model = FitFootprintModel(data, FitOptions());
  const GlyphImageOptions glyph;
  EvaluationOptions options;
  options.methods = {PlannerMethod::kInside};
  options.check.robot_brush = "";
  options.size_mm = 100.0 / GlyphEmFraction(glyph);
  const std::vector<MethodEvaluation> e =
      EvaluatePlanner(GlyphCharacters("口日国田回和书永", glyph), model, LayoutOptions(), options);
  ASSERT_EQ(e.size(), 1u);
  for (std::size_t i = 0; i < e[0].characters.size(); ++i) {
    EXPECT_GT(e[0].simulated[i].coverage(), 0.85) << e[0].characters[i];
    EXPECT_GT(e[0].simulated[i].iou(), 0.8) << e[0].characters[i];
  }
  EXPECT_GT(e[0].MeanSimulated(&CoverageMetrics::coverage), 0.9);
  EXPECT_GT(e[0].MeanSimulated(&CoverageMetrics::iou), 0.85);
}

}  // namespace
}  // namespace brushlab
