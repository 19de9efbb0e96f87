#include "datasets/footprint.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace brushlab {
namespace {

// The crossings of the horizontal line v = `v` with the closed polygon.
std::vector<double> CrossingsAt(const std::vector<Point2>& outline, double v) {
  std::vector<double> u;
  const std::size_t n = outline.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = outline[i];
    const Point2& b = outline[(i + 1) % n];
    // Half-open rule: each crossing is counted once, also at a vertex.
    if ((a.v <= v && b.v > v) || (b.v <= v && a.v > v)) {
      const double t = (v - a.v) / (b.v - a.v);
      u.push_back(a.u + t * (b.u - a.u));
    }
  }
  return u;
}

}  // namespace

std::optional<FootprintVertices> ConstructVertices(const std::vector<Point2>& outline,
                                                   const Point2& tip, const Point2& bottom) {
  if (outline.size() < 3 || !(bottom.v > tip.v)) return std::nullopt;
  const double centre_u = 0.5 * (tip.u + bottom.u);
  FootprintVertices vertices;
  vertices[0] = tip;
  vertices[4] = bottom;
  for (int k = 1; k <= 3; ++k) {
    const double v = tip.v + (bottom.v - tip.v) * k / 4.0;
    double left = std::numeric_limits<double>::infinity();
    double right = -std::numeric_limits<double>::infinity();
    for (double u : CrossingsAt(outline, v)) {
      if (u < centre_u) left = std::min(left, u);
      if (u > centre_u) right = std::max(right, u);
    }
    if (!std::isfinite(left) || !std::isfinite(right)) return std::nullopt;
    vertices[static_cast<std::size_t>(k)] = {left, v};
    vertices[static_cast<std::size_t>(8 - k)] = {right, v};
  }
  return vertices;
}

std::optional<FootprintVertices> ConstructVertices(const std::vector<Point2>& outline) {
  if (outline.size() < 3) return std::nullopt;
  // Extreme points along v; among equal v the one nearest the middle in u.
  const auto [lowest, highest] = std::minmax_element(
      outline.begin(), outline.end(), [](const Point2& a, const Point2& b) { return a.v < b.v; });
  double u_min = outline.front().u, u_max = outline.front().u;
  for (const Point2& p : outline) {
    u_min = std::min(u_min, p.u);
    u_max = std::max(u_max, p.u);
  }
  const double middle = 0.5 * (u_min + u_max);
  Point2 tip = *lowest, bottom = *highest;
  for (const Point2& p : outline) {
    if (p.v == tip.v && std::abs(p.u - middle) < std::abs(tip.u - middle)) tip = p;
    if (p.v == bottom.v && std::abs(p.u - middle) < std::abs(bottom.u - middle)) bottom = p;
  }
  return ConstructVertices(outline, tip, bottom);
}

double FootprintWidth(const FootprintVertices& vertices) {
  return std::abs(vertices[6].u - vertices[2].u);
}

Point2 FootprintCentre(const FootprintVertices& vertices) {
  return {0.5 * (vertices[2].u + vertices[6].u), 0.5 * (vertices[2].v + vertices[6].v)};
}

}  // namespace brushlab
