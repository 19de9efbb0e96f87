#include "modeling/model_selection.h"

#include <gtest/gtest.h>

#include "datasets/error.h"
#include "modeling/synthetic.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

FootprintData Data(int m, int n, double sigma, int sessions) {
  SyntheticModelOptions model;
  model.order_d = m;
  model.order_theta = n;
  model.seed = test::Rng()();
  SyntheticGridOptions grid;
  grid.sessions = sessions;
  FootprintData data = SynthesizeGrid(grid);
  SynthesizeFootprints(SynthesizeModel(model), &data);
  SynthesizeNoise(sigma, test::Rng()(), &data);
  return data;
}

TEST(CrossValidation, KFoldPicksTheTrueOrder) {
  const FootprintData data = Data(2, 3, 0.005, 1);
  CrossValidationOptions options;
  options.seed = test::Rng()();
  const CrossValidationSummary cv = CrossValidateOrders(data, options);
  ASSERT_TRUE(cv.IsUsable()) << cv.BriefReport();
  EXPECT_EQ(cv.scores.size(), 25u);
  const OrderScore& chosen = cv.scores[static_cast<std::size_t>(cv.chosen)];
  EXPECT_EQ(chosen.order_d, 2) << cv.BriefReport();
  EXPECT_EQ(chosen.order_theta, 3) << cv.BriefReport();
  EXPECT_NEAR(chosen.rms_mm, 0.005, 0.002);
}

TEST(CrossValidation, LeaveOneSessionOut) {
  const FootprintData data = Data(3, 2, 0.01, 3);
  CrossValidationOptions options;
  options.method = CrossValidationMethod::kLeaveOneSessionOut;
  const CrossValidationSummary cv = CrossValidateOrders(data, options);
  ASSERT_TRUE(cv.IsUsable());
  EXPECT_EQ(cv.folds, 3);
  const OrderScore& chosen = cv.scores[static_cast<std::size_t>(cv.chosen)];
  EXPECT_EQ(chosen.order_d, 3) << cv.BriefReport();
  EXPECT_EQ(chosen.order_theta, 2) << cv.BriefReport();
  // One session cannot be left out.
  EXPECT_THROW(CrossValidateOrders(Data(3, 2, 0.01, 1), options), Error);
}

TEST(CrossValidation, RejectsBadOptions) {
  CrossValidationOptions options;
  options.folds = 1;
  EXPECT_THROW(options.Check(), Error);
  EXPECT_EQ(StringToCrossValidationMethod("loso"), CrossValidationMethod::kLeaveOneSessionOut);
  EXPECT_THROW(StringToCrossValidationMethod("bogus"), Error);
}

}  // namespace
}  // namespace brushlab
