#include "modeling/footprint_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <random>

#include "datasets/error.h"
#include "datasets/model_file.h"
#include "modeling/synthetic.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

FootprintData NoisyGrid(const FootprintModel& truth, double sigma, int sessions = 1) {
  SyntheticGridOptions grid;
  grid.sessions = sessions;
  FootprintData data = SynthesizeGrid(grid);
  SynthesizeFootprints(truth, &data);
  SynthesizeNoise(sigma, test::Rng()(), &data);
  return data;
}

SyntheticModelOptions ModelOptions(int m, int n) {
  SyntheticModelOptions options;
  options.order_d = m;
  options.order_theta = n;
  options.seed = test::Rng()();
  return options;
}

class FitByOrder : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(FitByOrder, Nominal) {
  const auto [m, n] = GetParam();
  const FootprintModel truth = SynthesizeModel(ModelOptions(m, n));
  const FootprintData data = NoisyGrid(truth, 0.0);
  FitOptions options;
  options.order_d = m;
  options.order_theta = n;
  FitSummary summary;
  const FootprintModel fit = FitFootprintModel(data, options, &summary);
  EXPECT_TRUE(summary.IsUsable()) << summary.BriefReport();
  EXPECT_EQ(summary.rank, (m + 1) * (n + 1));
  EXPECT_LT(summary.total_rms_mm, 1e-12);
  EXPECT_LT((fit.coefficients() - truth.coefficients()).cwiseAbs().maxCoeff(), 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Orders, FitByOrder,
                         ::testing::Values(std::pair{0, 0}, std::pair{1, 1}, std::pair{3, 3},
                                           std::pair{2, 5}, std::pair{5, 2}, std::pair{6, 6}));

TEST(FootprintModel, NoiseStabilityStandardErrorsAndSigma) {
  const double sigma = 0.05;
  int within = 0, total = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const FootprintModel truth = SynthesizeModel(ModelOptions(3, 3));
    const FootprintData data = NoisyGrid(truth, sigma);
    FitSummary summary;
    const FootprintModel fit = FitFootprintModel(data, FitOptions(), &summary);
    ASSERT_TRUE(summary.IsUsable());
    EXPECT_NEAR(summary.total_rms_mm, sigma, 0.1 * sigma) << summary.BriefReport();
    for (double s : summary.sigma_mm) EXPECT_NEAR(s, sigma, 0.2 * sigma);
    const auto se = fit.CoefficientStandardErrors();
    const auto err = (fit.coefficients() - truth.coefficients()).cwiseAbs();
    within += static_cast<int>((err.array() <= 2.0 * se.array()).count());
    total += static_cast<int>(err.size());
  }
  const double fraction = static_cast<double>(within) / total;
  EXPECT_GT(fraction, 0.92) << within << " of " << total;
  EXPECT_LT(fraction, 0.98) << within << " of " << total;
}

TEST(FootprintModel, PredictionStandardErrorIsSigmaTimesRootLeverage) {
  const FootprintModel truth = SynthesizeModel(ModelOptions(3, 3));
  const FootprintData data = NoisyGrid(truth, 0.03);
  const FootprintModel fit = FitFootprintModel(data, FitOptions());
  EvaluateOptions options;
  options.standard_errors = true;
  const ModelPrediction p = fit.Evaluate(data.pressure_mm, data.inclination_deg, options);
  const Eigen::MatrixXd x =
      DesignMatrix(data.pressure_mm, data.inclination_deg, 3, 3, fit.pressure_range_mm(),
                   fit.inclination_range_deg());
  const Eigen::MatrixXd u = Eigen::JacobiSVD<Eigen::MatrixXd>(x, Eigen::ComputeThinU).matrixU();
  for (Eigen::Index k = 0; k < x.rows(); k += 7) {
    const double leverage = u.row(k).squaredNorm();
    for (int c = 0; c < 16; ++c) {
      EXPECT_NEAR(p.standard_error_mm(k, c), fit.sigma_mm()[c] * std::sqrt(leverage), 1e-12);
    }
  }
}

