// Patches resampled through a lens from a photo whose every pixel is known
// (a linear ramp), against the ramp evaluated at the exact distorted point.

#include "calibration/lens_resampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <opencv2/core.hpp>

namespace brushlab {
namespace {

constexpr int kWidth = 400;
constexpr int kHeight = 300;

// The ramp, grey levels at photo pixel (x, y); under 250 over the photo.
double Ramp(double x, double y) { return 0.5 * x + 0.15 * y + 2.0; }

cv::Mat RampPhoto() {
  cv::Mat photo(kHeight, kWidth, CV_8UC1);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) photo.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(Ramp(x, y)));
  }
  return photo;
}

// Patch pixel (c, r) -> undistorted photo pixel: turned by 20 degrees,
// 1.5 photo pixels per patch pixel, a little perspective.
cv::Matx33d ImageFromPatch() {
  const double a = 20.0 * std::numbers::pi / 180.0;
  return cv::Matx33d(1.5 * std::cos(a), -1.5 * std::sin(a), 60.0,
                     1.5 * std::sin(a), 1.5 * std::cos(a), 20.0,
                     1e-4, 0.0, 1.0);
}

struct Errors {
  double worst = 0.0;  // grey levels, over the pixels inside the photo
  int inside = 0;
  int nan_inside = 0;
  int finite_outside = 0;
};

// Inside: the read falls in the photo from (x0, y0) on, what the caller
// handed over.
Errors Compare(const cv::Mat& patch, const CameraModel& lens, int x0 = 0, int y0 = 0) {
  Errors e;
  const cv::Matx33d h = ImageFromPatch();
  for (int r = 0; r < patch.rows; ++r) {
    for (int c = 0; c < patch.cols; ++c) {
      const cv::Vec3d q = h * cv::Vec3d(c, r, 1.0);
      double x = q[0] / q[2], y = q[1] / q[2];
      lens.Distort(x, y, &x, &y);
      const float value = patch.at<float>(r, c);
      const bool inside = x >= x0 + 1 && y >= y0 + 1 && x <= kWidth - 2 && y <= kHeight - 2;
      const bool outside = x < x0 - 1 || y < y0 - 1 || x > kWidth || y > kHeight;
      if (inside) {
        ++e.inside;
        if (std::isnan(value)) {
          ++e.nan_inside;
        } else {
          e.worst = std::max(e.worst, std::abs(value - Ramp(x, y)));
        }
      } else if (outside && !std::isnan(value)) {
        ++e.finite_outside;
      }
    }
  }
  return e;
}

TEST(ResamplePatch, WithoutALensItReadsThePhotoAtTheHomographysPoints) {
  const cv::Mat photo = RampPhoto();
  const CameraModel none = NominalCameraModel(kWidth, kHeight);
  // The caller's region of interest starts at (30, 10).
  cv::Mat roi;
  photo(cv::Rect(30, 10, kWidth - 30, kHeight - 10)).convertTo(roi, CV_32F);
  cv::Mat patch;
  ResamplePatch(photo, roi, 30, 10, ImageFromPatch(), none, cv::Size(201, 157), &patch);
  ASSERT_EQ(patch.type(), CV_32F);
  ASSERT_EQ(patch.size(), cv::Size(201, 157));
  const Errors e = Compare(patch, none, 30, 10);
  EXPECT_EQ(e.finite_outside, 0);
  EXPECT_GT(e.inside, 10000);
  EXPECT_EQ(e.nan_inside, 0);
  EXPECT_LT(e.worst, 0.6) << "grey levels (rounding to 8 bits: 0.5)";
}

TEST(ResamplePatch, ThroughALensItReadsThePhotoAtTheDistortedPoints) {
  const cv::Mat photo = RampPhoto();
  CameraModel lens = NominalCameraModel(kWidth, kHeight);
  lens.distortion = {-0.06, 0.01, 0.002, -0.001, 0.0};
  cv::Mat roi;
  photo.convertTo(roi, CV_32F);
  cv::Mat patch;
  // Not a multiple of the node step, and reaching out of the photo.
  const cv::Size size(213, 171);
  ASSERT_NE(size.width % kLensNodeStep, 0);
  ResamplePatch(photo, roi, 0, 0, ImageFromPatch(), lens, size, &patch);
  const Errors e = Compare(patch, lens);
  EXPECT_GT(e.inside, 10000);
  EXPECT_EQ(e.nan_inside, 0);
  EXPECT_EQ(e.finite_outside, 0);
  EXPECT_LT(e.worst, 0.6) << "grey levels";
  // The lens matters here: read without it the patch is several levels off.
  const Errors ignored = Compare(patch, NominalCameraModel(kWidth, kHeight));
  EXPECT_GT(ignored.worst, 3.0);
}

TEST(ResamplePatch, APatchWhollyOutsideThePhotoIsNaN) {
  const cv::Mat photo = RampPhoto();
  CameraModel lens = NominalCameraModel(kWidth, kHeight);
  lens.distortion[0] = -0.02;
  cv::Mat roi;
  photo.convertTo(roi, CV_32F);
  const cv::Matx33d far(1, 0, 5000, 0, 1, 5000, 0, 0, 1);
  cv::Mat patch;
  ResamplePatch(photo, roi, 0, 0, far, lens, cv::Size(20, 10), &patch);
  ASSERT_EQ(patch.size(), cv::Size(20, 10));
  EXPECT_EQ(cv::countNonZero(patch == patch), 0) << "every pixel NaN";
}

}  // namespace
}  // namespace brushlab
