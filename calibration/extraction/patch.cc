#include "calibration/extraction/patch.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "calibration/extraction/common.h"
#include "calibration/lens_resampling.h"
#include "datasets/statistics.h"

namespace brushlab::extraction {
namespace {

// The photo region read around the patch's corners, photo px: the
// bilinear resampling's neighbours and rounding.
constexpr int kPhotoMarginPx = 2;
// Fewest photo pixels across a patch that can hold a stroke.
constexpr int kMinPhotoRegionPx = 8;
// The lighting plane is fitted to every kLightingStride-th pixel along
// rows and columns (speed: the plane is smooth), from at least
// kMinLightingSamples of them.
constexpr int kLightingStride = 3;
constexpr std::size_t kMinLightingSamples = 100;
// Below this brightness the lighting is not divided out (a patch pixel
// off the photo or in shadow): reflectance 1.
constexpr double kMinBackground = 1.0;
// The least smoothing, px: below half a pixel the Gaussian is a delta.
constexpr double kMinSmoothingPx = 0.5;

}  // namespace

bool MakePatch(const cv::Mat& image, const SheetHomography& h, const PlannedStroke& stroke, double u_min,
               double u_max, double v_min, double v_max, double s, const PatchOptions& options, Patch* patch) {
  const double phi = stroke.direction_deg * std::numbers::pi / 180.0;
  const double tx = std::cos(phi), ty = std::sin(phi);  // +v
  const double rx = std::sin(phi), ry = -std::cos(phi);  // +u
  const int cols = static_cast<int>(std::ceil((u_max - u_min) * s)) + 1;
  const int rows = static_cast<int>(std::ceil((v_max - v_min) * s)) + 1;
  // patch (col, row) -> sheet mm
  const cv::Matx33d sheet_from_patch(rx / s, tx / s, stroke.x_mm + u_min * rx + v_min * tx,
                                     ry / s, ty / s, stroke.y_mm + u_min * ry + v_min * ty, 0, 0, 1);
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = h.image_from_sheet[static_cast<std::size_t>(i)];
  const cv::Matx33d image_from_patch = image_from_sheet * sheet_from_patch;
  // The photo region the patch covers, converted to float alone.
  double x_lo = 1e18, x_hi = -1e18, y_lo = 1e18, y_hi = -1e18;
  for (double c : {0.0, cols - 1.0}) {
    for (double r : {0.0, rows - 1.0}) {
      const cv::Vec3d p = image_from_patch * cv::Vec3d(c, r, 1);
      x_lo = std::min(x_lo, p[0] / p[2]);
      x_hi = std::max(x_hi, p[0] / p[2]);
      y_lo = std::min(y_lo, p[1] / p[2]);
      y_hi = std::max(y_hi, p[1] / p[2]);
    }
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(x_lo)) - kPhotoMarginPx);
  const int y0 = std::max(0, static_cast<int>(std::floor(y_lo)) - kPhotoMarginPx);
  const int x1 = std::min(image.cols, static_cast<int>(std::ceil(x_hi)) + kPhotoMarginPx + 1);
  const int y1 = std::min(image.rows, static_cast<int>(std::ceil(y_hi)) + kPhotoMarginPx + 1);
  if (x1 - x0 < kMinPhotoRegionPx || y1 - y0 < kMinPhotoRegionPx) return false;
  // The lens path reads the photo itself: no float copy for it.
  cv::Mat roi;
  if (!h.camera.HasDistortion()) image(cv::Rect(x0, y0, x1 - x0, y1 - y0)).convertTo(roi, CV_32F);
  // Through the homography's lens where it has one (the photo is read as it
  // is, one interpolation); without, the warpPerspective of `roi`.
  cv::Mat raw;
  ResamplePatch(image, roi, x0, y0, image_from_patch, h.camera, cv::Size(cols, rows), &raw);
  // Lighting: plane through the paper pixels (the brightest), refitted to
  // those near the last plane.
  std::vector<float> sample;
  for (int r = 0; r < rows; r += kLightingStride) {
    for (int c = 0; c < cols; c += kLightingStride) {
      const float x = raw.at<float>(r, c);
      if (std::isfinite(x)) sample.push_back(x);
    }
  }
  if (sample.size() < kMinLightingSamples) return false;
  const double paper_start = PercentOrderStatisticInPlace(sample, options.lighting_start_percent);
  cv::Vec3d plane(paper_start, 0, 0);
  const double inlier_lo = 1.0 - options.lighting_inlier_band, inlier_hi = 1.0 + options.lighting_inlier_band;
  for (int pass = 0; pass < options.lighting_passes; ++pass) {
    // The normal equations a = sum f f^T, b = sum f x of f = (1, c, r),
    // summed element by element (Matx expressions per sample cost more
    // than the sums): the same products, added in the same order.
    double s1 = 0, sc = 0, sr = 0, scc = 0, scr = 0, srr = 0, sx = 0, scx = 0, srx = 0;
    for (int r = 0; r < rows; r += kLightingStride) {
      for (int c = 0; c < cols; c += kLightingStride) {
        const float x = raw.at<float>(r, c);
        if (!std::isfinite(x)) continue;
        const double expected = plane[0] + plane[1] * c + plane[2] * r;
        if (x < inlier_lo * expected || x > inlier_hi * expected) continue;
        const double fc = c, fr = r, fx = x;
        s1 += 1.0;
        sc += fc;
        sr += fr;
        scc += fc * fc;
        scr += fc * fr;
        srr += fr * fr;
        sx += fx;
        scx += fc * fx;
        srx += fr * fx;
      }
    }
    const cv::Matx33d a(s1, sc, sr, sc, scc, scr, sr, scr, srr);
    const cv::Vec3d b(sx, scx, srx);
    if (cv::determinant(a) == 0) return false;
    plane = a.solve(b, cv::DECOMP_CHOLESKY);
  }
  patch->r.create(rows, cols, CV_32F);
  // The plane's part along a row once: plane[0] + plane[1] c + plane[2] r
  // is (plane[0] + plane[1] c) + plane[2] r, the same sum.
  std::vector<double> along_row(static_cast<std::size_t>(cols));
  for (int c = 0; c < cols; ++c) along_row[static_cast<std::size_t>(c)] = plane[0] + plane[1] * c;
  for (int r = 0; r < rows; ++r) {
    float* out = patch->r.ptr<float>(r);
    const float* in = raw.ptr<float>(r);
    const double across = plane[2] * r;
    int c = 0;
#if defined(__SSE2__)
    // Two pixels at a time (the division is most of the loop's time): per
    // lane the same double sum, division and rounding to float.
    const __m128d across2 = _mm_set1_pd(across), least = _mm_set1_pd(kMinBackground);
    const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd();
    for (; c + 2 <= cols; c += 2) {
      const __m128d x = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(in + c))));
      const __m128d bg = _mm_add_pd(_mm_loadu_pd(&along_row[static_cast<std::size_t>(c)]), across2);
      // x - x is 0 exactly where x is finite.
      const __m128d ok = _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(x, x), zero), _mm_cmpgt_pd(bg, least));
      const __m128d q = _mm_div_pd(x, bg);
      const __m128d v = _mm_or_pd(_mm_and_pd(ok, q), _mm_andnot_pd(ok, one));
      _mm_storel_pi(reinterpret_cast<__m64*>(out + c), _mm_cvtpd_ps(v));
    }
