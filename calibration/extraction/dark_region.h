#pragma once

// The footprint's dark region (internal to the calibration library): the
// part of the body darker than the body's level by a fraction of the
// step, bounded by edges as strong as half the footprint's blurred step,
// that holds the centre line's dark run. The ink's slow unevenness can be
// as deep as the footprint's darkening, but it is smooth; the footprint's
// edge is a blurred step. So the region is bounded by edges, not by a
// level alone. Also: the other regions on the stroke that look like a
// footprint (a stroke drawn twice?), judged at the end against the final
// outline.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

struct OtherFootprint {
  cv::Mat mask;     // CV_8U
  std::string why;  // the flag's reason, should it overlap little of the footprint
};

struct FootprintRegion {
  cv::Mat edge;    // CV_8U, the strong edges (dilated) that bound the region
  cv::Mat region;  // CV_8U, the footprint's region on the body
  std::vector<OtherFootprint> others;
  double v_tip_rays = kNaN;  // the back's furthest point along the rays (BackAlongRays), frame mm
};

// The dark region and the other footprint-like ones. Missing if there is
// no dark region at the stroke's end or it is too small.
FootprintRegion FindDarkRegion(const Patch& patch, const StrokeBody& body, const Blur& blur, const Levels& levels,
                               const ExtractionOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
