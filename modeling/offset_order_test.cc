#include "modeling/offset_order.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "datasets/error.h"
#include "modeling/sideways_offset.h"
#include "modeling/synthetic.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

constexpr int kU3 = 4;
constexpr int kU7 = 12;

// A brush printing to the right of its axis by an offset linear in d and θ
// (as the virtual robot's brush profile does).
double LinearOffset(double d, double theta) { return 0.2 + 0.01 * d + 0.003 * theta; }
// One whose offset bends as a full bicubic.
double CubicOffset(double d, double theta) {
  const double s = (d - 8.0) / 7.0, t = (theta - 27.5) / 22.5;
  return 0.3 + 0.1 * s * s * s + 0.08 * t * t * t + 0.05 * s * s * s * t * t * t + 0.04 * s * t * t;
}

// Footprints of a droplet shape (a random bicubic model, its own centre
// taken out) standing offset(d, θ) to the right, on the grid.
template <typename Offset>
FootprintData OffsetBrushFootprints(Offset offset, std::uint64_t seed) {
  SyntheticModelOptions model_options;
  model_options.seed = seed;
  const FootprintModel shape = SynthesizeModel(model_options);
  FootprintData data = SynthesizeGrid(SyntheticGridOptions());
  SynthesizeFootprints(shape, &data);
  for (Eigen::Index k = 0; k < data.coordinates_mm.rows(); ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    const double c = 0.5 * (data.coordinates_mm(k, kU3) + data.coordinates_mm(k, kU7));
    for (int v = 0; v < 8; ++v) {
      data.coordinates_mm(k, 2 * v) += offset(data.pressure_mm[i], data.inclination_deg[i]) - c;
    }
  }
  return data;
}

// The same footprints made symmetric about their centre line (u1, u5 and
// every pair's midpoint on it), as the virtual robot's default brush's are.
template <typename Offset>
FootprintData SymmetricBrushFootprints(Offset offset, std::uint64_t seed) {
  FootprintData data = OffsetBrushFootprints(offset, seed);
  for (Eigen::Index k = 0; k < data.coordinates_mm.rows(); ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    const double centre = offset(data.pressure_mm[i], data.inclination_deg[i]);
    for (const auto& [a, b] : kCentreEstimateColumns) {
      const double shift = 0.5 * (data.coordinates_mm(k, a) + data.coordinates_mm(k, b)) - centre;
      data.coordinates_mm(k, a) -= shift;
      if (b != a) data.coordinates_mm(k, b) -= shift;
    }
  }
  return data;
}

// The extraction's error as seen on real photos: every vertex a little
// off, and now and then one of vertices 3 and 7 (one side of the width
// line) well off across.
void AddWidthLineErrors(std::uint64_t seed, FootprintData* data) {
  SynthesizeNoise(0.01, seed, data);
  std::mt19937_64 random(seed ^ 0x5bd1e995u);
  std::normal_distribution<double> small(0.0, 0.03);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (Eigen::Index k = 0; k < data->coordinates_mm.rows(); ++k) {
    for (int column : {kU3, kU7}) {
      data->coordinates_mm(k, column) += small(random);
      if (unit(random) < 0.08) data->coordinates_mm(k, column) += (column == kU3 ? 1 : -1) * 0.3 * unit(random);
    }
  }
}

template <typename Offset>
double WorstOffsetError(const FootprintModel& model, Offset offset) {
  const SyntheticGridOptions grid;
  double worst = 0.0;
  for (double d : grid.pressures_mm) {
    for (double t : grid.inclinations_deg) {
      worst = std::max(worst, std::abs(ModelSidewaysOffsetMm(model, d, t) - offset(d, t)));
    }
  }
  return worst;
}

TEST(OffsetOrder, SplitFittedAtTheShapesOrderIsThePapersFit) {
  FootprintData data = OffsetBrushFootprints(LinearOffset, 3);
  AddWidthLineErrors(3, &data);
  const SplitOffset split = SplitSidewaysOffset(data);
  const FootprintModel shape = FitFootprintModel(split.shape, FitOptions());
  const FootprintModel offset = FitFootprintModel(split.offset, FitOptions());
  const FootprintModel joined = JoinSidewaysOffset(shape, offset);
  // Least squares is linear in the data: shape + centre = the footprints.
  const FootprintModel plain = FitFootprintModel(data, FitOptions());
  EXPECT_LT((joined.coefficients() - plain.coefficients()).cwiseAbs().maxCoeff(), 1e-9);
  // The shape's centre is zero for every footprint.
  for (Eigen::Index k = 0; k < split.shape.coordinates_mm.rows(); ++k) {
    EXPECT_NEAR(split.shape.coordinates_mm(k, kU3) + split.shape.coordinates_mm(k, kU7), 0.0, 1e-12);
  }
}

