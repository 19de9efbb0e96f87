#include "planner/thinning.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

namespace brushlab {
namespace {

// OpenCV contrib's implementation of the same algorithm is the reference.
cv::Mat Reference(const cv::Mat& binary) {
  cv::Mat skeleton;
  cv::ximgproc::thinning(binary, skeleton, cv::ximgproc::THINNING_ZHANGSUEN);
  return skeleton;
}

TEST(ThinZhangSuenTest, EqualsOpenCvContribOnRandomStrokes) {
  std::mt19937 random(12);
  std::uniform_int_distribution<int> coordinate(8, 190), thickness(1, 14);
  for (int trial = 0; trial < 20; ++trial) {
    cv::Mat ink = cv::Mat::zeros(200, 200, CV_8UC1);
    for (int stroke = 0; stroke < 6; ++stroke) {
      cv::line(ink, {coordinate(random), coordinate(random)}, {coordinate(random), coordinate(random)},
               cv::Scalar(255), thickness(random));
    }
    cv::circle(ink, {coordinate(random), coordinate(random)}, thickness(random), cv::Scalar(200), -1);
    const cv::Mat mine = ThinZhangSuen(ink);
    const cv::Mat theirs = Reference(ink);
    ASSERT_EQ(mine.type(), CV_8UC1);
    EXPECT_EQ(cv::countNonZero(mine != theirs), 0) << "trial " << trial;
    EXPECT_GT(cv::countNonZero(mine), 0);
  }
}

TEST(ThinZhangSuenTest, ABarThinsToItsMiddleLine) {
  cv::Mat ink = cv::Mat::zeros(40, 100, CV_8UC1);
  cv::rectangle(ink, cv::Point(10, 15), cv::Point(89, 23), cv::Scalar(255), -1);
  const cv::Mat skeleton = ThinZhangSuen(ink);
  // One pixel wide along the bar, on its middle row or next to it.
  for (int c = 20; c < 80; ++c) {
    int on = 0, row = -1;
    for (int r = 0; r < skeleton.rows; ++r) {
      if (skeleton.at<std::uint8_t>(r, c)) {
        ++on;
        row = r;
      }
    }
    EXPECT_EQ(on, 1) << "column " << c;
    EXPECT_NEAR(row, 19, 1) << "column " << c;
  }
}

TEST(ThinZhangSuenTest, EmptyStaysEmpty) {
  EXPECT_EQ(cv::countNonZero(ThinZhangSuen(cv::Mat::zeros(30, 30, CV_8UC1))), 0);
}

}  // namespace
}  // namespace brushlab
