#include "modeling/robust_fit.h"

#include <gtest/gtest.h>

#include <ceres/gradient_checker.h>

#include <algorithm>
#include <random>

#include "modeling/footprint_residual.h"
#include "modeling/synthetic.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

TEST(FootprintResidual, AnalyticJacobianMatchesNumerical) {
  std::mt19937_64& rng = test::Rng();
  std::normal_distribution<double> normal;
  const int p = 6;
  std::vector<double> phi(p);
  for (double& v : phi) v = normal(rng);
  std::array<double, 16> y, sigma;
  for (int c = 0; c < 16; ++c) {
    y[c] = normal(rng);
    sigma[c] = 0.1 + std::abs(normal(rng));
  }
  internal::FootprintResidual cost(phi, y, sigma);
  std::vector<std::vector<double>> a(16, std::vector<double>(p));
  std::vector<double*> blocks;
  for (auto& block : a) {
    for (double& v : block) v = normal(rng);
    blocks.push_back(block.data());
  }
  ceres::NumericDiffOptions numeric;
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(&cost, no_manifolds, numeric);
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(blocks.data(), 1e-9, &results)) << results.error_log;
}

TEST(RobustFit, ShrugsOffMisExtractedFootprints) {
  SyntheticModelOptions model_options;
  model_options.seed = test::Rng()();
  const FootprintModel truth = SynthesizeModel(model_options);
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(truth, &data);
  const FootprintData clean = data;
  const double sigma = 0.02;
  SynthesizeNoise(sigma, test::Rng()(), &data);
  // Five mis-extracted footprints: a tip found 2 mm off, a side vertex 1.5 mm.
  const std::vector<int> bad = {3, 40, 77, 101, 149};
  for (int k : bad) {
    data.coordinates_mm(k, 1) -= 2.0;
    data.coordinates_mm(k, 4) += 1.5;
  }
  RobustFitSummary summary;
  const FootprintModel robust =
      RobustFitFootprintModel(data, FitOptions(), RobustFitOptions(), &summary);
  ASSERT_TRUE(summary.IsUsable()) << summary.BriefReport();
  const FootprintModel ls = FitFootprintModel(data, FitOptions());
  // Compared by residuals against the truth, not by parameters.
  const double robust_error = Residuals(robust, clean).cwiseAbs().maxCoeff();
  const double ls_error = Residuals(ls, clean).cwiseAbs().maxCoeff();
  // Huber bounds an outlier's influence without removing it: better than
  // least squares, but only the redescending Cauchy loss gets close to the
  // noise level (below).
  EXPECT_LT(robust_error, 0.6 * ls_error) << summary.BriefReport();
  std::vector<int> found;
  for (const Outlier& o : summary.outliers) found.push_back(o.stroke);
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, bad) << summary.BriefReport();
  for (double s : summary.scale_mm) EXPECT_NEAR(s, sigma, 0.4 * sigma);

  RobustFitOptions cauchy;
  cauchy.loss = RobustLoss::kCauchy;
  RobustFitSummary cauchy_summary;
  const FootprintModel c = RobustFitFootprintModel(data, FitOptions(), cauchy, &cauchy_summary);
  EXPECT_LT(Residuals(c, clean).cwiseAbs().maxCoeff(), 0.06) << cauchy_summary.BriefReport();
  EXPECT_LT(Residuals(c, clean).cwiseAbs().maxCoeff(), 0.3 * ls_error);
  for (double s : cauchy_summary.scale_mm) EXPECT_NEAR(s, sigma, 0.3 * sigma);
  EXPECT_EQ(cauchy_summary.outliers.size(), bad.size());
}

TEST(RobustFit, CleanDataHasNoOutliers) {
  SyntheticModelOptions model_options;
  model_options.seed = test::Rng()();
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(SynthesizeModel(model_options), &data);
  SynthesizeNoise(0.02, test::Rng()(), &data);
  RobustFitSummary summary;
  RobustFitFootprintModel(data, FitOptions(), RobustFitOptions(), &summary);
  EXPECT_TRUE(summary.outliers.empty()) << summary.BriefReport();
  EXPECT_EQ(StringToRobustLoss("huber"), RobustLoss::kHuber);
}

}  // namespace
}  // namespace brushlab
