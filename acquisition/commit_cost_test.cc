// The commit-cost trend against costs made by known lines, with and without
// noise, and the cases where no trend is drawn.

#include "acquisition/commit_cost.h"

#include <gtest/gtest.h>

#include <random>

namespace brushlab {
namespace {

TEST(CommitCostTrend, ExtrapolatesALineExactly) {
  CommitCostTrend trend;
  const auto cost = [](int k) { return 0.02 + 0.001 * k; };
  for (int k = 0; k < 150; ++k) trend.Add(cost(k));
  double truth = 0.0;
  for (int k = 150; k < 301; ++k) truth += cost(k);
  EXPECT_NEAR(trend.Predict(151), truth, 1e-9 * truth);
  EXPECT_NEAR(trend.Predict(1), cost(150), 1e-12);
  EXPECT_EQ(trend.commits(), 150);
}

TEST(CommitCostTrend, NoisyGrowingCostsWithinAFewPercent) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.005);
  CommitCostTrend trend;
  const auto cost = [](int k) { return 0.05 + 0.0008 * k; };
  for (int k = 0; k < 150; ++k) trend.Add(cost(k) + noise(rng));
  double truth = 0.0;
  for (int k = 150; k < 300; ++k) truth += cost(k);
  EXPECT_NEAR(trend.Predict(150), truth, 0.03 * truth);
  // The mean alone is far off: the reason for the trend.
  EXPECT_LT(150 * trend.total_s() / trend.commits(), 0.7 * truth);
}

TEST(CommitCostTrend, FlatWhenCostsFallAndMeanWhenTooFew) {
  CommitCostTrend falling;
  for (int k = 0; k < 20; ++k) falling.Add(0.1 - 0.004 * k);
  EXPECT_NEAR(falling.Predict(10), 10 * falling.total_s() / 20, 1e-12);

  CommitCostTrend few;
  EXPECT_EQ(few.Predict(5), 0.0);
  few.Add(0.1);
  few.Add(0.3);
  EXPECT_NEAR(few.Predict(4), 0.8, 1e-12);
  EXPECT_EQ(few.Predict(0), 0.0);
}

}  // namespace
}  // namespace brushlab
