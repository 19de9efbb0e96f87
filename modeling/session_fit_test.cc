#include "modeling/session_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "datasets/error.h"
#include "modeling/model_io.h"
#include "modeling/synthetic.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

// Two sessions of the default grid from a known model of order (2, 1),
// with noise of sigma 0.02 mm.
struct Truth {
  FootprintModel model;
  TrainingSet set;
};

Truth TwoSessions(int order_d = 2, int order_theta = 1, double sigma_mm = 0.02) {
  SyntheticModelOptions options;
  options.order_d = order_d;
  options.order_theta = order_theta;
  options.seed = test::Rng()();
  Truth t;
  t.model = SynthesizeModel(options);
  SyntheticGridOptions grid;
  grid.sessions = 2;
  t.set.data = SynthesizeGrid(grid);
  SynthesizeFootprints(t.model, &t.set.data);
  SynthesizeNoise(sigma_mm, test::Rng()(), &t.set.data);
  t.set.sessions = {{"session-a", std::string(64, 'a'), "a.h5", 150},
                    {"session-b", std::string(64, 'b'), "b.h5", 150}};
  t.set.brush = "fresh";
  t.set.changed_content_accepted = {"a.h5: changed", "b.h5: changed too"};
  return t;
}

// The fitted model's predictions against the known model's on the grid.
double WorstErrorMm(const FootprintModel& fit, const FootprintModel& truth) {
  FootprintData grid = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(truth, &grid);
  return Residuals(fit, grid).cwiseAbs().maxCoeff();
}

TEST(SessionFit, LeastSquaresRecoversTheKnownModelAndRecordsTheTrainingSet) {
  const Truth t = TwoSessions(2, 1, 0.0);
  SessionFitOptions options;
  options.order_d = 2;
  options.order_theta = 1;
  options.notes = "bench 3";
  const SessionFit fit = FitTrainingSet(t.set, options);
  EXPECT_FALSE(fit.cv.has_value());
  EXPECT_EQ(fit.file.fit_method, "least_squares");
  EXPECT_EQ(fit.file.order_d, 2);
  EXPECT_EQ(fit.file.order_theta, 1);
  EXPECT_LT(WorstErrorMm(ModelFromFileData(fit.file), t.model), 1e-9);
  EXPECT_EQ(fit.file.footprints, 300);
  ASSERT_EQ(fit.file.training.size(), 2u);
  EXPECT_EQ(fit.file.training[1].session_id, "session-b");
  EXPECT_EQ(fit.file.training[1].content_sha256, std::string(64, 'b'));
  EXPECT_EQ(fit.file.brush, "fresh");
  EXPECT_EQ(fit.file.notes, "bench 3");
  EXPECT_EQ(fit.file.changed_content_accepted, "a.h5: changed\nb.h5: changed too");
  EXPECT_TRUE(fit.file.outliers.empty());
  EXPECT_EQ(fit.BriefReport(), fit.summary.BriefReport() + "; " + fit.offset.BriefReport());
}

// Automatic order by cross-validation: the known order (2, 1) fits within
// noise; the one-standard-error rule picks no order below it (which would
// leave the true terms out) and the CV curve goes into the file.
TEST(SessionFit, AutoOrderPicksAnOrderThatHoldsTheTruth) {
  const Truth t = TwoSessions(2, 1, 0.02);
  SessionFitOptions options;
  options.auto_order = true;
  options.cv.max_order = 3;
  const SessionFit fit = FitTrainingSet(t.set, options);
  ASSERT_TRUE(fit.cv.has_value());
  EXPECT_GE(fit.file.order_d, 2);
  EXPECT_GE(fit.file.order_theta, 1);
  EXPECT_LT(WorstErrorMm(ModelFromFileData(fit.file), t.model), 0.05);
  EXPECT_EQ(fit.file.cv_method, "kfold");
  EXPECT_EQ(fit.file.cv_folds, 5);
  // Every (m, n) with 1 <= m, n <= 3.
  EXPECT_EQ(fit.file.cross_validation.size(), 9u);
}

// Mis-extracted footprints in session b: a robust fit lists them by that
// session's id and stroke.
TEST(SessionFit, RobustFitNamesTheOutliersBySessionAndStroke) {
  Truth t = TwoSessions(3, 3, 0.02);
  const std::vector<int> bad = {10, 90};
  for (int k : bad) {
    const Eigen::Index row = 150 + k;
    t.set.data.coordinates_mm(row, 1) -= 2.0;
    t.set.data.coordinates_mm(row, 4) += 1.5;
  }
  SessionFitOptions options;
  options.loss = RobustLoss::kCauchy;
  const SessionFit fit = FitTrainingSet(t.set, options);
  EXPECT_EQ(fit.file.fit_method, "cauchy");
  EXPECT_LT(WorstErrorMm(ModelFromFileData(fit.file), t.model), 0.06);
  std::vector<int> strokes;
  for (const ModelFileData::OutlierRow& o : fit.file.outliers) {
    EXPECT_EQ(o.session_id, "session-b");
    strokes.push_back(static_cast<int>(o.stroke));
  }
  std::sort(strokes.begin(), strokes.end());
  EXPECT_EQ(strokes, bad);
  EXPECT_EQ(fit.BriefReport(), fit.robust.BriefReport() + "; " + fit.offset.BriefReport());
}

TEST(SessionFit, BadOptionsAndDataAreRefused) {
  const Truth t = TwoSessions();
  SessionFitOptions negative;
  negative.order_d = -1;
  EXPECT_THROW(FitTrainingSet(t.set, negative), Error);
  SessionFitOptions one_fold;
  one_fold.cross_validate = true;
  one_fold.cv.folds = 1;
  EXPECT_THROW(FitTrainingSet(t.set, one_fold), Error);
  // 150 footprints of 10 inclinations cannot carry θ to the 12th power.
  SessionFitOptions too_high;
  too_high.order_theta = 12;
  try {
    FitTrainingSet(t.set, too_high);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("rank"));
  }
}

}  // namespace
}  // namespace brushlab
