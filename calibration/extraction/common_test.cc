// The extraction's numerical helpers against hand-computed values and
// OpenCV's own Otsu threshold and component statistics.

#include "calibration/extraction/common.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "tests/test_support.h"

namespace brushlab::extraction {
namespace {

TEST(OtsuThreshold, IsOpenCvsOnEightBitLevels) {
  for (int trial = 0; trial < 5; ++trial) {
    // Two overlapping populations of grey levels, dark ink and bright
    // paper: no empty level between them, where thresholds would tie.
    std::normal_distribution<double> ink(80.0 + 10 * trial, 25.0), paper(180.0 - 5 * trial, 25.0);
    cv::Mat levels(1, 20000, CV_8U);
    std::vector<float> values;
    for (int i = 0; i < levels.cols; ++i) {
      const double x = i % 3 == 0 ? ink(test::Rng()) : paper(test::Rng());
      levels.at<std::uint8_t>(0, i) = cv::saturate_cast<std::uint8_t>(std::lround(x));
      values.push_back(levels.at<std::uint8_t>(0, i));
    }
    std::vector<int> count(256, 0);
    for (float v : values) ++count[static_cast<std::size_t>(v)];
    for (int level = 90; level <= 170; ++level) ASSERT_GT(count[static_cast<std::size_t>(level)], 0) << level;
    cv::Mat binary;
    const double opencv = cv::threshold(levels, binary, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    // Bins of one level each: the threshold is the middle of OpenCV's last
    // dark level.
    EXPECT_DOUBLE_EQ(OtsuThreshold(values, 0.0, 255.0), opencv + 0.5) << "trial " << trial;
    // Scaled to reflectance, the same split.
    std::vector<float> reflectance;
    for (float v : values) reflectance.push_back(v / 255.0f);
    EXPECT_NEAR(OtsuThreshold(reflectance, 0.0, 1.0), (opencv + 0.5) / 255.0, 1e-6);
  }
}

TEST(LabelComponents, AreasAreOpenCvsStatistics) {
  cv::Mat mask(60, 80, CV_8U, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(2, 3, 10, 7), cv::Scalar(255), cv::FILLED);   // 70 px
  cv::circle(mask, cv::Point(50, 30), 9, cv::Scalar(255), cv::FILLED);
  // Two pixels touching by a corner only: one component (8-connected).
  mask.at<std::uint8_t>(50, 5) = 255;
  mask.at<std::uint8_t>(51, 6) = 255;
  const Components c = LabelComponents(mask);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  ASSERT_EQ(c.count(), n);
  EXPECT_EQ(n, 4);  // background and three
  EXPECT_EQ(c.area[0], 0);
  for (int i = 1; i < n; ++i) EXPECT_EQ(c.area[static_cast<std::size_t>(i)], stats.at<int>(i, cv::CC_STAT_AREA));
  EXPECT_EQ(c.area[static_cast<std::size_t>(c.labels.at<int>(5, 5))], 70);
  EXPECT_EQ(c.labels.at<int>(50, 5), c.labels.at<int>(51, 6));
  EXPECT_EQ(cv::countNonZero(c.labels != labels), 0);
}

TEST(LabelComponents, AreasAreOpenCvsOnScatteredMasksOfAnyWidthAndStride) {
  // Widths that are no multiple of eight and a view into a wider image:
  // every row's end and stride as a patch's can be.
  std::bernoulli_distribution set(0.08);
  for (const int cols : {1, 7, 8, 9, 83}) {
    cv::Mat wide(31, cols + 5, CV_8U, cv::Scalar(0));
    for (int r = 0; r < wide.rows; ++r) {
      for (int c = 0; c < wide.cols; ++c) wide.at<std::uint8_t>(r, c) = set(test::Rng()) ? 255 : 0;
    }
    const cv::Mat mask = wide(cv::Rect(3, 0, cols, wide.rows));
    const Components c = LabelComponents(mask);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    ASSERT_EQ(c.count(), n) << cols;
    for (int i = 1; i < n; ++i) {
      EXPECT_EQ(c.area[static_cast<std::size_t>(i)], stats.at<int>(i, cv::CC_STAT_AREA)) << cols << " label " << i;
    }
  }
}

TEST(LabelComponents, LabelsAreOpenCvsOnTheWholeMaskWhereverTheInkLies) {
  // Blobs and specks at odd and even offsets in a mostly empty mask, as a
  // patch's: the labels, their numbers included, those of the whole mask.
  std::uniform_int_distribution<int> offset(0, 150), size(1, 60), count(0, 6);
  std::bernoulli_distribution set(0.3);
  for (int trial = 0; trial < 200; ++trial) {
    cv::Mat mask(480, 310, CV_8U, cv::Scalar(0));  // a patch's size
    const int x0 = offset(test::Rng()), y0 = offset(test::Rng());
    const int w = size(test::Rng()), h = size(test::Rng());
    for (int r = y0; r < y0 + h; ++r) {
      for (int c = x0; c < x0 + w; ++c) mask.at<std::uint8_t>(r, c) = set(test::Rng()) ? 255 : 0;
    }
    for (int k = count(test::Rng()); k > 0; --k) {
      cv::circle(mask, cv::Point(offset(test::Rng()) * 2, offset(test::Rng()) * 2), size(test::Rng()) / 5,
                 cv::Scalar(255), cv::FILLED);
    }
    const Components c = LabelComponents(mask);
    cv::Mat labels;
    const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
    ASSERT_EQ(c.count(), n) << trial;
    EXPECT_EQ(cv::countNonZero(c.labels != labels), 0) << trial;
  }
  const Components empty = LabelComponents(cv::Mat(9, 9, CV_8U, cv::Scalar(0)));
  EXPECT_EQ(empty.count(), 1);
  EXPECT_EQ(cv::countNonZero(empty.labels), 0);
}

TEST(RoundToNearest, IsLround) {
  std::uniform_real_distribution<double> u(-1000.0, 1000.0);
  for (int trial = 0; trial < 20000; ++trial) {
    const double x = u(test::Rng());
    EXPECT_EQ(RoundToNearest(x), std::lround(x)) << x;
  }
  // Halves go away from zero; just under a half does not round up.
  for (const double x : {0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994, 0.0, -0.0,
                         4503599627370495.5, 1e15 + 0.5, -1e15 - 0.5}) {
    EXPECT_EQ(RoundToNearest(x), std::lround(x)) << x;
  }
}

TEST(RowEnds, FirstAndLastSetPixelOfEveryRowOfAnyWidth) {
  std::uniform_int_distribution<int> width(1, 40), coin(0, 9);
  for (int trial = 0; trial < 300; ++trial) {
    cv::Mat mask(3, width(test::Rng()), CV_8U, cv::Scalar(0));
    for (int r = 0; r < mask.rows; ++r) {
      for (int c = 0; c < mask.cols; ++c) mask.at<std::uint8_t>(r, c) = coin(test::Rng()) == 0 ? 255 : 0;
    }
    std::vector<cv::Point> expected;
    for (int r = 0; r < mask.rows; ++r) {
      int first = -1, last = -1;
      for (int c = 0; c < mask.cols; ++c) {
        if (mask.at<std::uint8_t>(r, c) == 0) continue;
        if (first < 0) first = c;
        last = c;
      }
      if (first < 0) continue;
      expected.emplace_back(first, r);
      if (last != first) expected.emplace_back(last, r);
    }
    EXPECT_EQ(RowEnds(mask), expected);
  }
}

TEST(RowEnds, HullIsTheHullOfEverySetPixel) {
  std::bernoulli_distribution set(0.05);
  cv::Mat mask(40, 37, CV_8U, cv::Scalar(0));
  cv::ellipse(mask, cv::Point(18, 20), cv::Size(12, 7), 30, 0, 360, cv::Scalar(255), cv::FILLED);
  for (int r = 0; r < mask.rows; ++r) {
    for (int c = 0; c < mask.cols; ++c) {
      if (set(test::Rng())) mask.at<std::uint8_t>(r, c) = 255;
    }
  }
  const std::vector<cv::Point> ends = RowEnds(mask);
  for (const cv::Point& q : ends) EXPECT_NE(mask.at<std::uint8_t>(q), 0) << q;
  std::vector<cv::Point> every, hull_of_every, hull_of_ends;
  cv::findNonZero(mask, every);
  cv::convexHull(every, hull_of_every);
  cv::convexHull(ends, hull_of_ends);
  EXPECT_EQ(cv::contourArea(hull_of_ends), cv::contourArea(hull_of_every));
  EXPECT_LT(ends.size(), every.size());
  EXPECT_TRUE(RowEnds(cv::Mat(5, 9, CV_8U, cv::Scalar(0))).empty());
}

TEST(Outline, RearmostForemostAndSecondNeighbourDeviations) {
  const std::vector<Point2> square = {{0, -2}, {-2, 0}, {0, 3}, {2, 0}};
  EXPECT_EQ(Rearmost(square) - square.begin(), 0);
  EXPECT_EQ(Foremost(square) - square.begin(), 2);
  // On a regular n-gon of radius R every point lies R (1 - cos(4 pi / n))
  // from the midpoint of its second neighbours.
  const int n = 12;
  const double radius = 3.0;
  std::vector<Point2> polygon;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * std::numbers::pi * i / n;
    polygon.push_back({1.0 + radius * std::cos(t), -2.0 + radius * std::sin(t)});
  }
  // One point moved 0.5 out along its radius: 0.5 further from its
  // second neighbours' midpoint.
  const double t5 = 2 * std::numbers::pi * 5 / n;
  polygon[5].u += 0.5 * std::cos(t5);
  polygon[5].v += 0.5 * std::sin(t5);
  const std::vector<double> d = SecondNeighbourDeviations(polygon);
  ASSERT_EQ(d.size(), static_cast<std::size_t>(n));
  const double regular = radius * (1 - std::cos(4 * std::numbers::pi / n));
  for (int i = 0; i < n; ++i) {
    if (i == 3 || i == 5 || i == 7) continue;
    EXPECT_NEAR(d[static_cast<std::size_t>(i)], regular, 1e-12) << i;
  }
  EXPECT_NEAR(d[5], regular + 0.5, 1e-12);
}

}  // namespace
}  // namespace brushlab::extraction
