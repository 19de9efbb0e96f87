#pragma once

// The footprint's back along rays (internal to the calibration library).
// The footprint ends the stroke: ahead of its widest part (where the body,
// walking back from its front, first reaches its full width) it is the
// body. Behind, its back is found along rays from the widest part's
// centre, fanning backwards from one side to the other: on each ray the
// step from dark to lighter body (not to the paper: that is the body's
// side), chosen jointly over the rays by dynamic programming so that the
// back is one smooth curve. Edges, not levels: where the footprint barely
// stands out of the body the ink's slow unevenness is as deep as the
// footprint's darkening, and the dark region then stops short or leaks.

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

struct BackRays {
  int r_wide = -1;           // the widest part's row (-1: the body never reaches its full width)
  cv::Mat back;              // CV_8U, the region ahead of the back; empty if no back stands out of the noise
  double v_tip_mm = kNaN;    // the back's furthest point, frame mm; NaN if none
};

BackRays FindBackAlongRays(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                           const Levels& levels, const DwellPosition& dwell, const RayOptions& options);

// The region joined with what the rays found ahead of the back (the dark
// region reaches the sides where the rays stop short of the body's edges).
void JoinBack(const BackRays& rays, const StrokeBody& body, FootprintRegion* region);

}  // namespace brushlab::extraction
