#include "calibration/extraction/edge_models.h"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tests/test_support.h"

namespace brushlab::extraction {
namespace {

// The exact blurred step, from the C library's erfc (not the table).
double Step(double x, double edge, double sigma, double lo, double hi) {
  return lo + (hi - lo) * 0.5 * std::erfc(-(x - edge) / (sigma * std::sqrt(2.0)));
}

TEST(NormalTable, MatchesTheExactDistributionAndDensity) {
  for (double z = -9.0; z <= 9.0; z += 0.0137) {
    EXPECT_NEAR(Phi(z), 0.5 * std::erfc(-z / std::sqrt(2.0)), 1e-6) << z;
    EXPECT_NEAR(PhiDensity(z), std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi), 1e-6) << z;
  }
  EXPECT_EQ(Phi(-1e300), 0.0);
  EXPECT_EQ(Phi(1e300), 1.0);
  EXPECT_EQ(Phi(std::nan("")), 0.0);
}

TEST(NormalTable, StepsEntriesLookUpTheSameDistribution) {
  const NormalTable& t = Normal();
  std::uniform_real_distribution<double> u(-9.0, 9.0);
  for (int trial = 0; trial < 20000; ++trial) {
    const double z = u(test::Rng());
    // Bit for bit: the edge fit's figures must not move.
    EXPECT_EQ(NormalTable::Lookup(t.cdf_steps.data(), z, 0.0, 1.0), NormalTable::Lookup(t.cdf, z, 0.0, 1.0)) << z;
  }
  for (const double z : {-8.0, 8.0, std::nextafter(8.0, 0.0), std::nextafter(-8.0, 0.0), 0.0, -1e300, 1e300}) {
    EXPECT_EQ(NormalTable::Lookup(t.cdf_steps.data(), z, 0.0, 1.0), NormalTable::Lookup(t.cdf, z, 0.0, 1.0)) << z;
  }
  EXPECT_EQ(NormalTable::Lookup(t.cdf_steps.data(), std::nan(""), 0.0, 1.0), 0.0);
}

TEST(Solve, TwoAndThreeUnknownsAgreeWithOpenCv) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    cv::Matx33d m;
    for (double& x : m.val) x = u(test::Rng());
    const cv::Matx33d a = m * m.t() + cv::Matx33d::eye();
    const cv::Vec3d b(u(test::Rng()), u(test::Rng()), u(test::Rng()));
    cv::Vec3d x;
    ASSERT_TRUE(Solve3(a, b, &x));
    const cv::Vec3d expected = a.solve(b, cv::DECOMP_LU);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[i], expected[i], 1e-9);
    double x2, y2;
    ASSERT_TRUE(Solve2(a(0, 0), a(0, 1), a(1, 1), b[0], b[1], &x2, &y2));
    const cv::Vec2d e2 = cv::Matx22d(a(0, 0), a(0, 1), a(0, 1), a(1, 1)).solve(cv::Vec2d(b[0], b[1]), cv::DECOMP_LU);
    EXPECT_NEAR(x2, e2[0], 1e-6);
    EXPECT_NEAR(y2, e2[1], 1e-6);
  }
  double x, y;
  EXPECT_FALSE(Solve2(0, 0, 0, 1, 1, &x, &y));
  // The damping keeps a rank-deficient system finite.
  ASSERT_TRUE(Solve2(1, 1, 1, 1, 1, &x, &y));
  EXPECT_NEAR(x + y, 1.0, 1e-6);
  cv::Vec3d v;
  EXPECT_FALSE(Solve3(cv::Matx33d(1, 2, 3, 2, 4, 6, 1, 1, 1), cv::Vec3d(1, 1, 1), &v));
}