TEST(OffsetOrder, ALinearOffsetFromTheWidthLineIsFittedAtALowOrderAndCloserToTheBrush) {
  double own_sum = 0.0, paper_sum = 0.0;
  OffsetOrderOptions width_line;
  width_line.centre = OffsetCentre::kWidthLine;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    FootprintData data = OffsetBrushFootprints(LinearOffset, seed);
    AddWidthLineErrors(seed, &data);
    OffsetOrderChoice choice;
    FitSummary summary;
    const FootprintModel own = FitFootprintModelWithOffsetOrder(data, FitOptions(), width_line, &summary, &choice);
    const FootprintModel paper = FitFootprintModel(data, FitOptions());
    ASSERT_TRUE(choice.own_orders);
    // The brush's offset changes with both d and θ: both orders >= 1, and
    // far fewer terms than the bicubic.
    EXPECT_GE(choice.order_d, 1) << seed;
    EXPECT_GE(choice.order_theta, 1) << seed;
    EXPECT_LT((choice.order_d + 1) * (choice.order_theta + 1), 16) << seed;
    EXPECT_THAT(choice.BriefReport(), HasSubstr("by cross-validation"));
    EXPECT_EQ(choice.loss, RobustLoss::kCauchy);
    // The shape is the paper's fit's: the v as they are, the u's distance
    // from the centre too.
    const std::vector<double> d = {1, 8, 15}, t = {5, 25, 50};
    EvaluateOptions eval;
    eval.derivatives = false;
    const ModelPrediction a = own.Evaluate(d, t, eval), b = paper.Evaluate(d, t, eval);
    for (int q = 0; q < 3; ++q) {
      for (int v = 0; v < 8; ++v) {
        EXPECT_NEAR(a.coordinates_mm(q, 2 * v + 1), b.coordinates_mm(q, 2 * v + 1), 1e-9);
        EXPECT_NEAR(a.coordinates_mm(q, 2 * v) - a.coordinates_mm(q, kU3),
                    b.coordinates_mm(q, 2 * v) - b.coordinates_mm(q, kU3), 1e-9);
      }
    }
    // The summary is the joined model's, over the footprints as measured.
    EXPECT_EQ(summary.order_d, 3);
    EXPECT_EQ(summary.footprints, static_cast<std::int64_t>(data.size()));
    const CoordinateMatrix r = Residuals(own, data);
    EXPECT_NEAR(summary.rms_mm[kU3], std::sqrt(r.col(kU3).squaredNorm() / data.size()), 1e-12);
    own_sum += WorstOffsetError(own, LinearOffset);
    paper_sum += WorstOffsetError(paper, LinearOffset);
  }
  // Over the whole grid, corners included, the offset at its own order is
  // nearer the brush's than the bicubic's.
  EXPECT_LT(own_sum, 0.5 * paper_sum) << own_sum / 6 << " vs " << paper_sum / 6;
}

TEST(OffsetOrder, AnOffsetThatBendsKeepsTheShapesOrder) {
  const FootprintData data = OffsetBrushFootprints(CubicOffset, 2);
  for (OffsetCentre centre : {OffsetCentre::kWidthLine, OffsetCentre::kWholeFootprint}) {
    OffsetOrderOptions options;
    options.centre = centre;
    OffsetOrderChoice choice;
    const FootprintModel model = FitFootprintModelWithOffsetOrder(data, FitOptions(), options, nullptr, &choice);
    EXPECT_EQ(choice.order_d, 3) << OffsetCentreToString(centre);
    EXPECT_EQ(choice.order_theta, 3) << OffsetCentreToString(centre);
    EXPECT_LT(WorstOffsetError(model, CubicOffset), 1e-6) << OffsetCentreToString(centre);
  }
}

