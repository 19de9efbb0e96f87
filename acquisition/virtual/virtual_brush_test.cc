#include "acquisition/virtual/virtual_brush.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "datasets/error.h"

namespace brushlab {
namespace {


// Extents of an outline measured from its points alone.
struct Extent {
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
  double length() const { return v_max - v_min; }
  double width() const { return u_max - u_min; }
};

Extent ExtentOf(const std::vector<Point2>& outline) {
  Extent e;
  for (const Point2& p : outline) {
    e.u_min = std::min(e.u_min, p.u);
    e.u_max = std::max(e.u_max, p.u);
    e.v_min = std::min(e.v_min, p.v);
    e.v_max = std::max(e.v_max, p.v);
  }
  return e;
}

double SignedArea(const std::vector<Point2>& outline) {
  double area = 0.0;
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const Point2& a = outline[i];
    const Point2& b = outline[(i + 1) % outline.size()];
    area += a.u * b.v - b.u * a.v;
  }
  return 0.5 * area;
}

// Interior angle at outline point i, deg.
double AngleAt(const std::vector<Point2>& outline, std::size_t i) {
  const std::size_t n = outline.size();
  const Point2& p = outline[i];
  const Point2& a = outline[(i + n - 1) % n];
  const Point2& b = outline[(i + 1) % n];
  const double dot = (a.u - p.u) * (b.u - p.u) + (a.v - p.v) * (b.v - p.v);
  const double na = std::hypot(a.u - p.u, a.v - p.v), nb = std::hypot(b.u - p.u, b.v - p.v);
  return std::acos(std::clamp(dot / (na * nb), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

class VirtualBrushTest : public ::testing::TestWithParam<const char*> {
 protected:
  BrushProfile profile_ = ShippedBrushProfile(GetParam());
};

TEST_P(VirtualBrushTest, PlausibleSizesForAMediumBrush) {
  const Extent deep = ExtentOf(FootprintOutline(profile_, 15.0, 50.0));
  EXPECT_GT(deep.length(), 20.0);
  EXPECT_LT(deep.length(), 30.0);
  EXPECT_GT(deep.width(), 8.0);
  EXPECT_LT(deep.width(), 14.0);
  for (double theta : {5.0, 50.0}) {
    const Extent light = ExtentOf(FootprintOutline(profile_, 1.0, theta));
    EXPECT_GT(light.length(), 1.5) << theta;
    EXPECT_LT(light.length(), 5.0) << theta;
    EXPECT_GT(light.width(), 0.7) << theta;
    EXPECT_LT(light.width(), 3.5) << theta;
  }
  // Just touching: a tiny contact.
  const Extent touch = ExtentOf(FootprintOutline(profile_, 0.0, 20.0));
  EXPECT_GT(touch.length(), 0.0);
  EXPECT_LT(touch.length(), 1.0);
  EXPECT_LT(touch.width(), 1.0);
  // And the size the model reports is the outline's.
  const FootprintSize size = TrueFootprintSize(profile_, 15.0, 50.0);
  EXPECT_NEAR(size.length_mm, deep.length(), 1e-9);
  EXPECT_NEAR(size.width_mm, deep.width(), 0.02);
}

TEST_P(VirtualBrushTest, GrowsMonotonicallyWithPressureAndInclination) {
  for (double theta = 0.0; theta <= 60.0; theta += 5.0) {
    for (double d = 0.0; d <= 20.0; d += 0.5) {
      const Extent e = ExtentOf(FootprintOutline(profile_, d, theta));
      const Extent deeper = ExtentOf(FootprintOutline(profile_, d + 0.5, theta));
      const Extent steeper = ExtentOf(FootprintOutline(profile_, d, theta + 5.0));
      EXPECT_GT(deeper.length(), e.length()) << d << " " << theta;
      EXPECT_GT(deeper.width(), e.width()) << d << " " << theta;
      if (d > 0.0) {
        EXPECT_GT(steeper.length(), e.length()) << d << " " << theta;
        EXPECT_GT(steeper.width(), e.width()) << d << " " << theta;
      }
    }
  }
}

TEST_P(VirtualBrushTest, TipTrailsAtTheMostNegativeV) {
  for (double theta : {0.0, 5.0, 30.0, 50.0}) {
    for (double d : {0.0, 1.0, 8.0, 15.0}) {
      const std::vector<Point2> outline = FootprintOutline(profile_, d, theta);
      ASSERT_EQ(outline.size(), 256u);
      for (std::size_t i = 1; i < outline.size(); ++i) EXPECT_GT(outline[i].v, outline[0].v);
      const FootprintVertices vertices = TrueVertices(profile_, d, theta);
      EXPECT_EQ(vertices[0].u, outline[0].u);
      EXPECT_EQ(vertices[0].v, outline[0].v);
      // The undeformed tip lies L sin θ behind the tool point; the
      // footprint's tip at or behind it.
      const double undeformed_tip =
          -profile_.geometry.brush_length_mm * std::sin(theta * std::numbers::pi / 180.0);
      EXPECT_LE(vertices[0].v, undeformed_tip + 1e-12);
      EXPECT_GE(vertices[4].v, undeformed_tip);
      // Vertices climb from the tip to the bottom on both sides.
      for (int k = 0; k < 4; ++k) EXPECT_LT(vertices[k].v, vertices[k + 1].v);
      for (int k = 4; k < 7; ++k) EXPECT_GT(vertices[k].v, vertices[k + 1].v);
      for (int k = 1; k <= 3; ++k) EXPECT_LT(vertices[k].u, vertices[8 - k].u);
    }
  }
}

TEST_P(VirtualBrushTest, DropletShapeClockwiseWithSharpTipAndRoundFront) {
  const std::vector<Point2> outline = FootprintOutline(profile_, 10.0, 30.0);
  EXPECT_LT(SignedArea(outline), 0.0);  // clockwise seen from above (u right, v up)
  // Left side climbs, right side descends: each line across meets it twice.
  const std::size_t front = std::max_element(outline.begin(), outline.end(),
                                             [](const Point2& a, const Point2& b) {
                                               return a.v < b.v;
                                             }) - outline.begin();
  for (std::size_t i = 1; i <= front; ++i) EXPECT_GT(outline[i].v, outline[i - 1].v);
  for (std::size_t i = front + 1; i < outline.size(); ++i) {
    EXPECT_LT(outline[i].v, outline[i - 1].v);
  }
  EXPECT_LT(AngleAt(outline, 0), 100.0);    // a tip
  EXPECT_GT(AngleAt(outline, front), 170.0);  // round
  // Widest near the middle: the width at half length is most of the width.
  const FootprintVertices vertices = TrueVertices(profile_, 10.0, 30.0);
  EXPECT_GT(FootprintWidth(vertices), 0.85 * ExtentOf(outline).width());
  EXPECT_GT(FootprintWidth(vertices), std::abs(vertices[7].u - vertices[1].u));
}

TEST_P(VirtualBrushTest, CentreShiftsTowardTheTipWithInclination) {
  for (double d : {1.0, 5.0, 10.0, 15.0}) {
    double previous = 1e9;
    for (double theta = 5.0; theta <= 50.0; theta += 5.0) {
      const Point2 centre = FootprintCentre(TrueVertices(profile_, d, theta));
      EXPECT_LT(centre.v, previous) << d << " " << theta;
      previous = centre.v;
    }
  }
}

TEST_P(VirtualBrushTest, SmoothInPressureAndInclination) {
  // Second differences of every vertex coordinate shrink like h^2.
  for (double theta : {10.0, 40.0}) {
    for (double d : {2.0, 9.0}) {
      for (double h : {0.2, 0.1}) {
        const FootprintVertices a = TrueVertices(profile_, d - h, theta);
        const FootprintVertices b = TrueVertices(profile_, d, theta);
        const FootprintVertices c = TrueVertices(profile_, d + h, theta);
        const FootprintVertices ta = TrueVertices(profile_, d, theta - 10 * h);
        const FootprintVertices tc = TrueVertices(profile_, d, theta + 10 * h);
        for (int k = 0; k < 8; ++k) {
          EXPECT_LT(std::abs(a[k].u - 2 * b[k].u + c[k].u), 2.0 * h * h) << k;
          EXPECT_LT(std::abs(a[k].v - 2 * b[k].v + c[k].v), 2.0 * h * h) << k;
          EXPECT_LT(std::abs(ta[k].v - 2 * b[k].v + tc[k].v), 0.05 * 100 * h * h) << k;
        }
      }
    }
  }
}

// The paper's model (a bivariate cubic in d and θ per coordinate) fits the
// truth well but not exactly: the fit reports have a real model error.
TEST_P(VirtualBrushTest, NotAPolynomialButACubicFitsClosely) {
  std::vector<double> ds, thetas;
  for (double d = 1; d <= 15; d += 1) ds.push_back(d);
  for (double t = 5; t <= 50; t += 5) thetas.push_back(t);
  const int rows = static_cast<int>(ds.size() * thetas.size());
  Eigen::MatrixXd basis(rows, 16);
  Eigen::MatrixXd targets(rows, 16);
  int r = 0;
  for (double d : ds) {
    for (double t : thetas) {
      const double x = d / 15.0, y = t / 50.0;
      for (int i = 0; i <= 3; ++i) {
        for (int j = 0; j <= 3; ++j) basis(r, i * 4 + j) = std::pow(x, i) * std::pow(y, j);
      }
      const FootprintVertices v = TrueVertices(profile_, d, t);
      for (int k = 0; k < 8; ++k) {
        targets(r, 2 * k) = v[k].u;
        targets(r, 2 * k + 1) = v[k].v;
      }
      ++r;
    }
  }
  const Eigen::MatrixXd coefficients = basis.colPivHouseholderQr().solve(targets);
  const double rms = std::sqrt((basis * coefficients - targets).squaredNorm() / targets.size());
  EXPECT_GT(rms, 0.005);  // mm: a real model error...
  EXPECT_LT(rms, 0.5);    // ...but a model that works
}

TEST_P(VirtualBrushTest, BadInput) {
  EXPECT_TRUE(FootprintOutline(profile_, -0.1, 20.0).empty());
  EXPECT_THROW(TrueVertices(profile_, -0.1, 20.0), Error);
  EXPECT_THROW(FootprintOutline(profile_, 5.0, 90.0), Error);
  EXPECT_THROW(FootprintOutline(profile_, 5.0, -1.0), Error);
  EXPECT_THROW(FootprintOutline(profile_, NAN, 10.0), Error);
  EXPECT_THROW(FootprintOutline(profile_, 5.0, 10.0, 4), Error);
  EXPECT_EQ(FootprintOutline(profile_, 5.0, 10.0, 9).size(), 9u);
}

INSTANTIATE_TEST_SUITE_P(Shipped, VirtualBrushTest, ::testing::Values("fresh", "worn"));

TEST(VirtualBrushProfilesTest, FreshIsSymmetricWornIsNot) {
  const auto mirror_error = [](const BrushProfile& profile) {
    // Distance of the mirrored outline (u -> -u about the centre line
    // through tip and bottom) from the outline, at the three cross lines.
    const FootprintVertices v = TrueVertices(profile, 10.0, 30.0);
    const double centre = 0.5 * (v[0].u + v[4].u);
    double error = 0.0;
    for (int k = 1; k <= 3; ++k) {
      error = std::max(error, std::abs((v[8 - k].u - centre) - (centre - v[k].u)));
    }
    return error;
  };
  EXPECT_LT(mirror_error(ShippedBrushProfile("fresh")), 1e-9);
  EXPECT_GT(mirror_error(ShippedBrushProfile("worn")), 0.3);
  // The worn tip is bent off the line through the front.
  const FootprintVertices worn = TrueVertices(ShippedBrushProfile("worn"), 10.0, 30.0);
  EXPECT_GT(std::abs(worn[0].u - worn[4].u), 0.3);
}

// Point-in-polygon by the crossing rule.
bool Inside(const std::vector<Point2>& outline, const Point2& q) {
  bool inside = false;
  for (std::size_t i = 0, j = outline.size() - 1; i < outline.size(); j = i++) {
    const Point2& a = outline[i];
    const Point2& b = outline[j];
    if ((a.v > q.v) != (b.v > q.v) && q.u < a.u + (q.v - a.v) / (b.v - a.v) * (b.u - a.u)) {
      inside = !inside;
    }
  }
  return inside;
}

// A split tip: two prongs and a notch between them, as the geometry says;
// the left prong's tip is the footprint's tip; the rest of the outline is
// the droplet's.
TEST(VirtualBrushSplitTest, TwoProngsAndANotch) {
  const BrushProfile fresh = ShippedBrushProfile("fresh");
  BrushProfile split = fresh;
  split.geometry.split_depth = 0.2;
  split.geometry.split_gap = 0.3;
  const FootprintSize size = TrueFootprintSize(split, 10.0, 30.0);
  const std::vector<Point2> outline = FootprintOutline(split, 10.0, 30.0, 256);
  const std::vector<Point2> droplet = FootprintOutline(fresh, 10.0, 30.0, 256);
  ASSERT_EQ(outline.size(), 256u);
  EXPECT_EQ(SignedArea(outline) > 0.0, SignedArea(droplet) > 0.0) << "same orientation";
  // Point 0 is the unique most negative v, half the gap left of the centre.
  const double v_tip = droplet[0].v;
  EXPECT_DOUBLE_EQ(outline[0].v, v_tip);
  EXPECT_NEAR(outline[0].u, -0.15 * size.width_mm, 1e-12);
  for (std::size_t i = 1; i < outline.size(); ++i) EXPECT_GT(outline[i].v, v_tip) << i;
  // The notch: on the centre line, inside the droplet but outside the split
  // outline up to 0.2 of the length; the prongs beside it are inside.
  const double notch_v = v_tip + 0.1 * size.length_mm;
  EXPECT_TRUE(Inside(droplet, {0.0, notch_v}));
  EXPECT_FALSE(Inside(outline, {0.0, notch_v}));
  EXPECT_TRUE(Inside(outline, {0.0, v_tip + 0.25 * size.length_mm}));
  EXPECT_TRUE(Inside(outline, {-0.1 * size.width_mm, notch_v}));
  EXPECT_TRUE(Inside(outline, {0.1 * size.width_mm, notch_v + 0.02 * size.length_mm}));
  // Ahead of the notch the sides are the droplet's.
  const Extent e = ExtentOf(outline);
  EXPECT_NEAR(e.v_max, ExtentOf(droplet).v_max, 1e-12);
  EXPECT_NEAR(e.width(), ExtentOf(droplet).width(), 0.02 * size.width_mm);
  // The truth's construction still works and takes the left prong's tip.
  const FootprintVertices v = TrueVertices(split, 10.0, 30.0);
  EXPECT_NEAR(v[0].u, outline[0].u, 1e-12);
  EXPECT_NEAR(v[0].v, v_tip, 1e-12);
}

}  // namespace
}  // namespace brushlab
