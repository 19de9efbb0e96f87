#include "calibration/extraction/tip_fit_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace brushlab::extraction {
namespace {

using Vector2 = tip_solver::Vector<2>;

// A blurred step's position and height, y = h * Phi((x - e) / s): the
// kind of model the tip fits solve, with known truth.
struct StepData {
  std::vector<double> x, y;
  double sigma = 0.3;
};

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

void EvaluateStep(const StepData& d, const Vector2& p, std::vector<double>* residual, std::vector<Vector2>* jacobian) {
  residual->resize(d.x.size());
  if (jacobian != nullptr) jacobian->resize(d.x.size());
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const double z = (d.x[i] - p[0]) / d.sigma;
    const double phi = Phi(z), density = std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI);
    (*residual)[i] = d.y[i] - p[1] * phi;
    // The derivatives of the model (the residual is data minus model).
    if (jacobian != nullptr) (*jacobian)[i] = Vector2(-p[1] * density / d.sigma, phi);
  }
}

StepData DrawStep(double edge, double height, double noise, int outliers, std::uint32_t seed) {
  StepData d;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (double x = -3.0; x <= 3.0; x += 0.05) {
    d.x.push_back(x);
    d.y.push_back(height * Phi((x - edge) / d.sigma) + n(rng));
  }
  for (int k = 0; k < outliers; ++k) d.y[static_cast<std::size_t>(7 * k + 3)] += 5.0 * height;
  return d;
}

TEST(TipFitSolver, FindsABlurredStepDespiteOutliers) {
  const TipFitOptions o;
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const double edge = 0.4 * (static_cast<double>(seed) - 3.0), height = 0.5 + 0.1 * seed;
    const StepData d = DrawStep(edge, height, 0.01, 6, seed);
    Vector2 p(0.0, 1.0);
    std::vector<double> residual;
    std::vector<Vector2> jacobian;
    const auto evaluate = [&](const Vector2& y, std::vector<double>* r, std::vector<Vector2>* j) {
      EvaluateStep(d, y, r, j);
    };
    const auto converged = [&](const Vector2& step) { return std::abs(step[0]) < 1e-7; };
    const int iterations = tip_solver::MinimiseHuberCost<2>(
        o, evaluate, [](const Vector2&) { return true; }, converged, &p, &residual, &jacobian);
    EXPECT_GT(iterations, 0) << seed;
    // Six points 5 heights off would move a least-squares fit's height by
    // about 0.2; the Huber weights leave it within the noise's reach.
    EXPECT_NEAR(p[0], edge, 0.01) << seed;
    EXPECT_NEAR(p[1], height, 0.01) << seed;
    // The residuals handed back are those at the final parameters.
    std::vector<double> at_final;
    EvaluateStep(d, p, &at_final, nullptr);
    EXPECT_EQ(residual, at_final) << seed;
  }
}

TEST(TipFitSolver, NeverTakesAStepTheModelRefuses) {
  const TipFitOptions o;
  const StepData d = DrawStep(1.5, 1.0, 0.005, 0, 7);
  // Edges beyond 0.8 are no model: the fit must stop at or before the bound,
  // never cross it, however much better the pixels say it would be.
  const double bound = 0.8;
  Vector2 p(0.0, 1.0);
  std::vector<double> residual;
  std::vector<Vector2> jacobian;
  const auto evaluate = [&](const Vector2& y, std::vector<double>* r, std::vector<Vector2>* j) {
    EvaluateStep(d, y, r, j);
  };
  tip_solver::MinimiseHuberCost<2>(
      o, evaluate, [&](const Vector2& trial) { return trial[0] <= bound; },
      [](const Vector2& step) { return std::abs(step[0]) < 1e-9; }, &p, &residual, &jacobian);
  EXPECT_LE(p[0], bound);
  EXPECT_GT(p[0], 0.0);  // it did move towards the truth
}

TEST(TipFitSolver, BlurredRowsWeighAPixelsRowsByTheBlurAlongV) {
  const TipFitOptions o;
  const double sigma = 0.07;
  std::vector<TipPixel> pixels;
  for (double v = -1.0; v <= 1.0; v += 0.013) pixels.push_back({0.0, v, 0.0});
  const tip_solver::BlurredRows m = tip_solver::MakeBlurredRows(pixels, sigma, o);
  EXPECT_DOUBLE_EQ(m.v_min, pixels.front().v);
  EXPECT_DOUBLE_EQ(m.v_max, pixels.back().v);
  ASSERT_EQ(m.first_row.size(), pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    // A Gaussian of sigma about the pixel: its weights sum to one (less the
    // tails beyond the reach) and their mean is the pixel's v.
    double sum = 0.0, mean = 0.0;
    for (int j = 0; j < m.Count(i); ++j) {
      const double w = m.weights[static_cast<std::size_t>(m.weights_at[i] + j)];
      sum += w;
      mean += w * m.rows_v[static_cast<std::size_t>(m.first_row[i] + j)];
    }
    EXPECT_NEAR(sum, std::erf(o.support_blurs / std::sqrt(2.0)), 1e-3) << i;
    EXPECT_NEAR(mean / sum, pixels[i].v, 0.01 * sigma) << i;
  }
}

TEST(TipFitSolver, StartingLevelsAreTheLeastSquaresLine) {
  std::vector<TipPixel> pixels;
  std::vector<tip_solver::Vector<2>> jacobian;
  // Pixels at body + step * ink, the ink (the model's step derivative)
  // anywhere in [0, 1].
  for (int i = 0; i < 50; ++i) {
    const double ink = std::fmod(0.37 * i, 1.0);
    pixels.push_back({0.0, 0.0, 0.8 - 0.45 * ink});
    jacobian.push_back(tip_solver::Vector<2>(0.3, ink));
  }
  double body = 0.0, step = 0.0;
  ASSERT_TRUE(tip_solver::StartingLevels<2>(pixels, jacobian, 1, &body, &step));
  EXPECT_NEAR(body, 0.8, 1e-6);  // Solve2 damps its diagonal by 1e-9
  EXPECT_NEAR(step, -0.45, 1e-6);
  // A shape that covers no pixel tells no step.
  for (auto& j : jacobian) j[1] = 0.0;
  EXPECT_FALSE(tip_solver::StartingLevels<2>(pixels, jacobian, 1, &body, &step));
}

TEST(TipFitSolver, AFitNeedsPixelsForEveryParameterAndABlur) {
  const int enough = tip_solver::kPixelsPerParameter * 8;
  EXPECT_EQ(tip_solver::CannotFit(enough, 8, 0.1, 0.1, "the tip"), "");
  EXPECT_EQ(tip_solver::CannotFit(enough - 1, 8, 0.1, 0.1, "the tip"),
            "too few pixels around the tip (" + std::to_string(enough - 1) + ")");
  EXPECT_EQ(tip_solver::CannotFit(enough, 8, 0.1, 0.0, "the tip"), "no blur");
  EXPECT_EQ(tip_solver::CannotFit(enough, 8, std::nan(""), 0.1, "the tip"), "no blur");
}

}  // namespace
}  // namespace brushlab::extraction
