#include "planner/character.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

double PolygonArea(const Polyline2& ring) {
  double a = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& p = ring[i];
    const Vec2& q = ring[(i + 1) % ring.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * std::abs(a);
}

TEST(SvgPath, LinesAndClose) {
  const auto paths = ParseSvgPath("M 0 0 L 10 0 L 10 5 L 0 5 Z", "test");
  ASSERT_EQ(paths.size(), 1u);
  ASSERT_EQ(paths[0].size(), 4u);
  EXPECT_DOUBLE_EQ(PolygonArea(paths[0]), 50.0);
}

TEST(SvgPath, RelativeHorizontalVerticalAndImplicitLineTo) {
  const auto paths = ParseSvgPath("m 1,1 10,0 v 5 h -10 z", "test");
  ASSERT_EQ(paths.size(), 1u);
  EXPECT_DOUBLE_EQ(PolygonArea(paths[0]), 50.0);
  EXPECT_DOUBLE_EQ(paths[0][2].x(), 11.0);
  EXPECT_DOUBLE_EQ(paths[0][2].y(), 6.0);
}

// A quarter circle drawn as a cubic Bézier (the standard 0.5523 handle):
// the flattened points lie on the curve, and the chords stay within the
// tolerance of the circle (the Bézier itself deviates by 2.7e-4 R).
TEST(SvgPath, CurvesFlattenWithinTolerance) {
  const double r = 100.0, k = 0.5522847498 * r;
  SvgPathOptions options;
  options.tolerance = 0.05;
  const std::string d = "M 100 0 C 100 " + std::to_string(k) + " " + std::to_string(k) +
                        " 100 0 100 L 0 0 Z";
  const auto paths = ParseSvgPath(d, "test", options);
  ASSERT_EQ(paths.size(), 1u);
  const Polyline2& ring = paths[0];
  ASSERT_GT(ring.size(), 10u);
  for (std::size_t i = 0; i + 2 < ring.size(); ++i) {
    const Vec2 mid = 0.5 * (ring[i] + ring[i + 1]);
    EXPECT_NEAR(ring[i].norm(), r, 0.03);
    EXPECT_LT(r - mid.norm(), options.tolerance + 0.03);
  }
  // Quadratic: the chord midpoints stay within the tolerance of the parabola.
  const auto q = ParseSvgPath("M 0 0 Q 50 100 100 0", "test", options);
  ASSERT_EQ(q.size(), 1u);
  for (std::size_t i = 0; i + 1 < q[0].size(); ++i) {
    const Vec2 mid = 0.5 * (q[0][i] + q[0][i + 1]);
    // The parabola y = 2x - x^2/50 through (0,0), (100,0) with apex 50.
    const double y = 2 * mid.x() - mid.x() * mid.x() / 50.0;
    EXPECT_LT(std::abs(mid.y() - y), options.tolerance * 1.01);
  }
  EXPECT_GT(q[0].size(), 20u);
}

TEST(SvgPath, BadPathsNameTheProblem) {
  const auto message = [](const std::string& d) {
    try {
      ParseSvgPath(d, "stroke 3");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("M 0 0 X 3 4").find("stroke 3: bad SVG path at character 6: unsupported command 'X'"),
            std::string::npos);
  EXPECT_NE(message("M 0 0 L 3").find("the path ends where a number is expected"),
            std::string::npos);
  EXPECT_NE(message("M 0 0 L 3 abc").find("expected a number"), std::string::npos);
  EXPECT_NE(message("L 3 4").find("a segment before the first M"), std::string::npos);
  EXPECT_NE(message("10 10").find("a number where a command is expected"), std::string::npos);
}

TEST(CharacterJson, ParsesStrokesAndMedians) {
  const Character c = ParseCharacterJson(
      R"({"strokes": ["M 0 0 L 100 0 L 100 50 L 0 50 Z", "M 0 100 Q 50 150 100 100 L 100 120 L 0 120 Z"],
          "medians": [[[5, 25], [95, 25]], [[5, 110], [50, 125], [95, 110]]]})",
      "x", "x.json");
  ASSERT_EQ(c.strokes.size(), 2u);
  EXPECT_DOUBLE_EQ(PolygonArea(c.strokes[0].outline), 5000.0);
  EXPECT_EQ(c.strokes[1].median.size(), 3u);
}