#endif
    for (; c < cols; ++c) {
      const double bg = along_row[static_cast<std::size_t>(c)] + across;
      out[c] = std::isfinite(in[c]) && bg > kMinBackground ? static_cast<float>(in[c] / bg) : 1.0f;
    }
  }
  {
    const double c = 0.5 * (cols - 1), r = 0.5 * (rows - 1);
    const auto map = [&](double x, double y, double* px, double* py) {
      const cv::Vec3d q = image_from_patch * cv::Vec3d(x, y, 1);
      *px = q[0] / q[2];
      *py = q[1] / q[2];
    };
    double x0, y0, x1, y1, x2, y2;
    map(c, r, &x0, &y0);
    map(c + 1, r, &x1, &y1);
    map(c, r + 1, &x2, &y2);
    const cv::Matx22d jac(x1 - x0, x2 - x0, y1 - y0, y2 - y0);
    const cv::Matx22d inv = jac.inv();
    const cv::Matx22d m = inv * inv.t();
    patch->m00 = m(0, 0);
    patch->m01 = m(0, 1);
    patch->m11 = m(1, 1);
  }
  patch->s = s;
  patch->u0 = u_min;
  patch->v0 = v_min;
  return true;
}

void SmoothPatch(const ExtractionOptions& options, Patch* patch) {
  patch->smoothing_px = std::max(kMinSmoothingPx, options.smoothing_mm * patch->s);
  cv::GaussianBlur(patch->r, patch->smooth, cv::Size(0, 0), patch->smoothing_px);
  // The 3x3 Sobel (gain 8 on a unit slope: dark_region.cc's edge strength).
  cv::Sobel(patch->smooth, patch->gy, CV_32F, 0, 1, 3);
  cv::Sobel(patch->smooth, patch->gx, CV_32F, 1, 0, 3);
}

Patch SamplePatch(const cv::Mat& image, const SheetHomography& h, const PlannedStroke& stroke,
                  double reference_offset_mm, double reference_length_mm, const ExtractionOptions& options,
                  FlagCollector* flags) {
  const double u_min = -options.side_margin_mm;
  const double u_max = reference_offset_mm + reference_length_mm + options.patch.reference_margin_mm;
  const double v_min = -stroke.length_mm - options.patch.start_margin_mm;
  const double v_max = options.end_margin_mm;
  Patch p;
  if (!MakePatch(image, h, stroke, u_min, u_max, v_min, v_max, options.patch_px_per_mm, options.patch, &p)) {
    flags->Missing(0, "the photo does not cover the stroke");
    return p;
  }
  SmoothPatch(options, &p);
  return p;
}

}  // namespace brushlab::extraction
