#include "modeling/synthetic.h"

#include <gtest/gtest.h>

#include <cmath>

#include "datasets/error.h"

namespace brushlab {
namespace {

TEST(SynthesizeGrid, EveryInclinationTimesEveryPressurePerSession) {
  SyntheticGridOptions options;
  options.inclinations_deg = {5, 10};
  options.pressures_mm = {1, 2, 3};
  options.sessions = 2;
  const FootprintData data = SynthesizeGrid(options);
  ASSERT_EQ(data.size(), 12u);
  EXPECT_EQ(data.coordinates_mm.rows(), 12);
  EXPECT_TRUE((data.coordinates_mm.array() == 0.0).all());
  // Inclination-major, as a session's plan; strokes count per session.
  const double theta[] = {5, 5, 5, 10, 10, 10};
  const double d[] = {1, 2, 3, 1, 2, 3};
  for (std::size_t k = 0; k < 12; ++k) {
    EXPECT_EQ(data.inclination_deg[k], theta[k % 6]);
    EXPECT_EQ(data.pressure_mm[k], d[k % 6]);
    EXPECT_EQ(data.session[k], static_cast<int>(k / 6));
    EXPECT_EQ(data.stroke[k], static_cast<int>(k % 6));
  }
  EXPECT_NO_THROW(data.Check());
}

// The footprints are the polynomial of the model's coefficients in the
// scaled variables (footprint_model.h), evaluated here term by term.
TEST(SynthesizeFootprints, AreThePolynomialOfTheCoefficients) {
  SyntheticModelOptions options;
  options.order_d = 2;
  options.order_theta = 3;
  options.seed = 7;
  const FootprintModel model = SynthesizeModel(options);
  ASSERT_EQ(model.num_terms(), 12);
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(model, &data);
  for (std::size_t k = 0; k < data.size(); k += 17) {
    const double sd = 2.0 * (data.pressure_mm[k] - 1.0) / 14.0 - 1.0;
    const double st = 2.0 * (data.inclination_deg[k] - 5.0) / 45.0 - 1.0;
    for (int r = 0; r < 16; ++r) {
      double f = 0.0;
      for (int i = 0; i <= 2; ++i) {
        for (int j = 0; j <= 3; ++j) f += model.coefficients()(r, i * 4 + j) * std::pow(sd, i) * std::pow(st, j);
      }
      EXPECT_NEAR(data.coordinates_mm(static_cast<Eigen::Index>(k), r), f, 1e-12);
    }
  }
}

// On average over the grid the footprint is a droplet: the tip (vertex 1)
// trails at the most negative v, vertex 5 leads, vertices 2-4 lie left of
// travel and 6-8 right; it is wider at the grid's far corner than at its
// near one.
TEST(SynthesizeModel, IsADropletThatGrowsWithPressureAndInclination) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    SyntheticModelOptions options;
    options.seed = seed;
    const FootprintModel model = SynthesizeModel(options);
    FootprintData data = SynthesizeGrid(SyntheticGridOptions());
    SynthesizeFootprints(model, &data);
    const Eigen::Matrix<double, 1, 16> mean = data.coordinates_mm.colwise().mean();
    for (int k = 1; k < 8; ++k) EXPECT_LT(mean(1), mean(2 * k + 1)) << "seed " << seed << " vertex " << k + 1;
    for (int k = 0; k < 8; ++k) {
      if (k != 4) EXPECT_GT(mean(9), mean(2 * k + 1)) << "seed " << seed << " vertex " << k + 1;
    }
    for (int k = 1; k <= 3; ++k) EXPECT_LT(mean(2 * k), 0.0) << "seed " << seed;
    for (int k = 5; k <= 7; ++k) EXPECT_GT(mean(2 * k), 0.0) << "seed " << seed;
    const auto width = [&](double d, double t) {
      const ModelPrediction p = model.Evaluate({d}, {t});
      return p.coordinates_mm(0, 12) - p.coordinates_mm(0, 4);
    };
    EXPECT_GT(width(15, 50), width(1, 5)) << "seed " << seed;
  }
  // The seed decides the model.
  SyntheticModelOptions a, b;
  b.seed = 2;
  EXPECT_EQ(SynthesizeModel(a).coefficients(), SynthesizeModel(a).coefficients());
  EXPECT_NE(SynthesizeModel(a).coefficients(), SynthesizeModel(b).coefficients());
}

TEST(SynthesizeNoise, HasTheSigmaAskedForAndRepeatsWithItsSeed) {
  SyntheticGridOptions grid;
  grid.sessions = 4;
  FootprintData data = SynthesizeGrid(grid);
  SynthesizeNoise(0.05, 11, &data);
  const Eigen::ArrayXd values =
      Eigen::Map<const Eigen::ArrayXd>(data.coordinates_mm.data(), data.coordinates_mm.size());
  const double n = static_cast<double>(values.size());
  const double mean = values.mean();
  const double sd = std::sqrt((values - mean).square().sum() / (n - 1));
  // 9600 draws: the sample sd within 3 of its standard errors (sigma / sqrt(2n)).
  EXPECT_NEAR(sd, 0.05, 3 * 0.05 / std::sqrt(2 * n));
  EXPECT_NEAR(mean, 0.0, 3 * 0.05 / std::sqrt(n));
  FootprintData again = SynthesizeGrid(grid);
  SynthesizeNoise(0.05, 11, &again);
  EXPECT_EQ(again.coordinates_mm, data.coordinates_mm);
  FootprintData other = SynthesizeGrid(grid);
  SynthesizeNoise(0.05, 12, &other);
  EXPECT_NE(other.coordinates_mm, data.coordinates_mm);
}

TEST(Synthetic, BadOptionsAreRefused) {
  SyntheticGridOptions empty;
  empty.pressures_mm.clear();
  EXPECT_THROW(SynthesizeGrid(empty), Error);
  SyntheticGridOptions no_sessions;
  no_sessions.sessions = 0;
  EXPECT_THROW(SynthesizeGrid(no_sessions), Error);
  SyntheticModelOptions negative;
  negative.order_theta = -1;
  EXPECT_THROW(SynthesizeModel(negative), Error);
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  EXPECT_THROW(SynthesizeNoise(-0.1, 1, &data), Error);
}

}  // namespace
}  // namespace brushlab