TEST(CharacterJson, BadInputNamesFileAndStroke) {
  const auto message = [](const std::string& text) {
    try {
      ParseCharacterJson(text, "x", "x.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("x.json: not valid JSON"), std::string::npos);
  EXPECT_NE(message(R"({"strokes": []})").find("expected an object with arrays"), std::string::npos);
  EXPECT_NE(message(R"({"strokes": ["M 0 0 L 1 0 L 1 1 Z"], "medians": []})").find("1 strokes but 0 medians"),
            std::string::npos);
  EXPECT_NE(message(R"({"strokes": ["M 0 0 L 1 0 Q 1"], "medians": [[[0,0],[1,1]]]})")
                .find("x.json: stroke 1: bad SVG path"),
            std::string::npos);
  EXPECT_NE(message(R"({"strokes": ["M 0 0 L 1 0 L 1 1 Z"], "medians": [[[0,0]]]})")
                .find("stroke 1: the median needs at least 2 points"),
            std::string::npos);
  EXPECT_NE(message(R"({"strokes": ["M 0 0 L 1 0 L 2 0 Z"], "medians": [[[0,0],[1,0]]]})")
                .find("stroke 1: the outline encloses no area"),
            std::string::npos);
}

// The shipped data (tools/setup installs it): 永 has the five strokes of
// the eight principles, every median point inside the em box.
TEST(HanziWriterData, LoadsYong) {
  const std::string dir = FindHanziDataDir();
  const Character c = LoadHanziCharacter("永", dir);
  ASSERT_EQ(c.strokes.size(), 5u);
  for (const CharacterStroke& s : c.strokes) {
    EXPECT_GE(s.outline.size(), 8u);
    for (const Vec2& p : s.median) {
      EXPECT_GE(p.x(), 0.0);
      EXPECT_LE(p.x(), kEmUnits);
      EXPECT_GE(p.y(), kEmBottom);
      EXPECT_LE(p.y(), kEmBottom + kEmUnits);
    }
  }
  try {
    LoadHanziCharacter("A", dir);
    FAIL() << "no error for a character not in the data";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'A' (U+0041) is not in hanzi-writer-data"),
              std::string::npos);
  }
}

TEST(HanziWriterData, DataDirFromOptionAndEnvironment) {
  test::TempDir dir;
  EXPECT_EQ(FindHanziDataDir(dir.path().string()), dir.path().string());
  EXPECT_THROW(FindHanziDataDir(dir.File("missing")), Error);
}

TEST(Utf8, SplitsCharacters) {
  const auto chars = SplitUtf8("永和 九年\n");
  ASSERT_EQ(chars.size(), 4u);
  EXPECT_EQ(chars[0], "永");
  EXPECT_EQ(chars[3], "年");
  EXPECT_EQ(CodePointName("永"), "U+6C38");
  EXPECT_THROW(SplitUtf8(std::string("\xe6\xb0", 2)), Error);
}

TEST(Placement, EmBoxToSheet) {
  CharacterPlacement p;
  p.x_mm = 200;
  p.y_mm = 150;
  p.size_mm = 102.4;
  const Vec2 top_left = SheetFromEm(p, Vec2(0, 900));
  EXPECT_NEAR(top_left.x(), 200 - 51.2, 1e-12);
  EXPECT_NEAR(top_left.y(), 150 + 51.2, 1e-12);
  const Vec2 bottom_right = SheetFromEm(p, Vec2(1024, -124));
  EXPECT_NEAR(bottom_right.x(), 200 + 51.2, 1e-12);
  EXPECT_NEAR(bottom_right.y(), 150 - 51.2, 1e-12);
}

// Columns top to bottom, columns right to left.
TEST(Placement, PassageInColumnsRightToLeft) {
  PassageLayoutOptions o;
  o.size_mm = 100;
  o.gap_mm = 10;
  o.per_column = 2;
  o.first_x_mm = 300;
  o.first_y_mm = 200;
  const auto p = LayoutPassage(4, o);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_DOUBLE_EQ(p[1].x_mm, 300);
  EXPECT_DOUBLE_EQ(p[1].y_mm, 90);
  EXPECT_DOUBLE_EQ(p[2].x_mm, 190);
  EXPECT_DOUBLE_EQ(p[2].y_mm, 200);
  // Centred on A3 landscape: the block of 2 x 2 boxes, 210 mm square.
  o.per_column = 0;
  const Vec2 first = CentredFirstCharacter(4, o, 420, 297);
  EXPECT_DOUBLE_EQ(first.x(), 210 + 105 - 50);
  EXPECT_DOUBLE_EQ(first.y(), 148.5 + 105 - 50);
  o.first_x_mm = first.x();
  o.first_y_mm = first.y();
  const auto q = LayoutPassage(4, o);
  EXPECT_DOUBLE_EQ(q[3].x_mm, 210 - 105 + 50);
  EXPECT_DOUBLE_EQ(q[3].y_mm, 148.5 - 105 + 50);
}

}  // namespace
}  // namespace brushlab
