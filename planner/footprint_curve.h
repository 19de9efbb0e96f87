#pragma once

// The footprint between its 8 vertices. The model (paper section III.A)
// gives the vertices only; a brush paints the smooth outline through them,
// which bulges beyond the polygon's chords: the virtual robot's fresh
// droplet covers about 12 % more than the polygon of its own true vertices,
// and is widest between the vertices at 1/2 and 3/4 of its length, where
// the body's edge is swept. The curve here is the cardinal spline through
// the vertices, closed, with a corner at the tip (vertex 1: the contact
// narrows to a point there, its sides straight into it): each point a fixed
// linear combination of four vertices, so that it moves with them as they
// do with (d, θ).

#include <array>
#include <vector>

#include "planner/character.h"

namespace brushlab {

// The spline's tangents as a share of Catmull-Rom's (1 = Catmull-Rom, 0 =
// the polygon). Catmull-Rom overshoots a droplet's flank by 4 % of its
// width (and so every swept body's edge); at half its tangents the curve's
// widest point lies within 0.3 % of the droplet's (paper's shape: a sharp
// tip, the widest at 2/3 of the length), its area 93 % of the droplet's
// against the polygon's 89 %.
inline constexpr double kCurveTangentScale = 0.5;

// Between two consecutive vertices this many points: the vertex itself,
// then the curve at 1/n, ..., (n-1)/n of the segment.
inline constexpr int kDefaultCurvePointsPerSegment = 4;

// One curve point as weights of the vertices (index 0..7 = vertices 1..8).
struct CurveWeights {
  std::array<double, 8> weight{};
};

// The weights of the curve points, in order round the footprint starting at
// vertex 1: 8 * points_per_segment of them (>= 1; 1 = the vertices alone).
const std::vector<CurveWeights>& FootprintCurveWeights(int points_per_segment);

// The curve's points (in the vertices' frame and order).
std::vector<Vec2> FootprintCurve(const std::array<Vec2, 8>& vertices,
                                 int points_per_segment = kDefaultCurvePointsPerSegment);

}  // namespace brushlab