// Each of n footprints' five centre estimates off by its own scatter.
TEST(OffsetOrder, CentreWeightsFollowEachEstimatesScatter) {
  FootprintData data = SymmetricBrushFootprints(LinearOffset, 7);
  std::array<double, kCentreEstimates> scatter{};
  std::array<double, kCentreEstimates> w = CentreWeights(data, 3, 3, &scatter);
  for (int q = 0; q < kCentreEstimates; ++q) {
    EXPECT_NEAR(w[static_cast<std::size_t>(q)], 1.0 / kCentreEstimates, 1e-12) << "exact data: " << q;
  }
  // Vertex errors across of 0.01 mm everywhere and 0.04 mm at the width
  // line: its midpoint scatters 4 times as much as the other pairs'.
  std::mt19937_64 random(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (Eigen::Index k = 0; k < data.coordinates_mm.rows(); ++k) {
    for (int v = 0; v < 8; ++v) data.coordinates_mm(k, 2 * v) += (v == 2 || v == 6 ? 0.04 : 0.01) * noise(random);
  }
  w = CentreWeights(data, 3, 3, &scatter);
  double sum = 0.0;
  for (double x : w) sum += x;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // A pair's midpoint scatters 1/sqrt(2) of a vertex's: 3-7 about 0.028 mm,
  // 2-8 and 4-6 about 0.007 mm (less the median's share they carry).
  EXPECT_GT(scatter[3], 2.5 * scatter[2]);
  EXPECT_GT(scatter[3], 2.5 * scatter[4]);
  EXPECT_LT(w[3], 0.2 * w[2]);
  EXPECT_LT(w[3], 0.2 * w[4]);
  EXPECT_GT(w[2], w[0]);
}

TEST(OffsetOrder, TheWholeFootprintsCentreIsNearerABrushWithAWidthLineOff) {
  double whole_sum = 0.0, width_sum = 0.0;
  OffsetOrderOptions width_line;
  width_line.centre = OffsetCentre::kWidthLine;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    FootprintData data = SymmetricBrushFootprints(LinearOffset, seed);
    AddWidthLineErrors(seed, &data);
    OffsetOrderChoice choice;
    FitSummary summary;
    const FootprintModel whole =
        FitFootprintModelWithOffsetOrder(data, FitOptions(), OffsetOrderOptions(), &summary, &choice);
    const FootprintModel width = FitFootprintModelWithOffsetOrder(data, FitOptions(), width_line);
    ASSERT_TRUE(choice.own_orders);
    EXPECT_EQ(choice.centre, OffsetCentre::kWholeFootprint);
    EXPECT_LT((choice.order_d + 1) * (choice.order_theta + 1), 16) << seed;
    // The width line scatters most: the least weight.
    for (int q = 0; q < kCentreEstimates; ++q) {
      if (q != 3) {
        EXPECT_LT(choice.weights[3], choice.weights[static_cast<std::size_t>(q)]) << seed << " " << q;
      }
    }
    // A symmetric brush: every departure a constant (zero, less the noise).
    ASSERT_EQ(choice.departure_orders.size(), static_cast<std::size_t>(kCentreEstimates));
    for (const auto& [m, n] : choice.departure_orders) EXPECT_EQ(m + n, 0) << seed;
    EXPECT_THAT(choice.BriefReport(), HasSubstr("centre from the whole footprint"));
    // Every v as the paper's fit has it, every half-width too.
    const FootprintModel paper = FitFootprintModel(data, FitOptions());
    const std::vector<double> d = {1, 8, 15}, t = {5, 25, 50};
    EvaluateOptions eval;
    eval.derivatives = false;
    const ModelPrediction a = whole.Evaluate(d, t, eval), b = paper.Evaluate(d, t, eval);
    for (int q = 0; q < 3; ++q) {
      for (int v = 0; v < 8; ++v) EXPECT_NEAR(a.coordinates_mm(q, 2 * v + 1), b.coordinates_mm(q, 2 * v + 1), 1e-9);
      for (const auto& [i, j] : kCentreEstimateColumns) {
        EXPECT_NEAR(a.coordinates_mm(q, j) - a.coordinates_mm(q, i), b.coordinates_mm(q, j) - b.coordinates_mm(q, i),
                    1e-9);
      }
    }
    whole_sum += WorstOffsetError(whole, LinearOffset);
    width_sum += WorstOffsetError(width, LinearOffset);
  }
  EXPECT_LT(whole_sum, 0.5 * width_sum) << whole_sum / 4 << " vs " << width_sum / 4;
}

