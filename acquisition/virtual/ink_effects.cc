#include "acquisition/virtual/ink_effects.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace brushlab {
namespace {

// Rows of the raster feathered at a time (bounds the memory of the blurred
// mask beside a large raster).
constexpr int kBandRows = 1024;

void Feather(const BrushInk& ink, double px_per_mm, cv::Mat* raster) {
  const double sigma_px = 0.5 * ink.halo_mm * px_per_mm;
  // The Gaussian's reach (its 3 sigma) in rows above and below a band.
  const int reach = static_cast<int>(std::ceil(3.0 * sigma_px)) + 1;
  // A straight edge's diffused mask is 1/2 just outside it: scaled so that
  // the paper there loses halo_darkening.
  const float gain = static_cast<float>(2.0 * ink.halo_darkening / 255.0);
  // The marks before any halo: 255 on ink.
  cv::Mat mask, diffused;
  cv::compare(*raster, 255, mask, cv::CMP_LT);
  for (int r0 = 0; r0 < raster->rows; r0 += kBandRows) {
    const int r1 = std::min(raster->rows, r0 + kBandRows);
    const int lo = std::max(0, r0 - reach), hi = std::min(raster->rows, r1 + reach);
    cv::GaussianBlur(mask.rowRange(lo, hi), diffused, cv::Size(0, 0), sigma_px, sigma_px,
                     cv::BORDER_CONSTANT);
    for (int r = r0; r < r1; ++r) {
      std::uint8_t* row = raster->ptr<std::uint8_t>(r);
      const std::uint8_t* d = diffused.ptr<std::uint8_t>(r - lo);
      for (int c = 0; c < raster->cols; ++c) {
        if (row[c] != 255 || d[c] == 0) continue;
        const float darkening = std::min(static_cast<float>(ink.halo_darkening), gain * d[c]);
        row[c] = static_cast<std::uint8_t>(std::lround(255.0f * (1.0f - darkening)));
      }
    }
  }
}

void Mottle(const BrushInk& ink, double px_per_mm, std::uint8_t body_level, std::uint64_t seed,
            cv::Mat* raster) {
  // Unit-variance smooth noise on a grid of half the patch size, read
  // bilinearly per pixel.
  const double cell_px = 0.5 * ink.mottle_scale_mm * px_per_mm;
  const int grid_rows = static_cast<int>(std::ceil(raster->rows / cell_px)) + 2;
  const int grid_cols = static_cast<int>(std::ceil(raster->cols / cell_px)) + 2;
  cv::RNG rng(seed * 0xD1B54A32D192ED03ULL + 0x8CB92BA72F3D8DD7ULL);
  cv::Mat noise(grid_rows, grid_cols, CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REFLECT);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noise, mean, stddev);
  noise = (noise - mean[0]) / std::max(stddev[0], 1e-12);
  const float body = body_level;
  const float mottle = static_cast<float>(ink.dwell_mottle);
  for (int r = 0; r < raster->rows; ++r) {
    std::uint8_t* row = raster->ptr<std::uint8_t>(r);
    const double gy = r / cell_px;
    const int y0 = static_cast<int>(gy);
    const float wy = static_cast<float>(gy - y0);
    const float* n0 = noise.ptr<float>(y0);
    const float* n1 = noise.ptr<float>(y0 + 1);
    for (int c = 0; c < raster->cols; ++c) {
      if (row[c] >= body_level) continue;
      const double gx = c / cell_px;
      const int x0 = static_cast<int>(gx);
      const float wx = static_cast<float>(gx - x0);
      const float n = (1 - wy) * ((1 - wx) * n0[x0] + wx * n0[x0 + 1]) +
                      wy * ((1 - wx) * n1[x0] + wx * n1[x0 + 1]);
      const float extra = (body - row[c]) * std::max(0.0f, 1.0f + mottle * n);
      row[c] = static_cast<std::uint8_t>(std::clamp(std::lround(body - extra), 0L, 255L));
    }
  }
}

}  // namespace

void ApplyInkEffects(const BrushInk& ink, double px_per_mm, std::uint8_t body_level,
                     std::uint64_t seed, cv::Mat* raster) {
  // Drying first: the halo is of the wet ink, whatever its final shade.
  if (ink.dwell_mottle > 0.0) Mottle(ink, px_per_mm, body_level, seed, raster);
  if (ink.halo_mm > 0.0 && ink.halo_darkening > 0.0) Feather(ink, px_per_mm, raster);
}

}  // namespace brushlab