TEST(FootprintModel, AgreesWithNumpyLstsq) {
  const FootprintModel truth = SynthesizeModel(ModelOptions(3, 3));
  const FootprintData data = NoisyGrid(truth, 0.1, 2);
  test::TempDir dir;
  {
    std::ofstream out(dir.File("in.csv"));
    out << "pressure_mm,inclination_deg";
    for (const auto& name : ModelCoordinateNames()) out << "," << name;
    out << "\n" << std::setprecision(17);
    for (std::size_t k = 0; k < data.size(); ++k) {
      out << data.pressure_mm[k] << "," << data.inclination_deg[k];
      for (int c = 0; c < 16; ++c) out << "," << data.coordinates_mm(static_cast<Eigen::Index>(k), c);
      out << "\n";
    }
  }
  for (const auto& [m, n] : {std::pair{3, 3}, std::pair{5, 4}}) {
    std::string output;
    const std::string command = std::string(BRUSHLAB_PYTHON3) + " " + LSTSQ_SCRIPT + " " +
                                dir.File("in.csv") + " " + dir.File("out.txt") + " " +
                                std::to_string(m) + " " + std::to_string(n);
    ASSERT_EQ(test::RunCommand(command, &output), 0) << output;
    FitOptions options;
    options.order_d = m;
    options.order_theta = n;
    const FootprintModel fit = FitFootprintModel(data, options);
    std::ifstream in(dir.File("out.txt"));
    const int p = (m + 1) * (n + 1);
    for (int c = 0; c < 16; ++c) {
      for (int k = 0; k < p; ++k) {
        double reference = 0.0;
        ASSERT_TRUE(in >> reference);
        const double ours = fit.coefficients()(c, k);
        // Relative to the row's largest coefficient: tiny coefficients carry
        // absolute, not relative, rounding.
        const double row_scale = fit.coefficients().row(c).cwiseAbs().maxCoeff();
        EXPECT_NEAR(ours, reference, 1e-9 * row_scale) << "coordinate " << c << " term " << k;
      }
    }
  }
}

// Degree 6 in d and θ on millimetre/degree data (θ^6 ~ 1.6e10 unscaled):
// the scaled basis keeps the design matrix well conditioned.
TEST(FootprintModel, NumericalStabilityDegreeSixUnscaledUnits) {
  std::mt19937_64& rng = test::Rng();
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  // f(d, θ) = Σ c_ij d^i θ^j in raw units, each term O(1) at the range end.
  double c[7][7];
  for (int i = 0; i <= 6; ++i) {
    for (int j = 0; j <= 6; ++j) c[i][j] = uniform(rng) / (std::pow(15.0, i) * std::pow(50.0, j));
  }
  auto truth = [&](double d, double t) {
    double f = 0.0;
    for (int i = 0; i <= 6; ++i) {
      for (int j = 0; j <= 6; ++j) f += c[i][j] * std::pow(d, i) * std::pow(t, j);
    }
    return f;
  };
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  for (std::size_t k = 0; k < data.size(); ++k) {
    const double f = truth(data.pressure_mm[k], data.inclination_deg[k]);
    for (int r = 0; r < 16; ++r) data.coordinates_mm(static_cast<Eigen::Index>(k), r) = f * (r + 1);
  }
  FitOptions options;
  options.order_d = 6;
  options.order_theta = 6;
  FitSummary summary;
  const FootprintModel fit = FitFootprintModel(data, options, &summary);
  EXPECT_EQ(summary.rank, 49);
  EXPECT_LT(summary.condition_number, 1e4) << summary.BriefReport();
  std::uniform_real_distribution<double> d(1.0, 15.0), t(5.0, 50.0);
  std::vector<double> qd, qt;
  for (int k = 0; k < 200; ++k) {
    qd.push_back(d(rng));
    qt.push_back(t(rng));
  }
  const ModelPrediction p = fit.Evaluate(qd, qt);
  for (int k = 0; k < 200; ++k) {
    const double f = truth(qd[k], qt[k]);
    for (int r = 0; r < 16; ++r) EXPECT_NEAR(p.coordinates_mm(k, r), f * (r + 1), 1e-10 * 16);
  }
}

TEST(FootprintModel, AnalyticDerivativesMatchFiniteDifferences) {
  const FootprintModel truth = SynthesizeModel(ModelOptions(4, 3));
  std::mt19937_64& rng = test::Rng();
  // Inside and outside the training range.
  std::uniform_real_distribution<double> d(0.0, 18.0), t(0.0, 60.0);
  std::vector<double> qd, qt;
  for (int k = 0; k < 50; ++k) {
    qd.push_back(d(rng));
    qt.push_back(t(rng));
  }
  const ModelPrediction p = truth.Evaluate(qd, qt);
  const double h = 1e-5;
  for (int k = 0; k < 50; ++k) {
    const auto plus_d = truth.Evaluate({qd[k] + h}, {qt[k]}).coordinates_mm;
    const auto minus_d = truth.Evaluate({qd[k] - h}, {qt[k]}).coordinates_mm;
    const auto plus_t = truth.Evaluate({qd[k]}, {qt[k] + h}).coordinates_mm;
    const auto minus_t = truth.Evaluate({qd[k]}, {qt[k] - h}).coordinates_mm;
    for (int c = 0; c < 16; ++c) {
      const double fd_d = (plus_d(0, c) - minus_d(0, c)) / (2 * h);
      const double fd_t = (plus_t(0, c) - minus_t(0, c)) / (2 * h);
      EXPECT_NEAR(p.d_by_pressure(k, c), fd_d, 1e-6 * (1 + std::abs(fd_d)));
      EXPECT_NEAR(p.d_by_inclination(k, c), fd_t, 1e-6 * (1 + std::abs(fd_t)));
    }
  }
}

