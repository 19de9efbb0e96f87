#pragma once

// The 8-vertex footprint construction of the paper (section III.B), shared by
// the virtual robot's ground truth (acquisition/) and the extraction from
// photos (calibration/), so that both measure the same thing.
//
// Footprint frame (docs/design.md): (u, v) in mm, +v the direction of travel, +u
// to the right of travel seen from above. Vertices are numbered 1..8
// clockwise seen from above, starting at the tip (vertex 1, the most
// negative v): 2, 3, 4 climb the left side (u below the centre line) at 1/4,
// 1/2, 3/4 of the centre line's length, 5 is the bottom (most positive v),
// 8, 7, 6 are the right side at the same heights. Array index k holds vertex
// k+1.
//
//            5            +v (travel)
//        4       6         ^
//      3           7       |
//       2         8        +--> +u
//           1  (tip, trailing)

#include <array>
#include <optional>
#include <vector>

namespace brushlab {

struct Point2 {
  double u = 0.0;
  double v = 0.0;
};

using FootprintVertices = std::array<Point2, 8>;

// The construction from an outline (a closed polygon, either orientation):
// tip and bottom are the outline's extreme points along v; the centre line
// is the line parallel to v with the least horizontal distance to both
// (u = (u1 + u5) / 2, paper: "a vertical line with minimized horizontal
// distance"); the three lines across it at 1/4, 1/2, 3/4 of the way from
// tip to bottom meet the outline at 2-4 (left, the outermost crossing) and
// 8-6 (right). Returns nullopt for a degenerate outline (fewer than 3
// points, no extent along v, or a cross line that misses a side).
std::optional<FootprintVertices> ConstructVertices(const std::vector<Point2>& outline);

// The same construction with the tip and bottom given (an operator's
// correction): vertices 1 and 5 are `tip` and `bottom` as given; 2-4 and 6-8
// are recomputed from the outline.
std::optional<FootprintVertices> ConstructVertices(const std::vector<Point2>& outline,
                                                   const Point2& tip, const Point2& bottom);

// Width |u7 - u3| and centre (midpoint of vertices 3 and 7), docs/design.md.
double FootprintWidth(const FootprintVertices& vertices);
Point2 FootprintCentre(const FootprintVertices& vertices);

}  // namespace brushlab
