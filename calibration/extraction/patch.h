#pragma once

// Patch sampling, the extraction's first stage (internal to the
// calibration library): the photo resampled on the footprint-frame grid of
// the planned stroke, its lighting divided out, smoothed, and the
// smoothed reflectance's gradients.

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

#include "calibration/extraction/flags.h"
#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "datasets/session.h"

namespace brushlab::extraction {

// The resampled patch: column c is u = u0 + c / s, row r is v = v0 + r / s
// (plan frame: origin at the planned dwell point, mm; rows go up in v).
struct Patch {
  cv::Mat r;       // reflectance, CV_32F (paper ~ 1)
  cv::Mat smooth;  // r smoothed by smoothing_px (for the segmentation, not the edges)
  cv::Mat gx, gy;  // 3x3 Sobel of `smooth` along columns, rows (CV_32F)
  double s = 16;   // px/mm
  double u0 = 0;   // u of column 0
  double v0 = 0;   // v of row 0
  double smoothing_px = 0;  // sigma of `smooth`'s Gaussian, px
  double U(double col) const { return u0 + col / s; }
  double V(double row) const { return v0 + row / s; }
  double Col(double u) const { return (u - u0) * s; }
  double Row(double v) const { return (v - v0) * s; }
  // The photo's blur seen in the patch: a blur isotropic in the photo is,
  // in patch pixels, sigma^2 n^T m n along a unit normal n (m = J^-1 J^-T,
  // J = d photo / d patch at the patch's centre).
  double m00 = 1, m01 = 0, m11 = 1;
  double BlurScale(double nx, double ny) const {
    return std::sqrt(std::max(1e-12, m00 * nx * nx + 2 * m01 * nx * ny + m11 * ny * ny));
  }
};

// Resamples the photo on the footprint-frame grid of the planned stroke,
// [u_min, u_max] x [v_min, v_max] mm at s px/mm, and divides the lighting
// out: a plane fitted robustly to the paper pixels (the brightest). Sets
// r, s, u0, v0 and the blur's scale; false if the photo does not cover
// the patch.
bool MakePatch(const cv::Mat& image, const SheetHomography& h, const PlannedStroke& stroke, double u_min,
               double u_max, double v_min, double v_max, double s, const PatchOptions& options, Patch* patch);

// Smooths the reflectance (options.smoothing_mm) and takes its gradients.
void SmoothPatch(const ExtractionOptions& options, Patch* patch);

// The stage: the patch around the stroke and its reference line
// (options.side_margin_mm, end_margin_mm, patch.*), made and smoothed.
// Missing if the photo does not cover it.
Patch SamplePatch(const cv::Mat& image, const SheetHomography& h, const PlannedStroke& stroke,
                  double reference_offset_mm, double reference_length_mm, const ExtractionOptions& options,
                  FlagCollector* flags);

// m (CV_32F) at (x = column, y = row), bilinear; NaN outside. Inline:
// the outline's profiles and the back's rays read millions of samples.
inline float Bilinear(const cv::Mat& m, double x, double y) {
  // Outside (or NaN) where floor(x) < 0 or floor(x) + 1 >= cols, that is
  // unless 0 <= x < cols - 1; inside, floor is the truncation (no library
  // call).
  if (!(x >= 0 && y >= 0 && x < m.cols - 1 && y < m.rows - 1)) return std::nanf("");
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
                            fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

// Sub-pixel crossing of `level` along a sampled profile between samples a
// and b, as a fraction of the way from a to b.
inline double Cross(double a, double b, double level) { return (level - a) / (b - a); }

}  // namespace brushlab::extraction
