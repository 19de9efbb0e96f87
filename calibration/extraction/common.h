#pragma once

// Small numerical helpers shared by the extraction's stages (internal to
// the calibration library).

#include <cstddef>
#include <limits>
#include <numbers>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/footprint.h"
#include "datasets/statistics.h"

namespace brushlab::extraction {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A Gaussian's sigma per median absolute deviation.
constexpr double kMadToSigma = 1.4826;

// std::lround(x) without its library call (which the compiler does not
// inline): the same value for every x whose rounding fits a long. x minus
// its integer part is exact, so the half-way test is too.
inline long RoundToNearest(double x) {
  const long whole = static_cast<long>(x);  // towards zero
  const double rest = x - static_cast<double>(whole);
  return whole + (rest >= 0.5) - (rest <= -0.5);
}

// Otsu's threshold of values in [lo, hi], on kOtsuBins bins.
constexpr int kOtsuBins = 256;
double OtsuThreshold(const std::vector<float>& values, double lo, double hi);
// The same over n values in place (a patch's pixels, without a copy).
double OtsuThreshold(const float* values, std::size_t n, double lo, double hi);

// 8-connected components of a mask and the area of each. Labelled by
// cv::connectedComponents, as cv::connectedComponentsWithStats labels them
// (the same labelling), the areas counted here: that function's
// statistics, most of which nothing here uses, cost it ten times the
// labelling (~2.5 ms a patch on one thread, three times per stroke).
struct Components {
  cv::Mat labels;         // CV_32S, 0 = background
  std::vector<int> area;  // pixels per label; the background's is not counted
  int count() const { return static_cast<int>(area.size()); }
};
Components LabelComponents(const cv::Mat& mask);

// The first and last set pixel of each row of a CV_8U mask, (col, row):
// every set pixel lies between its row's two, so their convex hull is the
// mask's, from a few points per row instead of every pixel.
std::vector<cv::Point> RowEnds(const cv::Mat& mask);

// The outline's points furthest back (the tip's side) and forward.
std::vector<Point2>::const_iterator Rearmost(const std::vector<Point2>& outline);
std::vector<Point2>::const_iterator Foremost(const std::vector<Point2>& outline);

// Per point of a closed outline, its distance from the midpoint of its
// second neighbours (what a smooth outline keeps small).
std::vector<double> SecondNeighbourDeviations(const std::vector<Point2>& outline);

}  // namespace brushlab::extraction
