#include "planner/footprint_curve.h"

#include <map>
#include <mutex>

#include "datasets/error.h"

namespace brushlab {
namespace {

// The cardinal spline between p1 and p2 at t, as weights of p0..p3: Hermite
// with the tangents kCurveTangentScale (p2 - p0) / 2 and (p3 - p1) / 2.
std::array<double, 4> Cardinal(double t) {
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t;
  const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  const double c = 0.5 * kCurveTangentScale;
  return {-c * h10, h00 - c * h11, h01 + c * h10, c * h11};
}

std::vector<CurveWeights> MakeWeights(int n) {
  std::vector<CurveWeights> out;
  out.reserve(static_cast<std::size_t>(8 * n));
  for (int k = 0; k < 8; ++k) {
    // Segment from vertex k to k + 1 (0-based, cyclic). At the tip (index
    // 0) the spline has a corner: the missing neighbour beyond it is the
    // mirror of the vertex on the other side of the segment (2 p_tip - p),
    // so the tangent there is the chord.
    const int i1 = k, i2 = (k + 1) % 8;
    for (int j = 0; j < n; ++j) {
      CurveWeights w;
      if (j == 0) {
        w.weight[i1] = 1.0;
        out.push_back(w);
        continue;
      }
      const std::array<double, 4> c = Cardinal(static_cast<double>(j) / n);
      w.weight[i1] += c[1];
      w.weight[i2] += c[2];
      if (i1 == 0) {  // p0 = 2 p1 - p2
        w.weight[i1] += 2 * c[0];
        w.weight[i2] -= c[0];
      } else {
        w.weight[(k + 7) % 8] += c[0];
      }
      if (i2 == 0) {  // p3 = 2 p2 - p1
        w.weight[i2] += 2 * c[3];
        w.weight[i1] -= c[3];
      } else {
        w.weight[(k + 2) % 8] += c[3];
      }
      out.push_back(w);
    }
  }
  return out;
}

}  // namespace

const std::vector<CurveWeights>& FootprintCurveWeights(int points_per_segment) {
  if (points_per_segment < 1 || points_per_segment > 64) {
    throw Error("footprint curve: points per segment must be in [1, 64], got " +
                std::to_string(points_per_segment));
  }
  static std::mutex mutex;
  static std::map<int, std::vector<CurveWeights>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(points_per_segment);
  if (it == cache.end()) it = cache.emplace(points_per_segment, MakeWeights(points_per_segment)).first;
  return it->second;
}

std::vector<Vec2> FootprintCurve(const std::array<Vec2, 8>& vertices, int points_per_segment) {
  const std::vector<CurveWeights>& weights = FootprintCurveWeights(points_per_segment);
  std::vector<Vec2> out;
  out.reserve(weights.size());
  for (const CurveWeights& w : weights) {
    Vec2 p = Vec2::Zero();
    for (int k = 0; k < 8; ++k) p += w.weight[k] * vertices[k];
    out.push_back(p);
  }
  return out;
}

}  // namespace brushlab
