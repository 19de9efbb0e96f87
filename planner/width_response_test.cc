// The brush's width response over a sheet, fitted to errors drawn from a
// known line.

#include "planner/width_response.h"

#include <gtest/gtest.h>

#include <random>

#include "datasets/error.h"

namespace brushlab {
namespace {

// Samples along `strokes` strokes, model widths spread over 2..8 mm, each
// error the line offset + slope (w - 5) plus a stroke's own shift (drawn
// once per stroke: the correlated part) and the sample's noise.
std::vector<WidthResponseSample> LineSamples(double offset, double slope, int strokes, int per_stroke,
                                             double stroke_sigma, double noise_sigma,
                                             std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> width(2.0, 8.0);
  std::normal_distribution<double> stroke_error(0.0, stroke_sigma), noise(0.0, noise_sigma);
  std::vector<WidthResponseSample> out;
  for (int k = 0; k < strokes; ++k) {
    const double shift = stroke_error(rng);
    for (int i = 0; i < per_stroke; ++i) {
      const double w = width(rng);
      out.push_back({w, offset + slope * (w - 5.0) + shift + noise(rng), k});
    }
  }
  return out;
}

TEST(WidthResponse, RecoversTheLineWithinItsStandardErrors) {
  const double offset = 0.9, slope = 0.15;
  int covered = 0;
  const int trials = 20;
  for (int t = 0; t < trials; ++t) {
    const std::vector<WidthResponseSample> samples =
        LineSamples(offset, slope, 8, 50, 0.05, 0.2, 100 + static_cast<std::uint32_t>(t));
    const WidthResponse r = FitWidthResponse(samples, WidthResponseOptions());
    ASSERT_TRUE(r.fitted);
    EXPECT_EQ(r.samples, 400);
    EXPECT_EQ(r.clusters, 8);
    const double truth_at_mean = offset + slope * (r.mean_model_width_mm - 5.0);
    EXPECT_NEAR(r.offset_mm, truth_at_mean, 0.1) << r.BriefReport();
    EXPECT_NEAR(r.slope, slope, 0.05) << r.BriefReport();
    EXPECT_GT(r.offset_se_mm, 0.0);
    EXPECT_GT(r.slope_se, 0.0);
    covered += std::abs(r.offset_mm - truth_at_mean) <= 2.0 * r.offset_se_mm;
    EXPECT_NEAR(r.Predict(7.0), offset + slope * 2.0, 0.15);
  }
  // Two cluster-robust standard errors hold the truth in most trials (95 %
  // for a normal estimate; at 8 clusters the estimate is rougher).
  EXPECT_GE(covered, trials * 3 / 4);
}

// A blob at a corner (a few samples with errors of several mm) does not
// drag the line: least squares would move the offset by 0.2 mm.
TEST(WidthResponse, ABlobDoesNotDragTheLine) {
  std::vector<WidthResponseSample> samples = LineSamples(0.5, 0.0, 6, 40, 0.0, 0.1, 7);
  for (int i = 0; i < 10; ++i) samples.push_back({3.0, 5.0, 0});
  const WidthResponse r = FitWidthResponse(samples, WidthResponseOptions());
  ASSERT_TRUE(r.fitted);
  EXPECT_NEAR(r.offset_mm, 0.5, 0.05) << r.BriefReport();
  EXPECT_NEAR(r.slope, 0.0, 0.05) << r.BriefReport();
}

TEST(WidthResponse, TooFewSamplesOrStrokesSayNothing) {
  const WidthResponseOptions o;
  EXPECT_FALSE(FitWidthResponse(LineSamples(1.0, 0.0, 1, 100, 0.0, 0.1, 3), o).fitted);
  EXPECT_FALSE(FitWidthResponse(LineSamples(1.0, 0.0, 4, 3, 0.0, 0.1, 3), o).fitted);
  const WidthResponse none = FitWidthResponse({}, o);
  EXPECT_FALSE(none.fitted);
  EXPECT_EQ(none.Predict(4.0), 0.0);
  // Every sample at one width: the offset alone.
  std::vector<WidthResponseSample> flat;
  for (int i = 0; i < 40; ++i) flat.push_back({4.0, 0.3, i % 4});
  const WidthResponse r = FitWidthResponse(flat, o);
  ASSERT_TRUE(r.fitted);
  EXPECT_NEAR(r.offset_mm, 0.3, 1e-9);
  EXPECT_EQ(r.slope, 0.0);
}

TEST(WidthResponse, OptionsAreChecked) {
  WidthResponseOptions o;
  o.huber_k = 0.0;
  EXPECT_THROW(o.Check(), Error);
  o = WidthResponseOptions();
  o.min_clusters = 1;
  EXPECT_THROW(o.Check(), Error);
  o = WidthResponseOptions();
  o.max_iterations = 0;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace brushlab
