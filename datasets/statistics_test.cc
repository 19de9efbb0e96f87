// The order statistics against values worked out by hand.

#include "datasets/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace brushlab {
namespace {

TEST(Median, OddAndEvenCounts) {
  EXPECT_DOUBLE_EQ(Median({5, 1, 3}), 3.0);
  // {1, 2, 3, 4}: the mean of 2 and 3.
  EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_DOUBLE_EQ(Median({7}), 7.0);
  EXPECT_DOUBLE_EQ(Median({-1, -1, 8, 8}), 3.5);
  EXPECT_TRUE(std::isnan(Median({})));
}

TEST(UpperMedian, IsAMeasuredValue) {
  EXPECT_DOUBLE_EQ(UpperMedian({5, 1, 3}), 3.0);
  // {1, 2, 3, 4}: the upper of 2 and 3.
  EXPECT_DOUBLE_EQ(UpperMedian({4, 1, 3, 2}), 3.0);
  EXPECT_DOUBLE_EQ(UpperMedian({2, 2, 9}), 2.0);
  EXPECT_TRUE(std::isnan(UpperMedian({})));
}

// 1, 2, 4, 7, 100 about their upper median 4: deviations 0, 2, 3, 3, 96,
// whose upper median is 3 (the outlier does not count); about 0: 4.
TEST(RobustSigma, IsTheScaledMedianAbsoluteDeviationFromTheCentre) {
  const std::vector<double> values = {7, 1, 100, 4, 2};
  EXPECT_DOUBLE_EQ(RobustSigma(values, 4.0), 1.4826 * 3);
  EXPECT_DOUBLE_EQ(RobustSigma(values, 0.0), 1.4826 * 4);
  EXPECT_TRUE(std::isnan(RobustSigma({}, 0.0)));
}

TEST(PercentOrderStatistic, IsTheValueAtNTimesPercentRoundedDown) {
  // Sorted {1, ..., 8}: 8 * 75 / 100 = 6 -> 7; 8 * 70 / 100 = 5.6 -> 5 -> 6.
  const std::vector<double> eight = {8, 3, 6, 1, 7, 2, 5, 4};
  EXPECT_DOUBLE_EQ(PercentOrderStatistic(eight, 75), 7.0);
  EXPECT_DOUBLE_EQ(PercentOrderStatistic(eight, 70), 6.0);
  EXPECT_DOUBLE_EQ(PercentOrderStatistic(eight, 0), 1.0);
  EXPECT_DOUBLE_EQ(PercentOrderStatistic(eight, 100), 8.0);  // the index clamped to n - 1
  EXPECT_DOUBLE_EQ(PercentOrderStatistic(eight, 250), 8.0);
  EXPECT_DOUBLE_EQ(PercentOrderStatistic(eight, -5), 1.0);
  EXPECT_DOUBLE_EQ(PercentOrderStatistic({9}, 75), 9.0);
  EXPECT_TRUE(std::isnan(PercentOrderStatistic({}, 50)));
}

// The in-place variants give the same values on float and double buffers,
// leaving the buffer a permutation of what it held.
TEST(InPlace, SameDefinitionsOnTheCallersBuffer) {
  std::vector<float> f = {0.5f, 4.25f, -1.0f, 3.0f, 2.0f, 7.5f};
  // Sorted {-1, 0.5, 2, 3, 4.25, 7.5}: the upper median is index 3.
  EXPECT_DOUBLE_EQ(UpperMedianInPlace(f), 3.0);
  // 6 * 70 / 100 = 4.2 -> 4.
  EXPECT_DOUBLE_EQ(PercentOrderStatisticInPlace(f, 70), 4.25);
  std::vector<float> sorted = f;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, (std::vector<float>{-1.0f, 0.5f, 2.0f, 3.0f, 4.25f, 7.5f}));
  std::vector<double> d = {0.1, 0.7, 0.3, 0.5};
  EXPECT_DOUBLE_EQ(UpperMedianInPlace(d), 0.5);
  EXPECT_DOUBLE_EQ(PercentOrderStatisticInPlace(d, 75), 0.7);
  std::vector<float> none;
  EXPECT_TRUE(std::isnan(UpperMedianInPlace(none)));
  EXPECT_TRUE(std::isnan(PercentOrderStatisticInPlace(none, 10)));
}

TEST(Quantile, IsTheNearestOrderStatistic) {
  // Positions q * 3 in the sorted {1, 2, 3, 4}: 1.5 rounds up to 2, 0.75 to
  // 1, 2.85 to 3.
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.25), 2.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.95), 4.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 2.0), 4.0);
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
}

TEST(LowerQuantile, RoundsThePositionDown) {
  // Positions q * 4 in the sorted {10, 20, 30, 40, 50}: 3.2 -> 3, 1.96 -> 1.
  EXPECT_DOUBLE_EQ(LowerQuantile({50, 10, 40, 20, 30}, 0.8), 40.0);
  EXPECT_DOUBLE_EQ(LowerQuantile({50, 10, 40, 20, 30}, 0.49), 20.0);
  EXPECT_DOUBLE_EQ(LowerQuantile({50, 10, 40, 20, 30}, 1.0), 50.0);
  EXPECT_DOUBLE_EQ(LowerQuantile({50, 10, 40, 20, 30}, -1.0), 10.0);
  EXPECT_TRUE(std::isnan(LowerQuantile({}, 0.5)));
}

TEST(Percentile, InterpolatesAsNumpyDoes) {
  // numpy.percentile([1, 2, 3, 4], 95) = 3.85; ([1, 2, 3, 4], 50) = 2.5;
  // ([0, 10], 25) = 2.5.
  EXPECT_DOUBLE_EQ(Percentile({4, 1, 3, 2}, 95.0), 3.85);
  EXPECT_DOUBLE_EQ(Percentile({4, 1, 3, 2}, 50.0), 2.5);
  EXPECT_DOUBLE_EQ(Percentile({10, 0}, 25.0), 2.5);
  EXPECT_DOUBLE_EQ(Percentile({10, 0}, 100.0), 10.0);
  EXPECT_DOUBLE_EQ(Percentile({3}, 95.0), 3.0);
  EXPECT_TRUE(std::isnan(Percentile({}, 50.0)));
}

}  // namespace
}  // namespace brushlab
