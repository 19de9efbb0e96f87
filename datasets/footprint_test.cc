#include "datasets/footprint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace brushlab {
namespace {


// An ellipse centred at (cu, cv) with semi-axes a (across) and b (along),
// as a dense polygon, counter-clockwise or clockwise.
std::vector<Point2> Ellipse(double cu, double cv, double a, double b, int n, bool clockwise) {
  std::vector<Point2> outline;
  for (int i = 0; i < n; ++i) {
    const double t = (clockwise ? -1.0 : 1.0) * 2.0 * std::numbers::pi * i / n - std::numbers::pi / 2;
    outline.push_back({cu + a * std::cos(t), cv + b * std::sin(t)});
  }
  return outline;
}

TEST(Footprint, EllipseGivesTheAnalyticVertices) {
  for (bool clockwise : {false, true}) {
    const double cu = 1.0, cv = -2.0, a = 3.0, b = 5.0;
    const auto vertices = ConstructVertices(Ellipse(cu, cv, a, b, 4000, clockwise));
    ASSERT_TRUE(vertices.has_value());
    const auto& x = *vertices;
    const double tol = 1e-3;
    EXPECT_NEAR(x[0].u, cu, tol);
    EXPECT_NEAR(x[0].v, cv - b, tol);  // tip: most negative v
    EXPECT_NEAR(x[4].v, cv + b, tol);
    // Cross lines at 1/4, 1/2, 3/4 of the centre line: v = cv - b/2, cv, cv + b/2.
    const double half_chord = a * std::sqrt(1.0 - 0.25);
    EXPECT_NEAR(x[1].u, cu - half_chord, tol);
    EXPECT_NEAR(x[1].v, cv - b / 2, tol);
    EXPECT_NEAR(x[2].u, cu - a, tol);
    EXPECT_NEAR(x[2].v, cv, tol);
    EXPECT_NEAR(x[3].u, cu - half_chord, tol);
    EXPECT_NEAR(x[3].v, cv + b / 2, tol);
    EXPECT_NEAR(x[5].u, cu + half_chord, tol);
    EXPECT_NEAR(x[5].v, cv + b / 2, tol);
    EXPECT_NEAR(x[6].u, cu + a, tol);
    EXPECT_NEAR(x[7].u, cu + half_chord, tol);
    EXPECT_NEAR(x[7].v, cv - b / 2, tol);
    EXPECT_NEAR(FootprintWidth(x), 2 * a, tol);
    EXPECT_NEAR(FootprintCentre(x).u, cu, tol);
    EXPECT_NEAR(FootprintCentre(x).v, cv, tol);
  }
}

TEST(Footprint, TiltedTipUsesTheMiddleCentreLine) {
  // A triangle whose tip and bottom are not on one vertical line: the centre
  // line lies half way between them.
  const std::vector<Point2> outline = {{0, 0}, {-2, 6}, {4, 8}, {7, 6}};
  const auto x = ConstructVertices(outline);
  ASSERT_TRUE(x.has_value());
  EXPECT_DOUBLE_EQ((*x)[0].u, 0);
  EXPECT_DOUBLE_EQ((*x)[4].u, 4);
  // v = 4 (1/2): left edge (0,0)-(-2,6) at u = -4/3, right edge (0,0)-(7,6) at 14/3.
  EXPECT_NEAR((*x)[2].u, -4.0 / 3.0, 1e-12);
  EXPECT_NEAR((*x)[6].u, 14.0 / 3.0, 1e-12);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_LT((*x)[static_cast<std::size_t>(k)].u, 2.0);
    EXPECT_GT((*x)[static_cast<std::size_t>(8 - k)].u, 2.0);
  }
}

TEST(Footprint, CorrectedTipAndBottomRecomputeTheSides) {
  const auto outline = Ellipse(0, 0, 2, 4, 2000, false);
  const auto x = ConstructVertices(outline, {0, -2}, {0, 4});
  ASSERT_TRUE(x.has_value());
  EXPECT_EQ((*x)[0].v, -2);
  EXPECT_EQ((*x)[4].v, 4);
  // Middle cross line at v = 1: u = 2 * sqrt(1 - 1/16).
  EXPECT_NEAR((*x)[2].v, 1.0, 1e-12);
  EXPECT_NEAR((*x)[6].u, 2 * std::sqrt(1 - 1.0 / 16), 1e-4);
}

TEST(Footprint, DegenerateOutlinesGiveNothing) {
  EXPECT_FALSE(ConstructVertices({}).has_value());
  EXPECT_FALSE(ConstructVertices({{0, 0}, {1, 1}}).has_value());
  EXPECT_FALSE(ConstructVertices({{0, 0}, {1, 0}, {2, 0}}).has_value());  // no extent in v
  // Tip and bottom given upside down.
  EXPECT_FALSE(ConstructVertices(Ellipse(0, 0, 1, 1, 100, false), {0, 1}, {0, -1}).has_value());
}

}  // namespace
}  // namespace brushlab
