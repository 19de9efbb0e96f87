#pragma once

// The stroke body (internal to the calibration library): the stroke's ink
// in the patch, cut where another stroke's ink runs on from its front; the
// body's straight sides and centre line over its full-pressure part; the
// blur measured on its paper edges.

#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/patch.h"
#include "calibration/footprint_extraction.h"
#include "datasets/session.h"

namespace brushlab::extraction {

struct StrokeBody {
  cv::Mat ink;            // CV_8U, 255 where the patch is ink (Otsu on the smoothed reflectance)
  cv::Mat body;           // CV_8U, 255 on the stroke's own ink component
  cv::Mat body_distance;  // CV_32F, distance of each body pixel from the body's edge, px
};

// Segments the stroke: Otsu over the patch, the ink component with most
// pixels on the planned stroke's corridor (behind any footprint); ink
// running on from the footprint's front for more than the front's width
// (the front narrows to its end within it once under half of it) is
// another stroke's, cut at the neck. Flags touches_other_ink for that and
// for ink running out of the patch sideways. Missing without ink on the
// corridor.
StrokeBody SegmentStroke(const Patch& patch, const PlannedStroke& stroke, const BodyOptions& options,
                         FlagCollector* flags);

// A body side, col = at0 + slope * row (patch px).
struct SideLine {
  double at0 = 0, slope = 0;
};
struct SideEdge {
  int row = 0;
  double left = 0, right = 0;  // sub-pixel columns of the paper edges
};
struct BodySides {
  std::vector<SideEdge> edges;  // rows of the full-pressure part whose two edges were found
  double full_width_px = 0;     // the body's width there (median)
  double full_width_mm = 0;     // the same, mm
  double u_path_mm = 0;         // its centre line's u, plan frame (the path the robot took)
  SideLine left, right;         // straight sides fitted to the rows of full width
};

// Sub-pixel left/right paper edges (half-way crossings between the levels
// inside and outside each edge) of the ink run through column `c_hint` on
// `row`; false if none.
bool RowEdges(const Patch& p, int row, int c_hint, double paper, const BodyOptions& options, double* left,
              double* right);

// The body's sides on every few rows from options.sides_start_fraction of
// the stroke to options.sides_end_mm behind the dwell point, the centre
// line's u and the straight sides. Missing if too few rows have both
// edges or the sides cannot be fitted.
BodySides FindBodySides(const Patch& patch, const StrokeBody& body, const PlannedStroke& stroke,
                        const BodyOptions& options, FlagCollector* flags);

// The photo's blur as seen in the patch, px (Gaussian sigma).
struct Blur {
  double photo_px = kNaN;  // isotropic in the photo, photo px
  double u_px = kNaN;      // in patch px along u (columns)
  double v_px = kNaN;      // along v (rows)
  double max_px = kNaN;    // the larger
  // Along a unit normal (nx, ny) of the patch, patch px.
  double Along(const Patch& p, double nx, double ny) const { return photo_px * p.BlurScale(nx, ny); }
};

// Gaussian-blurred steps fitted to the body's paper edges (the sweep's
// sides are clean single steps), the median sigma. Missing if too few fit.
Blur MeasureBlur(const Patch& patch, const BodySides& sides, const BodyOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
