// The order statistics against values worked out by hand.

#include "datasets/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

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
