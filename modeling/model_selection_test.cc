#include "modeling/model_selection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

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

// Cross-validation the plain way: every fold fitted from its footprints and
// scored on the held-out ones, with the fold assignment CrossValidateOrders
// documents (k-fold: a seeded shuffle dealt round-robin; loso: sessions).
std::vector<double> BruteForceRms(const FootprintData& data, const CrossValidationOptions& o,
                                  const std::vector<std::pair<int, int>>& orders) {
  const std::size_t n = data.size();
  std::vector<int> fold(n);
  int folds = o.folds;
  if (o.method == CrossValidationMethod::kLeaveOneSessionOut) {
    folds = *std::max_element(data.session.begin(), data.session.end()) + 1;
    fold = data.session;
  } else {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(o.seed);
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t r = 0; r < n; ++r) fold[order[r]] = static_cast<int>(r % folds);
  }
  std::vector<double> rms;
  for (const auto& [m, t] : orders) {
    double sum = 0.0;
    for (int f = 0; f < folds; ++f) {
      std::vector<std::size_t> in, out;
      for (std::size_t k = 0; k < n; ++k) (fold[k] == f ? out : in).push_back(k);
      FitOptions fit;
      fit.order_d = m;
      fit.order_theta = t;
      const FootprintModel model = FitFootprintModel(data.Subset(in), fit);
      const CoordinateMatrix e = Residuals(model, data.Subset(out));
      sum += e.squaredNorm() / static_cast<double>(e.size());
    }
    rms.push_back(std::sqrt(sum / folds));
  }
  return rms;
}

TEST(CrossValidation, EqualsFittingEveryFoldFromItsFootprints) {
  // Three sessions of the grid (repeated points) plus scattered points.
  FootprintData data = Data(3, 3, 0.02, 3);
  std::mt19937_64& rng = test::Rng();
  std::uniform_real_distribution<double> d(1.0, 15.0), t(5.0, 50.0);
  FootprintData extra;
  for (int k = 0; k < 40; ++k) {
    extra.pressure_mm.push_back(d(rng));
    extra.inclination_deg.push_back(t(rng));
    extra.session.push_back(k % 3);
    extra.stroke.push_back(1000 + k);
  }
  extra.coordinates_mm = CoordinateMatrix::Random(40, 16);
  const std::size_t n0 = data.size();
  data.pressure_mm.insert(data.pressure_mm.end(), extra.pressure_mm.begin(), extra.pressure_mm.end());
  data.inclination_deg.insert(data.inclination_deg.end(), extra.inclination_deg.begin(),
                              extra.inclination_deg.end());
  data.session.insert(data.session.end(), extra.session.begin(), extra.session.end());
  data.stroke.insert(data.stroke.end(), extra.stroke.begin(), extra.stroke.end());
  data.coordinates_mm.conservativeResize(static_cast<Eigen::Index>(n0 + 40), 16);
  data.coordinates_mm.bottomRows(40) = extra.coordinates_mm;
  for (CrossValidationMethod method :
       {CrossValidationMethod::kKFold, CrossValidationMethod::kLeaveOneSessionOut}) {
    CrossValidationOptions options;
    options.method = method;
    options.seed = test::Rng()();
    const CrossValidationSummary cv = CrossValidateOrders(data, options);
    std::vector<std::pair<int, int>> orders;
    for (const OrderScore& s : cv.scores) orders.emplace_back(s.order_d, s.order_theta);
    const std::vector<double> want = BruteForceRms(data, options, orders);
    ASSERT_EQ(want.size(), cv.scores.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      ASSERT_TRUE(cv.scores[i].feasible);
      EXPECT_NEAR(cv.scores[i].rms_mm, want[i], 1e-9 * want[i])
          << CrossValidationMethodToString(method) << " (" << orders[i].first << ", "
          << orders[i].second << ")";
    }
  }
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
