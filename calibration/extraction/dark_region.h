#pragma once

// The footprint's dark region (internal to the calibration library): the
// part of the body darker than the body's level by a fraction of the
// step, bounded by edges as strong as half the footprint's blurred step,
// that holds the centre line's dark run. The ink's slow unevenness can be
// as deep as the footprint's darkening, but it is smooth; the footprint's
// edge is a blurred step. So the region is bounded by edges, not by a
// level alone; where half the step's peak lies under the gradient's own
// noise and the noise's edges cut the region to pieces, by the edges that
// stand out of the noise. Also: the other regions on the stroke that look like a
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
  double gradient_noise = kNaN;  // the gradient's noise on the body's inside (sigma per component)
  double edge_threshold = kNaN;  // the gradient magnitude that counts as edge
};

// The noise of a gradient (gx, gy, CV_32F) over mask's pixels: the sigma
// of each component, from the magnitude's median (the magnitude of two
// independent Gaussian components is Rayleigh, median sigma sqrt(2 ln 2));
// the median ignores the edges on the mask, if they are under half of it.
// NaN on an empty mask.
double GradientNoise(const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask);

// The dark region and the other footprint-like ones. Missing if there is
// no dark region at the stroke's end or it is too small.
FootprintRegion FindDarkRegion(const Patch& patch, const StrokeBody& body, const Blur& blur, const Levels& levels,
                               const ExtractionOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
