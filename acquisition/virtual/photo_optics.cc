#include "acquisition/virtual/photo_optics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace brushlab {
namespace {

// Sub-samples per kernel pixel and axis where a kernel is built.
constexpr int kFine = 8;
constexpr int kRasterFine = 4;

// A box of one pixel convolved with a Gaussian, along one axis, at offset x
// (px): the part of the Gaussian's mass over [x - 1/2, x + 1/2].
double BoxGauss(double x, double sigma) {
  if (sigma <= 1e-6) return std::abs(x) <= 0.5 ? 1.0 : 0.0;
  const double k = 1.0 / (sigma * std::numbers::sqrt2);
  return 0.5 * (std::erf((x + 0.5) * k) - std::erf((x - 0.5) * k));
}

}  // namespace

cv::Mat PsfKernel(double sigma_px, double defocus_radius_px, double motion_length_px,
                  double motion_deg) {
  const int radius = static_cast<int>(
      std::ceil(defocus_radius_px + 0.5 * motion_length_px + 3.0 * sigma_px + 1.0));
  const int size = 2 * radius + 1;
  const int fine_size = size * kFine;
  const double centre = 0.5 * (fine_size - 1);
  // The disc on a fine grid (a point where there is no defocus).
  cv::Mat fine(fine_size, fine_size, CV_32F, cv::Scalar(0));
  const double r_fine = defocus_radius_px * kFine;
  if (r_fine < 0.5) {
    fine.at<float>(fine_size / 2, fine_size / 2) = 1.0f;
  } else {
    for (int r = 0; r < fine_size; ++r) {
      for (int c = 0; c < fine_size; ++c) {
        if (std::hypot(r - centre, c - centre) <= r_fine) fine.at<float>(r, c) = 1.0f;
      }
    }
  }
  // The smear: the disc's mean along a centred segment.
  if (motion_length_px > 0.0) {
    const double length = motion_length_px * kFine;
    const int steps = std::max(2, static_cast<int>(std::ceil(4.0 * length)));
    const double dx = std::cos(motion_deg * std::numbers::pi / 180.0);
    const double dy = -std::sin(motion_deg * std::numbers::pi / 180.0);
    cv::Mat smeared(fine.size(), CV_32F, cv::Scalar(0)), shifted;
    for (int i = 0; i <= steps; ++i) {
      const double t = length * (static_cast<double>(i) / steps - 0.5);
      const cv::Matx23d shift(1, 0, t * dx, 0, 1, t * dy);
      cv::warpAffine(fine, shifted, shift, fine.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      smeared += shifted;
    }
    fine = smeared;
  }
  if (sigma_px > 0.0) {
    cv::GaussianBlur(fine, fine, cv::Size(0, 0), sigma_px * kFine, sigma_px * kFine,
                     cv::BORDER_CONSTANT);
  }
  // Integrated over each photo pixel.
  cv::Mat kernel;
  cv::resize(fine, kernel, cv::Size(size, size), 0, 0, cv::INTER_AREA);
  kernel /= cv::sum(kernel)[0];
  return kernel;
}

void AverageOverPhotoPixels(const std::array<double, 4>& j, double sigma_px, cv::Mat* raster) {
  // Raster px per photo px: the inverse Jacobian; its largest stretch sizes
  // the kernel.
  const double det = j[0] * j[3] - j[1] * j[2];
  const std::array<double, 4> inverse = {j[3] / det, -j[1] / det, -j[2] / det, j[0] / det};
  const double s1 = inverse[0] * inverse[0] + inverse[1] * inverse[1] + inverse[2] * inverse[2] +
                    inverse[3] * inverse[3];
  const double s2 = std::sqrt(std::max(0.0, s1 * s1 - 4.0 / (det * det)));
  const double stretch = std::sqrt(0.5 * (s1 + s2));
  const int radius =
      static_cast<int>(std::ceil((0.5 * std::numbers::sqrt2 + 3.0 * sigma_px) * stretch)) + 1;
  const int size = 2 * radius + 1;
  cv::Mat kernel(size, size, CV_32F);
  for (int r = 0; r < size; ++r) {
    for (int c = 0; c < size; ++c) {
      double sum = 0.0;
      for (int a = 0; a < kRasterFine; ++a) {
        for (int b = 0; b < kRasterFine; ++b) {
          const double qx = c - radius + (b + 0.5) / kRasterFine - 0.5;
          const double qy = r - radius + (a + 0.5) / kRasterFine - 0.5;
          sum += BoxGauss(j[0] * qx + j[1] * qy, sigma_px) * BoxGauss(j[2] * qx + j[3] * qy, sigma_px);
        }
      }
      kernel.at<float>(r, c) = static_cast<float>(sum);
    }
  }
  kernel /= cv::sum(kernel)[0];
  cv::filter2D(*raster, *raster, -1, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
}

}  // namespace brushlab