// A worn brush: its pairs' midpoints depart from its centre as a bicubic.
// The model still follows every vertex of its footprints.
TEST(OffsetOrder, AnAsymmetricBrushIsFittedAsItsFootprintsAre) {
  FootprintData data = OffsetBrushFootprints(LinearOffset, 8);
  const FootprintModel paper = FitFootprintModel(data, FitOptions());
  OffsetOrderChoice choice;
  const FootprintModel whole =
      FitFootprintModelWithOffsetOrder(data, FitOptions(), OffsetOrderOptions(), nullptr, &choice);
  int bicubic = 0;
  for (const auto& [m, n] : choice.departure_orders) bicubic += (m == 3 && n == 3);
  EXPECT_GE(bicubic, 3) << choice.BriefReport();
  const ModelPrediction a = whole.Evaluate(data.pressure_mm, data.inclination_deg);
  const ModelPrediction b = paper.Evaluate(data.pressure_mm, data.inclination_deg);
  EXPECT_LT((a.coordinates_mm - data.coordinates_mm).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((b.coordinates_mm - data.coordinates_mm).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(OffsetOrder, SmoothDeparturesKeepsTheHalfWidthsAndTheV) {
  const FootprintData data = SymmetricBrushFootprints(LinearOffset, 9);
  const SplitOffset split = SplitSidewaysOffset(data, OffsetCentre::kWholeFootprint);
  ASSERT_EQ(split.departures.size(), static_cast<std::size_t>(kCentreEstimates));
  // Every footprint: shape + offset is the footprint; the weighted departures cancel.
  for (Eigen::Index k = 0; k < data.coordinates_mm.rows(); ++k) {
    double weighted = 0.0;
    for (int q = 0; q < kCentreEstimates; ++q) {
      weighted += split.weights[static_cast<std::size_t>(q)] *
                  split.departures[static_cast<std::size_t>(q)].coordinates_mm(k, 0);
    }
    EXPECT_NEAR(weighted, 0.0, 1e-12);
    for (int c = 0; c < 16; ++c) {
      const double back = split.shape.coordinates_mm(k, c) + (c % 2 == 0 ? split.offset.coordinates_mm(k, c) : 0.0);
      EXPECT_NEAR(back, data.coordinates_mm(k, c), 1e-12);
    }
  }
  const FootprintModel shape = FitFootprintModel(split.shape, FitOptions());
  FitOptions constant;
  constant.order_d = constant.order_theta = 0;
  std::vector<FootprintModel> departures;
  for (int q = 0; q < kCentreEstimates; ++q) {
    departures.push_back(FitFootprintModel(split.departures[static_cast<std::size_t>(q)], constant));
  }
  // One departure short: refused.
  EXPECT_THROW(SmoothDepartures(shape, {departures.begin(), departures.end() - 1}), Error);
  const FootprintModel smoothed = SmoothDepartures(shape, departures);
  const ModelPrediction a = smoothed.Evaluate({3.0, 12.0}, {10.0, 45.0});
  const ModelPrediction b = shape.Evaluate({3.0, 12.0}, {10.0, 45.0});
  for (int p = 0; p < 2; ++p) {
    for (int q = 0; q < kCentreEstimates; ++q) {
      const auto [i, j] = kCentreEstimateColumns[static_cast<std::size_t>(q)];
      EXPECT_NEAR(0.5 * (a.coordinates_mm(p, i) + a.coordinates_mm(p, j)),
                  departures[static_cast<std::size_t>(q)].coefficients()(0, 0), 1e-9);
      EXPECT_NEAR(a.coordinates_mm(p, j) - a.coordinates_mm(p, i), b.coordinates_mm(p, j) - b.coordinates_mm(p, i),
                  1e-9);
    }
    for (int v = 0; v < 8; ++v) EXPECT_NEAR(a.coordinates_mm(p, 2 * v + 1), b.coordinates_mm(p, 2 * v + 1), 1e-12);
  }
}

TEST(OffsetOrder, DisabledIsThePapersFit) {
  FootprintData data = OffsetBrushFootprints(LinearOffset, 4);
  AddWidthLineErrors(4, &data);
  OffsetOrderOptions options;
  options.enabled = false;
  OffsetOrderChoice choice;
  const FootprintModel model = FitFootprintModelWithOffsetOrder(data, FitOptions(), options, nullptr, &choice);
  EXPECT_FALSE(choice.own_orders);
  EXPECT_THAT(choice.BriefReport(), HasSubstr("the shape's order (3, 3)"));
  EXPECT_LT((model.coefficients() - FitFootprintModel(data, FitOptions()).coefficients()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(OffsetOrder, RefusesAnOffsetAboveTheShapesOrderOrOverAnotherRange) {
  const FootprintData data = OffsetBrushFootprints(LinearOffset, 5);
  FitOptions low;
  low.order_d = 1;
  low.order_theta = 1;
  const FootprintModel cubic = FitFootprintModel(data, FitOptions());
  const FootprintModel linear = FitFootprintModel(data, low);
  EXPECT_THROW(JoinSidewaysOffset(linear, cubic), Error);
  FootprintData part = data.Subset({0, 1, 2, 3, 4, 5, 20, 21, 22, 23, 24, 40, 41, 42, 43, 60, 61, 62, 80});
  EXPECT_THROW(JoinSidewaysOffset(cubic, FitFootprintModel(part, low)), Error);
  EXPECT_THROW(StringToOffsetCentre("median"), Error);
  EXPECT_EQ(StringToOffsetCentre(OffsetCentreToString(OffsetCentre::kWidthLine)), OffsetCentre::kWidthLine);
  OffsetOrderOptions bad;
  bad.max_folds = 1;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace brushlab
