// Glyphs of a CJK font (Debian's fonts-noto-cjk, rendered by FreeType) and
// the image input on them: the target regions, holes included, against the
// font's own ink.

#include "planner/glyph_image.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "datasets/error.h"
#include "planner/simulation.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// Characters whose counters are closed (口, 日, 国, 田, 回) and others.
constexpr char kGlyphs[] = "口日国田回和书永";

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

// The glyph's ink is centred in its image, the em square em_px wide with
// margin_px of paper around it.
TEST(RenderGlyph, InkCentredInTheEmSquareWithPaperAround) {
  GlyphImageOptions options;
  options.em_px = 200;
  options.margin_px = 10;
  const Image8 glyph = RenderGlyph("口", options);
  ASSERT_EQ(glyph.width, 220u);
  ASSERT_EQ(glyph.height, 220u);
  ASSERT_EQ(glyph.channels, 1u);
  EXPECT_DOUBLE_EQ(GlyphEmFraction(options), 200.0 / 220.0);
  long min_col = 1 << 20, max_col = -1, min_row = 1 << 20, max_row = -1, ink = 0;
  for (long r = 0; r < 220; ++r) {
    for (long c = 0; c < 220; ++c) {
      const std::uint8_t v = glyph.pixels[static_cast<std::size_t>(r * 220 + c)];
      if (v >= 128) continue;
      ++ink;
      min_col = std::min(min_col, c);
      max_col = std::max(max_col, c);
      min_row = std::min(min_row, r);
      max_row = std::max(max_row, r);
    }
  }
  // 口 is a box: ink near its four sides, paper in its middle and margins.
  ASSERT_GT(ink, 0);
  EXPECT_NEAR(0.5 * (min_col + max_col), 109.5, 1.5);
  EXPECT_NEAR(0.5 * (min_row + max_row), 109.5, 1.5);
  EXPECT_GE(min_col, 10);
  EXPECT_GE(min_row, 10);
  EXPECT_LE(max_col, 209);
  EXPECT_LE(max_row, 209);
  EXPECT_GT(max_col - min_col, 100);
  EXPECT_EQ(glyph.pixels[110 * 220 + 110], 255);
}

TEST(RenderGlyph, BadOptionsFontsAndCharactersAreNamed) {
  GlyphImageOptions small;
  small.em_px = 32;
  EXPECT_THROW(small.Check(), Error);
  GlyphImageOptions thin;
  thin.margin_px = 1;
  EXPECT_THROW(thin.Check(), Error);
  test::TempDir dir;
  const std::string not_a_font = dir.File("font.ttf");
  std::ofstream(not_a_font) << "not a font";
  GlyphImageOptions bad_font;
  bad_font.font_path = not_a_font;
  try {
    RenderGlyph("口", bad_font);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("font.ttf"), std::string::npos) << e.what();
  }
  // A space draws nothing.
  EXPECT_THROW(RenderGlyph(" ", GlyphImageOptions()), Error);
  EXPECT_THROW(FindCjkFont(dir.File("missing.ttc")), Error);
}

}  // namespace
}  // namespace brushlab
