#include "modeling/sideways_offset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "datasets/error.h"
#include "modeling/synthetic.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

// A brush whose footprint stands `Offset(d, θ)` to the right of the tool
// point: vertices 3 and 7 at ∓(1.5 + 0.1 d) about it; the other vertices
// far off to the side, so that taking the wrong columns shows.
double Offset(double d, double theta) { return 0.2 + 0.03 * d - 0.005 * theta; }

FootprintModel OffsetBrushModel() {
  SyntheticGridOptions grid;
  FootprintData data = SynthesizeGrid(grid);
  for (std::size_t k = 0; k < data.size(); ++k) {
    const double d = data.pressure_mm[k], t = data.inclination_deg[k];
    const auto row = static_cast<Eigen::Index>(k);
    for (int c = 0; c < 16; ++c) data.coordinates_mm(row, c) = 5.0 + c + 0.2 * d;
    data.coordinates_mm(row, 4) = Offset(d, t) - (1.5 + 0.1 * d);   // u3
    data.coordinates_mm(row, 12) = Offset(d, t) + (1.5 + 0.1 * d);  // u7
  }
  // The data is linear in d and θ: order 1 fits it exactly.
  FitOptions options;
  options.order_d = 1;
  options.order_theta = 1;
  return FitFootprintModel(data, options);
}

TEST(SidewaysOffset, IsTheKnownOffsetOfTheBrush) {
  const FootprintModel model = OffsetBrushModel();
  for (double d : {1.0, 4.5, 15.0}) {
    for (double t : {5.0, 22.0, 50.0}) {
      EXPECT_NEAR(ModelSidewaysOffsetMm(model, d, t), Offset(d, t), 1e-9) << d << " " << t;
    }
  }
}

TEST(SidewaysOffset, ExtremesAndMeanOverAGrid) {
  const FootprintModel model = OffsetBrushModel();
  const std::vector<double> pressures = {1, 5, 15}, inclinations = {5, 20, 50};
  const SidewaysOffsetSummary s = ModelSidewaysOffset(model, pressures, inclinations);
  EXPECT_EQ(s.points, 9);
  // Largest at the highest pressure and the smallest inclination.
  EXPECT_NEAR(s.max_mm, Offset(15, 5), 1e-9);
  EXPECT_EQ(s.max_pressure_mm, 15);
  EXPECT_EQ(s.max_inclination_deg, 5);
  EXPECT_NEAR(s.min_mm, Offset(1, 50), 1e-9);
  EXPECT_EQ(s.min_pressure_mm, 1);
  EXPECT_EQ(s.min_inclination_deg, 50);
  // Linear in d and θ: the mean is the offset at the lists' means.
  EXPECT_NEAR(s.mean_mm, Offset(7, 25), 1e-9);
  EXPECT_THAT(s.BriefReport(), HasSubstr("0.625 mm at d 15.0, theta 5.0"));
  EXPECT_THAT(s.BriefReport(), HasSubstr("over 9 points"));
}

TEST(SidewaysOffset, OverTheTrainingRangeSpansItsCorners) {
  const FootprintModel model = OffsetBrushModel();
  const SidewaysOffsetSummary s = ModelSidewaysOffsetOverRange(model, 3);
  EXPECT_EQ(s.points, 9);
  EXPECT_NEAR(s.max_mm, Offset(15, 5), 1e-9);
  EXPECT_NEAR(s.min_mm, Offset(1, 50), 1e-9);
  EXPECT_NEAR(s.mean_mm, Offset(8, 27.5), 1e-9);
}

TEST(SidewaysOffset, BadInputIsRefused) {
  const FootprintModel model = OffsetBrushModel();
  EXPECT_THROW(ModelSidewaysOffset(model, {}, {5.0}), Error);
  EXPECT_THROW(ModelSidewaysOffset(model, {1.0}, {}), Error);
  EXPECT_THROW(ModelSidewaysOffsetOverRange(model, 1), Error);
}

}  // namespace
}  // namespace brushlab
