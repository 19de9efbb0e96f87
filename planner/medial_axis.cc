#include "planner/medial_axis.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "datasets/error.h"

namespace brushlab {
namespace {

// The point at arc length s of a polyline with cumulative lengths `arc`.
Vec2 At(const Polyline2& line, const std::vector<double>& arc, double s) {
  if (s <= 0.0) return line.front();
  if (s >= arc.back()) return line.back();
  std::size_t i = 1;
  while (i + 1 < arc.size() && arc[i] < s) ++i;
  const double t = (s - arc[i - 1]) / std::max(arc[i] - arc[i - 1], 1e-12);
  return line[i - 1] + t * (line[i] - line[i - 1]);
}

}  // namespace

void MedialAxisOptions::Check() const {
  if (!(step_mm > 0.0) || !std::isfinite(step_mm)) {
    throw Error("--step-mm must be > 0, got " + std::to_string(step_mm));
  }
  if (!(tangent_window_mm >= 0.0) || !std::isfinite(tangent_window_mm)) {
    throw Error("the tangent window must be >= 0 mm, got " + std::to_string(tangent_window_mm));
  }
}

Vec2 MedialSample::chord_midpoint() const {
  const Vec2 left(-tangent.y(), tangent.x());
  return point + 0.5 * (left_mm - right_mm) * left;
}

double RayToPolygon(const Vec2& p, const Vec2& dir, const Polyline2& polygon) {
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % n];
    const Vec2 e = b - a;
    const double denom = dir.x() * e.y() - dir.y() * e.x();
    if (std::abs(denom) < 1e-14) continue;
    const Vec2 w = a - p;
    const double t = (w.x() * e.y() - w.y() * e.x()) / denom;
    const double s = (w.x() * dir.y() - w.y() * dir.x()) / denom;
    if (t > 1e-9 && s >= 0.0 && s <= 1.0 && t < best) best = t;
  }
  return best;
}

double RayToRegion(const Vec2& p, const Vec2& dir, const Polyline2& outline,
                   const std::vector<Polyline2>& holes) {
  double best = RayToPolygon(p, dir, outline);
  for (const Polyline2& hole : holes) best = std::min(best, RayToPolygon(p, dir, hole));
  return best;
}

std::vector<MedialSample> SampleMedialAxis(const Polyline2& median, const Polyline2& outline,
                                           const MedialAxisOptions& options,
                                           const std::vector<double>& widths,
                                           const std::vector<Polyline2>& holes) {
  options.Check();
  THROW_CHECK(median.size() >= 2);
  THROW_CHECK(widths.empty() || widths.size() == median.size());
  std::vector<double> arc(median.size(), 0.0);
  for (std::size_t i = 1; i < median.size(); ++i) {
    arc[i] = arc[i - 1] + (median[i] - median[i - 1]).norm();
  }
  const double length = arc.back();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / options.step_mm - 1e-9)));
  const double half = 0.5 * std::max(options.tangent_window_mm, 1e-3);
  std::vector<MedialSample> samples;
  samples.reserve(static_cast<std::size_t>(steps) + 1);
  for (int k = 0; k <= steps; ++k) {
    MedialSample s;
    s.arc_mm = length * k / steps;
    s.point = At(median, arc, s.arc_mm);
    Vec2 chord = At(median, arc, s.arc_mm + half) - At(median, arc, s.arc_mm - half);
    if (chord.norm() < 1e-9) chord = median.back() - median.front();
    if (chord.norm() < 1e-9) chord = Vec2::UnitX();
    s.tangent = chord.normalized();
    if (!widths.empty()) {
      std::size_t i = 1;
      while (i + 1 < arc.size() && arc[i] < s.arc_mm) ++i;
      const double t = std::clamp((s.arc_mm - arc[i - 1]) / std::max(arc[i] - arc[i - 1], 1e-12), 0.0, 1.0);
      s.left_mm = s.right_mm = 0.5 * ((1 - t) * widths[i - 1] + t * widths[i]);
      samples.push_back(s);
      continue;
    }
    const Vec2 left(-s.tangent.y(), s.tangent.x());
    const double l = RayToRegion(s.point, left, outline, holes);
    const double r = RayToRegion(s.point, -left, outline, holes);
    s.left_mm = std::isfinite(l) ? l : 0.0;
    s.right_mm = std::isfinite(r) ? r : 0.0;
    samples.push_back(s);
  }
  return samples;
}

}  // namespace brushlab
