#include "modeling/offset_order.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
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

TEST(OffsetOrder, ALinearOffsetIsFittedAtALowOrderAndCloserToTheBrush) {
  double own_sum = 0.0, paper_sum = 0.0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    FootprintData data = OffsetBrushFootprints(LinearOffset, seed);
    AddWidthLineErrors(seed, &data);
    OffsetOrderChoice choice;
    FitSummary summary;
    const FootprintModel own =
        FitFootprintModelWithOffsetOrder(data, FitOptions(), OffsetOrderOptions(), &summary, &choice);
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
  OffsetOrderChoice choice;
  const FootprintModel model = FitFootprintModelWithOffsetOrder(data, FitOptions(), OffsetOrderOptions(), nullptr, &choice);
  EXPECT_EQ(choice.order_d, 3);
  EXPECT_EQ(choice.order_theta, 3);
  EXPECT_LT(WorstOffsetError(model, CubicOffset), 1e-9);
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
  OffsetOrderOptions bad;
  bad.max_folds = 1;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace brushlab
