#include "modeling/model_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>

#include "datasets/error.h"
#include "datasets/h5.h"
#include "modeling/synthetic.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

FootprintData NoisyGrid(const FootprintModel& truth, double sigma) {
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(truth, &data);
  SynthesizeNoise(sigma, test::Rng()(), &data);
  return data;
}

struct Fitted {
  FootprintData data;
  FootprintModel model;
  FitSummary summary;
};

Fitted FitOrder32() {
  SyntheticModelOptions truth;
  truth.order_theta = 2;
  truth.seed = test::Rng()();
  Fitted f;
  f.data = NoisyGrid(SynthesizeModel(truth), 0.02);
  FitOptions options;
  options.order_theta = 2;
  f.model = FitFootprintModel(f.data, options, &f.summary);
  return f;
}

TEST(ModelIo, RoundTripsThroughAModelFile) {
  const Fitted fit = FitOrder32();
  test::TempDir dir;
  const std::string path = dir.File("model.h5");
  WriteModelFile(path, MakeModelFileData(fit.model, fit.summary));
  const ModelFileData read = ReadModelFile(path);
  EXPECT_EQ(read.rank, 12);
  EXPECT_EQ(read.footprints, 150);
  EXPECT_EQ(read.fit_method, "least_squares");
  const FootprintModel back = ModelFromFileData(read);
  ASSERT_TRUE(back.HasStandardErrors());
  EvaluateOptions eval;
  eval.standard_errors = true;
  const auto a = fit.model.Evaluate({3.3, 7.0}, {12.0, 60.0}, eval);
  const auto b = back.Evaluate({3.3, 7.0}, {12.0, 60.0}, eval);
  EXPECT_EQ(a.coordinates_mm, b.coordinates_mm);
  EXPECT_EQ(a.standard_error_mm, b.standard_error_mm);

  // A file from a newer brushlab is refused.
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    file.SetAttribute("schema_version", static_cast<std::int64_t>(99));
  }
  try {
    ReadModelFile(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("newer"));
  }
}

// The file's figures against an independent least-squares computation on
// the same data: normal equations of the scaled design matrix for the
// covariance, residuals for sigma and RMS, se = sigma sqrt(diag(cov)).
TEST(ModelIo, FiguresAreThoseOfTheLeastSquaresFit) {
  const Fitted fit = FitOrder32();
  const ModelFileData file = MakeModelFileData(fit.model, fit.summary, "huber");
  EXPECT_EQ(file.fit_method, "huber");
  EXPECT_EQ(file.order_d, 3);
  EXPECT_EQ(file.order_theta, 2);
  EXPECT_EQ(file.pressure_min_mm, 1.0);
  EXPECT_EQ(file.pressure_max_mm, 15.0);
  EXPECT_EQ(file.inclination_min_deg, 5.0);
  EXPECT_EQ(file.inclination_max_deg, 50.0);
  const Eigen::MatrixXd x = DesignMatrix(fit.data.pressure_mm, fit.data.inclination_deg, 3, 2,
                                         {1.0, 15.0}, {5.0, 50.0});
  const int n = static_cast<int>(x.rows()), p = static_cast<int>(x.cols());
  ASSERT_EQ(p, 12);
  const Eigen::MatrixXd xtx_inv = (x.transpose() * x).inverse();
  const Eigen::MatrixXd y = fit.data.coordinates_mm;
  const Eigen::MatrixXd coefficients = xtx_inv * x.transpose() * y;  // (P, 16)
  const Eigen::MatrixXd residuals = y - x * coefficients;
  ASSERT_EQ(file.coefficients.size(), 16u * p);
  ASSERT_EQ(file.covariance_unscaled.size(), static_cast<std::size_t>(p * p));
  ASSERT_EQ(file.sigma_mm.size(), 16u);
  ASSERT_EQ(file.rms_mm.size(), 16u);
  ASSERT_EQ(file.coefficient_standard_errors_mm.size(), 16u * p);
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < p; ++j) {
      EXPECT_NEAR(file.covariance_unscaled[i * p + j], xtx_inv(i, j), 1e-8 * (1 + std::abs(xtx_inv(i, j))));
    }
  }
  for (int r = 0; r < 16; ++r) {
    const double rss = residuals.col(r).squaredNorm();
    const double sigma = std::sqrt(rss / (n - p));
    EXPECT_NEAR(file.sigma_mm[r], sigma, 1e-9);
    EXPECT_NEAR(file.rms_mm[r], std::sqrt(rss / n), 1e-9);
    for (int c = 0; c < p; ++c) {
      // Row-major (16, P).
      EXPECT_NEAR(file.coefficients[r * p + c], coefficients(c, r), 1e-8);
      EXPECT_NEAR(file.coefficient_standard_errors_mm[r * p + c], sigma * std::sqrt(xtx_inv(c, c)), 1e-9);
    }
  }
}

TEST(ModelIo, AModelWithoutStandardErrorsStoresNone) {
  SyntheticModelOptions options;
  const FootprintModel bare = SynthesizeModel(options);
  ASSERT_FALSE(bare.HasStandardErrors());
  const ModelFileData file = MakeModelFileData(bare, FitSummary());
  EXPECT_TRUE(file.sigma_mm.empty());
  EXPECT_TRUE(file.covariance_unscaled.empty());
  EXPECT_TRUE(file.coefficient_standard_errors_mm.empty());
  EXPECT_FALSE(ModelFromFileData(file).HasStandardErrors());
  EXPECT_EQ(ModelFromFileData(file).coefficients(), bare.coefficients());
}

TEST(ModelIo, CrossValidationRowsAndOutliersByTheirSessionsId) {
  ModelFileData file;
  CrossValidationSummary cv;
  cv.method = CrossValidationMethod::kLeaveOneSessionOut;
  cv.folds = 3;
  cv.scores = {{1, 1, true, 0.30, 0.02}, {2, 2, true, 0.10, 0.01}, {3, 3, false, 0.12, 0.03}};
  file.cross_validation.push_back({9, 9, 9.0, 9.0});
  AddCrossValidation(cv, &file);
  EXPECT_EQ(file.cv_method, "loso");
  EXPECT_EQ(file.cv_folds, 3);
  ASSERT_EQ(file.cross_validation.size(), 3u);
  EXPECT_EQ(file.cross_validation[1].order_d, 2);
  EXPECT_EQ(file.cross_validation[1].order_theta, 2);
  EXPECT_EQ(file.cross_validation[1].rms_mm, 0.10);
  EXPECT_EQ(file.cross_validation[2].standard_error_mm, 0.03);

  const std::vector<TrainingSession> sessions = {{"s-a", "", "a.h5", 150}, {"s-b", "", "b.h5", 150}};
  Outlier in_b;
  in_b.session = 1;
  in_b.stroke = 17;
  in_b.rms_residual_mm = 0.8;
  in_b.standardized = 6.5;
  Outlier unknown;
  unknown.session = 5;
  unknown.stroke = 3;
  AddOutliers({in_b, unknown}, sessions, &file);
  ASSERT_EQ(file.outliers.size(), 2u);
  EXPECT_EQ(file.outliers[0].session_id, "s-b");
  EXPECT_EQ(file.outliers[0].stroke, 17);
  EXPECT_EQ(file.outliers[0].rms_residual_mm, 0.8);
  EXPECT_EQ(file.outliers[0].standardized, 6.5);
  // A session index the training set does not have names no session.
  EXPECT_EQ(file.outliers[1].session_id, "");
  EXPECT_EQ(file.outliers[1].stroke, 3);
}

}  // namespace
}  // namespace brushlab