TEST(FootprintModel, FlagsQueriesOutsideTheTrainingRange) {
  const FootprintModel truth = SynthesizeModel(ModelOptions(3, 3));
  const ModelPrediction p = truth.Evaluate({1.0, 15.0, 0.5, 8.0, 16.0}, {5.0, 50.0, 20.0, 55.0, 4.0});
  EXPECT_THAT(p.out_of_range, ::testing::ElementsAre(false, false, true, true, true));
  EXPECT_EQ(p.NumOutOfRange(), 3u);
  EXPECT_THROW(truth.Evaluate({std::nan("")}, {5.0}), Error);
  EXPECT_THROW(truth.Evaluate({1.0, 2.0}, {5.0}), Error);
}

// A large batch is shared between threads; it must equal the same points
// evaluated in small batches (one thread), bit for bit, and flag the same
// extrapolations.
TEST(FootprintModel, LargeBatchesEqualSmallOnes) {
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(SynthesizeModel(ModelOptions(3, 3)), &data);
  SynthesizeNoise(0.02, test::Rng()(), &data);
  const FootprintModel model = FitFootprintModel(data, FitOptions());
  std::uniform_real_distribution<double> d(0.0, 16.0), t(4.0, 52.0);
  std::vector<double> qd(100000), qt(100000);
  for (std::size_t k = 0; k < qd.size(); ++k) {
    qd[k] = d(test::Rng());
    qt[k] = t(test::Rng());
  }
  EvaluateOptions options;
  options.standard_errors = true;
  const ModelPrediction all = model.Evaluate(qd, qt, options);
  for (std::size_t begin = 0; begin < qd.size(); begin += 25000) {
    const std::vector<double> bd(qd.begin() + begin, qd.begin() + begin + 1000);
    const std::vector<double> bt(qt.begin() + begin, qt.begin() + begin + 1000);
    const ModelPrediction part = model.Evaluate(bd, bt, options);
    const Eigen::Index row = static_cast<Eigen::Index>(begin);
    EXPECT_EQ(part.coordinates_mm, all.coordinates_mm.middleRows(row, 1000));
    EXPECT_EQ(part.d_by_pressure, all.d_by_pressure.middleRows(row, 1000));
    EXPECT_EQ(part.d_by_inclination, all.d_by_inclination.middleRows(row, 1000));
    EXPECT_EQ(part.standard_error_mm, all.standard_error_mm.middleRows(row, 1000));
    EXPECT_TRUE(std::equal(part.out_of_range.begin(), part.out_of_range.end(),
                           all.out_of_range.begin() + static_cast<std::ptrdiff_t>(begin)));
  }
  EXPECT_GT(all.NumOutOfRange(), 5000u);
  qd[77777] = std::nan("");
  EXPECT_THROW(model.Evaluate(qd, qt, options), Error);
}

TEST(FootprintModel, RefusesRankDeficientFits) {
  const FootprintModel truth = SynthesizeModel(ModelOptions(3, 3));
  SyntheticGridOptions one_inclination;
  one_inclination.inclinations_deg = {20.0};
  FootprintData data = SynthesizeGrid(one_inclination);
  SynthesizeFootprints(truth, &data);
  try {
    FitFootprintModel(data, FitOptions());
    FAIL() << "a single inclination was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("< p = 16"));
    EXPECT_THAT(e.what(), HasSubstr("rank 4 < p"));
    EXPECT_THAT(e.what(), HasSubstr("1 distinct inclination"));
    EXPECT_THAT(e.what(), HasSubstr("add strokes at more inclinations"));
  }
  // 3 × 3 distinct points repeated: duplicates add nothing.
  SyntheticGridOptions small;
  small.inclinations_deg = {5, 25, 50};
  small.pressures_mm = {1, 8, 15};
  small.sessions = 10;
  data = SynthesizeGrid(small);
  SynthesizeFootprints(truth, &data);
  try {
    FitFootprintModel(data, FitOptions());
    FAIL() << "9 distinct points for 16 coefficients were accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("rank 9 < p = 16"));
    EXPECT_THAT(e.what(), HasSubstr("9 distinct (d, θ) pair(s)"));
  }
  // Fewer footprints than coefficients.
  data = data.Subset({0, 1, 2});
  EXPECT_THROW(FitFootprintModel(data, FitOptions()), Error);
}

TEST(FootprintModel, RefusesBadInput) {
  const FootprintModel truth = SynthesizeModel(ModelOptions(3, 3));
  FootprintData data = NoisyGrid(truth, 0.01);
  EXPECT_THROW(FitFootprintModel(FootprintData(), FitOptions()), Error);
  FootprintData nan = data;
  nan.coordinates_mm(7, 3) = std::nan("");
  try {
    FitFootprintModel(nan, FitOptions());
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("stroke 7"));
  }
  FootprintData inf = data;
  inf.inclination_deg[3] = INFINITY;
  EXPECT_THROW(FitFootprintModel(inf, FitOptions()), Error);
  FitOptions bad;
  bad.order_d = -1;
  EXPECT_THROW(FitFootprintModel(data, bad), Error);
}

}  // namespace
}  // namespace brushlab