TEST(FitBlurredStep, RecoversEdgeBlurAndLevelsOfAnExactStep) {
  for (const double sigma : {0.6, 1.2, 2.5}) {
    for (const double edge : {-0.7, 0.0, 0.33}) {
      std::vector<double> y;
      for (int k = -10; k <= 10; ++k) y.push_back(Step(k, edge, sigma, 0.45, 0.98));
      const StepFit f = FitBlurredStep(y, -10, 1.0, 0.0, 1.5);
      ASSERT_TRUE(f.ok) << sigma << " " << edge;
      EXPECT_NEAR(f.edge, edge, 2e-3);
      EXPECT_NEAR(f.sigma, sigma, 3e-3);
      EXPECT_NEAR(f.lo, 0.45, 1e-3);
      EXPECT_NEAR(f.hi, 0.98, 1e-3);
      EXPECT_LT(f.rms, 1e-4);
    }
  }
}

TEST(FitBlurredStep, NoisyStepWithinItsStandardError) {
  std::normal_distribution<double> noise(0.0, 0.01);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> y;
    for (int k = -10; k <= 10; ++k) y.push_back(Step(k, 0.2, 1.4, 0.5, 1.0) + noise(test::Rng()));
    const StepFit f = FitBlurredStep(y, -10, 1.0, 0.0, 1.5);
    ASSERT_TRUE(f.ok);
    worst = std::max(worst, std::abs(f.edge - 0.2));
  }
  // One edge's standard error: 0.01 / 0.5 sqrt(2 sqrt(pi) 1.4) = 0.044 px.
  EXPECT_LT(worst, 4 * 0.044);
}

TEST(FitBlurredStep, RefusesTooFewSamplesAndAnEdgeOutsideThem) {
  EXPECT_FALSE(FitBlurredStep({0.5, 0.5, 1.0, 1.0}, 0, 1, 1.5, 1.0).ok);
  std::vector<double> flat(15, 0.7);
  EXPECT_FALSE(FitBlurredStep(flat, -7, 1.0, 0.0, 1.5).ok);
}

TEST(FitEdgeProfile, OneStepToThePaper) {
  for (const double edge : {-1.3, 0.0, 0.8}) {
    std::vector<double> y;
    for (int k = -20; k <= 20; ++k) y.push_back(Step(0.5 * k, edge, 1.3, 0.3, 1.0));
    const EdgeFit f = FitEdgeProfile(y, -10.0, 0.5, 1.3, kNaN, -4.0, 4.0);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.edge, edge, 5e-3);
    EXPECT_NEAR(f.inside, 0.3, 2e-3);
    EXPECT_NEAR(f.beyond, 1.0, 2e-3);
    EXPECT_EQ(f.band, 0.0);
  }
}

TEST(FitEdgeProfile, FootprintToBodyThenBodyToPaper) {
  // Footprint 0.3 to body 0.55 at 0.4 px, body to paper at 5 px.
  std::vector<double> y;
  for (int k = -20; k <= 20; ++k) {
    const double x = 0.5 * k;
    y.push_back(Step(x, 0.4, 1.2, 0.3, 0.55) + Step(x, 5.0, 1.2, 0.0, 0.45));
  }
  const EdgeFit f = FitEdgeProfile(y, -10.0, 0.5, 1.2, 5.0, -4.0, 4.0);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.edge, 0.4, 5e-3);
  EXPECT_NEAR(f.inside, 0.3, 2e-3);
  EXPECT_NEAR(f.beyond, 0.55, 2e-3);
  EXPECT_NEAR(f.band, 5.0 - f.edge, 1e-9);
  // With the body's level given the same edge.
  const EdgeFit given = FitEdgeProfile(y, -10.0, 0.5, 1.2, 5.0, -4.0, 4.0, 0.55);
  ASSERT_TRUE(given.ok);
  EXPECT_NEAR(given.edge, 0.4, 5e-3);
  EXPECT_EQ(given.beyond, 0.55);
}

TEST(FitEdgeProfile, NoEdgeWhereTheStepIsLighterInside) {
  // A step the wrong way (lighter inside) is not a footprint's edge.
  std::vector<double> z;
  for (int k = -20; k <= 20; ++k) z.push_back(Step(0.5 * k, 0.0, 1.2, 1.0, 0.3));
  EXPECT_FALSE(FitEdgeProfile(z, -10.0, 0.5, 1.2, kNaN, -4.0, 4.0).ok);
}

}  // namespace
}  // namespace brushlab::extraction
