#include "calibration/extraction/patch.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"

namespace brushlab::extraction {
namespace {

// A photo at 10 px/mm of a sheet, y up: col = 10 x + 20, row = 300 - 10 y.
SheetHomography TopView() {
  SheetHomography h;
  h.image_from_sheet = {10, 0, 20, 0, -10, 300, 0, 0, 1};
  return h;
}

// Overlap of pixel [c - 0.5, c + 0.5] with [a, b].
double Overlap(double c, double a, double b) { return std::max(0.0, std::min(c + 0.5, b) - std::max(c - 0.5, a)); }

// Lighting falling off across the photo, a square of ink (reflectance 0.4)
// at sheet x in [16, 17.5], y in [14, 15.2] mm, area-sampled.
cv::Mat Photo() {
  cv::Mat photo(320, 400, CV_8U);
  for (int r = 0; r < photo.rows; ++r) {
    for (int c = 0; c < photo.cols; ++c) {
      const double light = 150.0 + 0.2 * c + 0.1 * r;
      const double cover = Overlap(c, 180.0, 195.0) * Overlap(r, 148.0, 160.0);
      photo.at<std::uint8_t>(r, c) = cv::saturate_cast<std::uint8_t>(light * (1.0 - 0.6 * cover));
    }
  }
  return photo;
}

PlannedStroke StrokeAt(double x, double y) {
  PlannedStroke s;
  s.x_mm = x;
  s.y_mm = y;
  s.direction_deg = 0.0;  // +v = +x, +u = -y
  return s;
}

TEST(MakePatch, DividesTheLightingOutAndKeepsTheInkWhereItIs) {
  Patch p;
  ASSERT_TRUE(MakePatch(Photo(), TopView(), StrokeAt(15, 15), -3, 3, -4, 4, 16, PatchOptions(), &p));
  EXPECT_EQ(p.r.cols, 97);
  EXPECT_EQ(p.r.rows, 129);
  // Paper: the square's lighting divided out (to the 8-bit rounding).
  double worst = 0;
  for (double u = -2.9; u <= -1.0; u += 0.1) {
    for (double v = -3.9; v <= 3.9; v += 0.1) {
      worst = std::max(worst, std::abs(p.r.at<float>(static_cast<int>(std::lround(p.Row(v))),
                                                     static_cast<int>(std::lround(p.Col(u)))) - 1.0));
    }
  }
  EXPECT_LT(worst, 0.01);
  // The square: v = x - 15 in [1, 2.5], u = 15 - y in [-0.2, 1].
  EXPECT_NEAR(Bilinear(p.r, p.Col(0.4), p.Row(1.75)), 0.4, 0.01);
  // Its edge along v at u = 0.4: the half-way crossing at v = 1.
  const double col = p.Col(0.4);
  double crossing = kNaN;
  for (double row = p.Row(0.0); row < p.Row(1.75); row += 0.05) {
    if (Bilinear(p.r, col, row + 0.05) < 0.7 && Bilinear(p.r, col, row) >= 0.7) {
      crossing = p.V(row + 0.05 * Cross(Bilinear(p.r, col, row), Bilinear(p.r, col, row + 0.05), 0.7));
      break;
    }
  }
  EXPECT_NEAR(crossing, 1.0, 0.03);
  // A photo pixel is 1.6 patch pixels every way.
  EXPECT_NEAR(p.BlurScale(1, 0), 1.6, 1e-9);
  EXPECT_NEAR(p.BlurScale(0, 1), 1.6, 1e-9);
  EXPECT_NEAR(p.BlurScale(std::sqrt(0.5), std::sqrt(0.5)), 1.6, 1e-9);
}

TEST(MakePatch, RefusesAPatchOffThePhoto) {
  Patch p;
  EXPECT_FALSE(MakePatch(Photo(), TopView(), StrokeAt(-100, 15), -3, 3, -4, 4, 16, PatchOptions(), &p));
}

TEST(SamplePatch, MissingWhereThePhotoDoesNotCoverTheStroke) {
  FlagCollector flags;
  PlannedStroke s = StrokeAt(-100, 15);
  s.length_mm = 10;
  SamplePatch(Photo(), TopView(), s, 4, 6, ExtractionOptions(), &flags);
  EXPECT_TRUE(flags.missing());
  EXPECT_EQ(flags.why(), "the photo does not cover the stroke");
}

TEST(SmoothPatch, GradientsOfARamp) {
  Patch p;
  p.s = 16;
  p.r.create(40, 50, CV_32F);
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 50; ++c) p.r.at<float>(r, c) = static_cast<float>(0.01 * c - 0.02 * r);
  }
  SmoothPatch(ExtractionOptions(), &p);
  EXPECT_NEAR(p.smoothing_px, 0.12 * 16, 1e-12);
  // The 3x3 Sobel of a unit slope is 8.
  EXPECT_NEAR(p.gx.at<float>(20, 25), 8 * 0.01, 1e-5);
  EXPECT_NEAR(p.gy.at<float>(20, 25), -8 * 0.02, 1e-5);
}

TEST(Bilinear, ExactOnAPlaneAndNaNOutside) {
  cv::Mat m(5, 6, CV_32F);
  for (int r = 0; r < 5; ++r) {
    for (int c = 0; c < 6; ++c) m.at<float>(r, c) = static_cast<float>(2.0 * c + 3.0 * r);
  }
  EXPECT_NEAR(Bilinear(m, 2.25, 1.5), 2.0 * 2.25 + 3.0 * 1.5, 1e-5);
  EXPECT_TRUE(std::isnan(Bilinear(m, -0.1, 1)));
  EXPECT_TRUE(std::isnan(Bilinear(m, 5.0, 1)));
  EXPECT_TRUE(std::isnan(Bilinear(m, 1, 4.0)));
}

}  // namespace
}  // namespace brushlab::extraction
