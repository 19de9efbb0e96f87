#pragma once

// Resampling a photo through a lens model: a grid of sample points defined
// in undistorted pixels (a homography from the grid) read from the photo as
// it is, so that a lens costs no second interpolation. Undistorting the whole
// photo once instead blurs it once more, and costs a 24 MP remap: on the
// `lens` benchmark scenario (24 MP, 3 sheets) the vertex error was median
// 0.031 mm, p95 0.123 mm that way against 0.029 mm, 0.113 mm sampled
// through the lens here.
//
// The sample points go through the lens exactly at nodes every
// kLensNodeStep grid pixels and bilinearly between them: the lens's
// displacement is smooth, its second derivative times the step's square / 8
// is under 1e-3 px for distortions up to several per cent at the corners.

#include <opencv2/core.hpp>

#include "calibration/camera_model.h"

namespace brushlab {

inline constexpr int kLensNodeStep = 8;

// `patch` (size, CV_32F) pixel (c, r) = the photo at
// lens.Distort(image_from_patch * (c, r, 1)), bilinear; NaN where that falls
// outside the photo. `photo` is the whole 8-bit grey photo; `roi` is its
// region from (x0, y0) converted to float: without distortion the patch is
// cv::warpPerspective of `roi` (as it always was); with distortion `photo` is
// read around the distorted points instead.
void ResamplePatch(const cv::Mat& photo, const cv::Mat& roi, int x0, int y0,
                   const cv::Matx33d& image_from_patch, const CameraModel& lens, cv::Size size,
                   cv::Mat* patch);

}  // namespace brushlab
