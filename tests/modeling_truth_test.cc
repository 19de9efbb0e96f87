// The footprint model against the virtual robot's true brush, which is no
// polynomial: the model has a real error of its own, and cross-validation
// must pick an order that does not overfit the measurement noise.

#include <gtest/gtest.h>

#include <random>

#include "modeling/footprint_model.h"
#include "modeling/model_selection.h"
#include "modeling/synthetic.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// RMS error against the truth at random (d, θ) inside the training range.
double TrueRmsError(const FootprintModel& model, const std::string& brush) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(1.0, 15.0), t(5.0, 50.0);
  FootprintData points;
  for (int k = 0; k < 400; ++k) {
    points.pressure_mm.push_back(d(rng));
    points.inclination_deg.push_back(t(rng));
  }
  points.coordinates_mm.setZero(400, 16);
  test::SynthesizeVirtualBrush(brush, &points);
  const CoordinateMatrix e = Residuals(model, points);
  return std::sqrt(e.squaredNorm() / static_cast<double>(e.size()));
}

FootprintModel Fit(const FootprintData& data, int m, int n) {
  FitOptions options;
  options.order_d = m;
  options.order_theta = n;
  return FitFootprintModel(data, options);
}

class VirtualBrush : public ::testing::TestWithParam<std::string> {};

TEST_P(VirtualBrush, CrossValidationDoesNotOverfit) {
  const std::string brush = GetParam();
  const Plan plan = test::DefaultPlan();
  FootprintData data = test::PlanPoints(plan);
  test::SynthesizeVirtualBrush(brush, &data);
  // Extraction noise of a good photo.
  SynthesizeNoise(0.03, test::Rng()(), &data);

  CrossValidationOptions options;
  options.seed = test::Rng()();
  const CrossValidationSummary cv = CrossValidateOrders(data, options);
  ASSERT_TRUE(cv.IsUsable());
  const OrderScore& chosen = cv.scores[static_cast<std::size_t>(cv.chosen)];
  const OrderScore& best = cv.scores[static_cast<std::size_t>(cv.best)];
  const int chosen_terms = (chosen.order_d + 1) * (chosen.order_theta + 1);
  EXPECT_LE(chosen_terms, (best.order_d + 1) * (best.order_theta + 1));
  EXPECT_LT(chosen_terms, 36) << cv.BriefReport();

  // Against the truth, off the grid: the chosen order is as good as the
  // richest one (which fits the noise) to within 20 %, and much better
  // than an underfit plane.
  const double e_chosen = TrueRmsError(Fit(data, chosen.order_d, chosen.order_theta), brush);
  const double e_rich = TrueRmsError(Fit(data, 5, 5), brush);
  const double e_plane = TrueRmsError(Fit(data, 1, 1), brush);
  EXPECT_LT(e_chosen, 1.2 * e_rich) << cv.BriefReport();
  EXPECT_LT(e_chosen, 0.5 * e_plane) << cv.BriefReport();
  // The CV estimate is honest: the held-out RMS is the noise plus model error.
  EXPECT_GT(chosen.rms_mm, 0.025);
  EXPECT_LT(chosen.rms_mm, 0.03 + 2 * e_chosen + 0.02);
  RecordProperty("chosen", cv.BriefReport());
  std::cout << brush << ": " << cv.BriefReport() << "; true RMS error chosen " << e_chosen
            << " mm, (5,5) " << e_rich << " mm, (1,1) " << e_plane << " mm\n";
}

INSTANTIATE_TEST_SUITE_P(Shipped, VirtualBrush, ::testing::Values("fresh", "worn"));

TEST(VirtualBrush, LeaveOneSessionOut) {
  const Plan plan = test::DefaultPlan();
  FootprintData all;
  for (int s = 0; s < 3; ++s) {
    FootprintData data = test::PlanPoints(plan);
    test::SynthesizeVirtualBrush("fresh", &data);
    SynthesizeNoise(0.03, test::Rng()(), &data);
    for (int& v : data.session) v = s;
    if (s == 0) {
      all = data;
      continue;
    }
    const std::size_t n0 = all.size();
    all.pressure_mm.insert(all.pressure_mm.end(), data.pressure_mm.begin(), data.pressure_mm.end());
    all.inclination_deg.insert(all.inclination_deg.end(), data.inclination_deg.begin(),
                               data.inclination_deg.end());
    all.session.insert(all.session.end(), data.session.begin(), data.session.end());
    all.stroke.insert(all.stroke.end(), data.stroke.begin(), data.stroke.end());
    all.coordinates_mm.conservativeResize(static_cast<Eigen::Index>(n0 + data.size()), 16);
    all.coordinates_mm.bottomRows(static_cast<Eigen::Index>(data.size())) = data.coordinates_mm;
  }
  CrossValidationOptions options;
  options.method = CrossValidationMethod::kLeaveOneSessionOut;
  const CrossValidationSummary cv = CrossValidateOrders(all, options);
  ASSERT_TRUE(cv.IsUsable());
  EXPECT_EQ(cv.folds, 3);
  const OrderScore& chosen = cv.scores[static_cast<std::size_t>(cv.chosen)];
  const double e_chosen = TrueRmsError(Fit(all, chosen.order_d, chosen.order_theta), "fresh");
  const double e_rich = TrueRmsError(Fit(all, 5, 5), "fresh");
  EXPECT_LT(e_chosen, 1.2 * e_rich) << cv.BriefReport();
  std::cout << "loso: " << cv.BriefReport() << "; true RMS error " << e_chosen << " mm\n";
}

}  // namespace
}  // namespace brushlab
