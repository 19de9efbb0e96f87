#pragma once

// A square marker's corners as the intersections of straight lines fitted to
// its four sides' sub-pixel edge points. cv::cornerSubPix, which looks at a
// few pixels around each corner, puts a blurred convex corner inside the
// square (0.2-0.3 px on the default photos: every marker looks shrunk, which
// no homography explains); a side's edge at the middle level between the
// black border and the white quiet zone is unbiased under a symmetric blur,
// and a line through a hundred such points is precise.
//
// Through a lens the sides are slightly curved: the edge points are
// undistorted by the lens first, the lines fitted and intersected in
// undistorted pixels, and the corners distorted back.

#include <array>
#include <vector>

#include "calibration/camera_model.h"
#include "datasets/session.h"

namespace brushlab {

struct MarkerEdgeOptions {
  // The part of each side sampled, centred (its ends, near the corners, are
  // rounded by the blur).
  double side_fraction = 0.7;
  // Edge points per side.
  int points_per_side = 40;
  // Half length of the profile across the edge, px; its end parts (a third
  // each) give the black and white levels.
  double profile_half_length_px = 6.0;
  // Least difference of the white and black levels for an edge point, 8-bit
  // levels.
  double min_contrast = 20.0;
  // Least edge points on a side for its line.
  int min_points_per_side = 10;
  // Shortest side for its line, px: a marker only a few profiles long keeps
  // cornerSubPix's corners (on 900 x 600 photos the lines did worse).
  double min_side_px = 60.0;

  void Check() const;
};

using PixelPoint = std::array<double, 2>;

// The edge points of the four sides of a marker whose corners are near
// `corners` (any order around the square): side k runs from corner k to
// corner k + 1.
struct MarkerEdges {
  std::array<std::vector<PixelPoint>, 4> sides;
};

// Edge points along the normals of the quad's sides, photo px.
MarkerEdges FindMarkerEdges(const Image8& gray, const std::array<PixelPoint, 4>& corners,
                            const MarkerEdgeOptions& options = {});

// The corners (corner k between side k - 1 and side k), photo px: lines
// fitted to the edge points undistorted by `lens` (none: as they are), their
// intersections distorted back. False when a side has too few points.
bool CornersFromEdges(const MarkerEdges& edges, const CameraModel& lens,
                      std::array<PixelPoint, 4>* corners, const MarkerEdgeOptions& options = {});

}  // namespace brushlab
