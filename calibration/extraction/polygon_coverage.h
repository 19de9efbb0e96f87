#pragma once

// The exact area of a polygon inside each pixel of a grid (anti-aliased
// coverage), by the signed-area accumulation of font rasterisers (R. Levien's
// font-rs): each edge adds, to the cells it crosses, the area between it and
// the cell's right side, with the edge's winding sign; a running sum along
// each row then gives the covered area. Exact for straight edges, linear in
// the number of edge crossings plus cells.
//
// Grid convention (OpenCV's): cell (c, r) has its centre at (c, r) and covers
// [c - 0.5, c + 0.5) x [r - 0.5, r + 0.5).

#include <vector>

#include <opencv2/core.hpp>

namespace brushlab {

// Adds the coverage of the closed polygon `points` (either orientation,
// non-self-intersecting) to `coverage` (CV_32F), clamped to [0, 1]. Parts of
// the polygon outside the grid are cut off at its left, top and bottom; a
// polygon reaching beyond the right side covers the cells up to it.
void AddPolygonCoverage(const std::vector<cv::Point2d>& points, cv::Mat* coverage);

}  // namespace brushlab
