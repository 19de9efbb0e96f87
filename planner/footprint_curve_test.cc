#include "planner/footprint_curve.h"

#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

double Area(const std::vector<Vec2>& p) {
  double a = 0;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    a += p[j].x() * p[i].y() - p[i].x() * p[j].y();
  }
  return std::abs(a) / 2;
}

// Distance from p to the closed polygon's boundary.
double BoundaryDistance(const Vec2& p, const std::vector<Vec2>& ring) {
  double best = 1e300;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2 e = ring[i] - ring[j];
    const double t = std::clamp((p - ring[j]).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
    best = std::min(best, (ring[j] + t * e - p).norm());
  }
  return best;
}

std::vector<Vec2> ToVec(const std::vector<Point2>& points) {
  std::vector<Vec2> out;
  for (const Point2& p : points) out.emplace_back(p.u, p.v);
  return out;
}

// The curve passes through the vertices, closes, and with one point per
// segment is the polygon.
TEST(FootprintCurve, PassesThroughTheVertices) {
  std::array<Vec2, 8> v;
  for (int k = 0; k < 8; ++k) v[k] = Vec2(std::cos(0.7 * k), 2 * std::sin(0.7 * k) + 0.1 * k);
  const std::vector<Vec2> curve = FootprintCurve(v, 5);
  ASSERT_EQ(curve.size(), 40u);
  for (int k = 0; k < 8; ++k) EXPECT_NEAR((curve[5 * k] - v[k]).norm(), 0.0, 1e-12) << k;
  const std::vector<Vec2> polygon = FootprintCurve(v, 1);
  for (int k = 0; k < 8; ++k) EXPECT_NEAR((polygon[k] - v[k]).norm(), 0.0, 1e-12) << k;
  EXPECT_THROW(FootprintCurveWeights(0), Error);
}

// Against the virtual robot's true outlines: the curve through the true 8
// vertices is as wide as the brush (the swept body's edge) where the
// polygon falls short, covers more of its area, and no true outline point
// lies far from it.
TEST(FootprintCurve, FollowsTheTrueOutline) {
  for (const std::string name : {"fresh", "worn"}) {
    const BrushProfile brush = LoadBrushProfile(name);
    for (double theta : {5.0, 20.0, 40.0}) {
      for (double d : {1.0, 3.0, 8.0}) {
        const FootprintVertices tv = TrueVertices(brush, d, theta);
        std::array<Vec2, 8> v;
        for (int k = 0; k < 8; ++k) v[k] = Vec2(tv[k].u, tv[k].v);
        const std::vector<Vec2> truth = ToVec(FootprintOutline(brush, d, theta, 256));
        const std::vector<Vec2> curve = FootprintCurve(v, 8);
        const std::vector<Vec2> polygon = FootprintCurve(v, 1);
        double curve_worst = 0, polygon_worst = 0;
        for (const Vec2& p : truth) {
          curve_worst = std::max(curve_worst, BoundaryDistance(p, curve));
          polygon_worst = std::max(polygon_worst, BoundaryDistance(p, polygon));
        }
        const std::string at = name + " theta " + std::to_string(theta) + " d " + std::to_string(d);
        const auto widest = [](const std::vector<Vec2>& ring) {
          double lo = 1e300, hi = -1e300;
          for (const Vec2& p : ring) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
          return hi - lo;
        };
        EXPECT_NEAR(widest(curve), widest(truth), 0.01 * widest(truth)) << at;
        EXPECT_LT(widest(polygon), widest(truth) - 0.015 * widest(truth)) << at;
        EXPECT_GT(Area(curve), Area(polygon) + 0.03 * Area(truth)) << at;
        EXPECT_LT(Area(curve), Area(truth)) << at;
        EXPECT_LT(curve_worst, 0.8 * polygon_worst) << at;
      }
    }
  }
}

}  // namespace
}  // namespace brushlab
