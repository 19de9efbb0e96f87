#include "calibration/extraction/polygon_coverage.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace brushlab {
namespace {

double Sum(const cv::Mat& m) { return cv::sum(m)[0]; }

// The covered area equals the polygon's (shoelace, by OpenCV).
TEST(PolygonCoverage, TotalIsThePolygonsArea) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> radius(3.0, 20.0), centre(25.0, 35.0);
  for (int trial = 0; trial < 20; ++trial) {
    const cv::Point2d c(centre(random), centre(random));
    std::vector<cv::Point2d> polygon;
    const int n = 5 + trial % 7;
    const double r = radius(random);
    for (int i = 0; i < n; ++i) {
      const double a = 2 * std::numbers::pi * i / n + 0.1 * trial;
      polygon.push_back(c + cv::Point2d(std::cos(a), std::sin(a)) * r * (0.7 + 0.3 * ((i * 7) % 3) / 2.0));
    }
    std::vector<cv::Point2f> f(polygon.begin(), polygon.end());
    std::vector<cv::Point2f> hull;
    cv::convexHull(f, hull);
    std::vector<cv::Point2d> convex(hull.begin(), hull.end());
    cv::Mat coverage = cv::Mat::zeros(64, 64, CV_32F);
    AddPolygonCoverage(convex, &coverage);
    EXPECT_NEAR(Sum(coverage), cv::contourArea(hull), 1e-3 * cv::contourArea(hull));
  }
}

// Per cell, the covered area matches a fine supersampling of the polygon.
TEST(PolygonCoverage, CellsMatchSupersampling) {
  const std::vector<cv::Point2d> triangle = {{2.3, 1.7}, {13.6, 4.2}, {5.1, 11.9}};
  cv::Mat coverage = cv::Mat::zeros(16, 16, CV_32F);
  AddPolygonCoverage(triangle, &coverage);
  constexpr int kFine = 64;
  std::vector<cv::Point2f> scaled;
  for (const cv::Point2d& p : triangle) {
    scaled.emplace_back(static_cast<float>((p.x + 0.5) * kFine), static_cast<float>((p.y + 0.5) * kFine));
  }
  for (int r = 0; r < 16; ++r) {
    for (int c = 0; c < 16; ++c) {
      int inside = 0;
      for (int y = 0; y < kFine; ++y) {
        for (int x = 0; x < kFine; ++x) {
          const cv::Point2f q(static_cast<float>(c * kFine + x + 0.5), static_cast<float>(r * kFine + y + 0.5));
          inside += cv::pointPolygonTest(scaled, q, false) >= 0;
        }
      }
      EXPECT_NEAR(coverage.at<float>(r, c), inside / double(kFine * kFine), 0.02) << c << "," << r;
    }
  }
}

// Cut by the grid: beyond the left, top and bottom nothing is counted; what
// lies inside is.
TEST(PolygonCoverage, CutAtTheGridsSides) {
  const std::vector<cv::Point2d> square = {{-5.5, -5.5}, {4.5, -5.5}, {4.5, 24.5}, {-5.5, 24.5}};
  cv::Mat coverage = cv::Mat::zeros(10, 10, CV_32F);
  AddPolygonCoverage(square, &coverage);
  // Columns 0..4 fully covered (the square reaches x = 4.5, cell 4's right side).
  EXPECT_NEAR(Sum(coverage), 50.0, 1e-4);
  EXPECT_NEAR(coverage.at<float>(3, 4), 1.0, 1e-6);
  EXPECT_NEAR(coverage.at<float>(3, 5), 0.0, 1e-6);
  const std::vector<cv::Point2d> beyond_right = {{7.5, 2.5}, {30.0, 2.5}, {30.0, 5.5}, {7.5, 5.5}};
  cv::Mat right = cv::Mat::zeros(10, 10, CV_32F);
  AddPolygonCoverage(beyond_right, &right);
  EXPECT_NEAR(Sum(right), 2.0 * 3.0, 1e-4);
}

}  // namespace
}  // namespace brushlab
