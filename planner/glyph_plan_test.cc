// The image input and the planner on glyphs of a CJK font (Debian's
// fonts-noto-cjk, rendered by FreeType): the target regions, holes
// included, against the font's own ink, and the plans' figures against
// that target.

#include "planner/glyph_image.h"

#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/grid_plan.h"
#include "planner/evaluation.h"
#include "planner/simulation.h"
#include "tests/synthetic_brush.h"

namespace brushlab {
namespace {

// Characters whose counters are closed (口, 日, 国, 田, 回) and others.
const char kGlyphs[] = "口日国田回和书永";

// The font's ink at a point of the sheet: the glyph image's pixel there
// (the image spans the em box of the placement, y down).
bool GlyphInk(const Image8& glyph, const CharacterPlacement& placement, const Vec2& p_in_sheet) {
  const double units_per_mm = kEmUnits / placement.size_mm;
  const double em_x = kEmUnits / 2.0 + (p_in_sheet.x() - placement.x_mm) * units_per_mm;
  const double em_y = kEmBottom + kEmUnits / 2.0 + (p_in_sheet.y() - placement.y_mm) * units_per_mm;
  const double px_per_unit = static_cast<double>(glyph.width) / kEmUnits;
  const long col = std::lround((em_x - kEmUnits / 2.0) * px_per_unit + glyph.width / 2.0 - 0.5);
  const long row = std::lround((kEmBottom + kEmUnits / 2.0 - em_y) * px_per_unit +
                               glyph.height / 2.0 - 0.5);
  if (col < 0 || row < 0 || col >= static_cast<long>(glyph.width) ||
      row >= static_cast<long>(glyph.height)) {
    return false;
  }
  return glyph.pixels[static_cast<std::size_t>(row) * glyph.width + col] < 128;
}

TEST(GlyphInput, TargetRegionsWithTheirHolesAreTheFontsInk) {
  const GlyphImageOptions options;
  CharacterPlacement placement;
  placement.x_mm = 200;
  placement.y_mm = 150;
  placement.size_mm = 100.0 / GlyphEmFraction(options);
  for (const std::string& c : SplitUtf8(kGlyphs)) {
    const Image8 glyph = RenderGlyph(c, options);
    const Character em = CharacterFromGrey(glyph, c, "test glyph");
    const Character placed = PlaceCharacter(em, placement);
    std::vector<StrokeTrajectory> regions;
    int holes = 0;
    for (const CharacterStroke& s : placed.strokes) {
      StrokeTrajectory t;
      t.outline = s.outline;
      t.holes = s.holes;
      holes += static_cast<int>(s.holes.size());
      regions.push_back(t);
    }
    const RasterFrame frame = FrameFor(regions, SimulationOptions());
    const Mask target = RasteriseTarget(regions, frame);
    Mask truth = target;
    for (int r = 0; r < frame.height_px; ++r) {
      for (int col = 0; col < frame.width_px; ++col) {
        truth.pixels[static_cast<std::size_t>(r) * frame.width_px + col] =
            GlyphInk(glyph, placement, frame.SheetFromPixel(col, r)) ? 1 : 0;
      }
    }
    const CoverageMetrics m = CompareMasks(truth, target);
    EXPECT_GT(m.iou(), 0.97) << c << ": " << m.BriefReport();
    if (c == "口" || c == "日" || c == "国" || c == "田" || c == "回") {
      EXPECT_GE(holes, 1) << c;
    }
  }
}

// A model fitted on the virtual robot's true fresh brush; the plans of the
// glyphs cover their targets (holes not counted as ink to cover).
TEST(GlyphInput, PlansCoverTheGlyphs) {
  FootprintData data = test::PlanPoints(test::DefaultPlan());
  test::SynthesizeVirtualBrush("fresh", &data);
  const FootprintModel model = FitFootprintModel(data, FitOptions());
  const GlyphImageOptions glyph;
  EvaluationOptions options;
  options.methods = {PlannerMethod::kInside};
  options.check.robot_brush = "";
  options.size_mm = 100.0 / GlyphEmFraction(glyph);
  const std::vector<MethodEvaluation> e =
      EvaluatePlanner(GlyphCharacters(kGlyphs, glyph), model, LayoutOptions(), options);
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
