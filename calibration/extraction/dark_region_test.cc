#include "calibration/extraction/dark_region.h"

#include <cmath>
#include <cstdint>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

// The drawn polygon (plan frame) as a mask of the patch.
cv::Mat Mask(const Patch& p, const std::vector<Point2>& polygon) {
  std::vector<cv::Point> points;
  for (const Point2& q : polygon) {
    points.emplace_back(static_cast<int>(std::lround(p.Col(q.u))), static_cast<int>(std::lround(p.Row(q.v))));
  }
  cv::Mat mask = cv::Mat::zeros(p.r.size(), CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{points}, cv::Scalar(255));
  return mask;
}

std::vector<Point2> Disc(double u, double v, double radius) {
  std::vector<Point2> disc;
  for (int i = 0; i < 48; ++i) disc.push_back({u + radius * std::cos(i * std::numbers::pi / 24), v + radius * std::sin(i * std::numbers::pi / 24)});
  return disc;
}

TEST(FindDarkRegion, HoldsTheFootprintAndNotTheBodyBehindIt) {
  for (const double blur : {0.6, 1.5, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kRegion);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    const Patch& p = run.patch;
    cv::Mat inside;
    cv::erode(Mask(p, d.Footprint()), inside, cv::Mat::ones(9, 9, CV_8U));  // 0.25 mm in
    const double held = cv::countNonZero(inside & run.region.region) / static_cast<double>(cv::countNonZero(inside));
    EXPECT_GT(held, 0.97) << blur;
    // The body more than 0.5 mm behind the tip is not the footprint.
    const double half = 0.5 * d.body_width_mm;
    const cv::Mat behind = Mask(p, {{d.body_u_mm - half, d.v_start_mm}, {d.body_u_mm + half, d.v_start_mm},
                                    {d.body_u_mm + half, d.v_tip_mm - 0.5}, {d.body_u_mm - half, d.v_tip_mm - 0.5}});
    EXPECT_LT(cv::countNonZero(behind & run.region.region), 0.01 * cv::countNonZero(behind)) << blur;
    EXPECT_TRUE(run.region.others.empty()) << blur;
  }
}

TEST(FindDarkRegion, AnotherEdgeBoundedDarkRegionOnTheStroke) {
  SyntheticStroke d;
  d.noise = 0.01;
  d.others.push_back({Disc(d.body_u_mm, -12.0, 1.2), d.dwell_level});
  const testing::StageRun run = RunStages(d, Stage::kRegion);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  ASSERT_EQ(run.region.others.size(), 1u);
  // Inside its edges (the region stops short of the edge band, ~0.25 mm).
  const double area_mm2 = cv::countNonZero(run.region.others[0].mask) / (d.s * d.s);
  EXPECT_LT(area_mm2, std::numbers::pi * 1.2 * 1.2);
  EXPECT_GT(area_mm2, std::numbers::pi * 0.8 * 0.8);
  EXPECT_NE(run.region.others[0].why.find("behind the tip"), std::string::npos);
}

TEST(FindDarkRegion, AShallowDarkeningOfTheBodyIsNotAnotherFootprint) {
  SyntheticStroke d;
  d.noise = 0.01;
  // Darker than the body by a quarter of the footprint's step (uneven ink).
  d.others.push_back({Disc(d.body_u_mm, -12.0, 1.2), d.body_level - 0.06});
  const testing::StageRun run = RunStages(d, Stage::kRegion);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  EXPECT_TRUE(run.region.others.empty());
}

TEST(FindDarkRegion, AMottledFootprintWhoseInsideTheEdgesCutIntoPieces) {
  SyntheticStroke d;
  d.noise = 0.01;
  // Mottled drying: the footprint's darkening in 0.4 mm squares, lighter
  // by 0.15 and darker by 0.1 in turn (steps as steep as its own edge):
  // the edges cut its inside into pieces far under a footprint's size.
  cv::Mat inside_mask;
  {
    SyntheticStroke plain = d;
    const Patch p = DrawPatch(plain);
    cv::erode(Mask(p, d.Footprint()), inside_mask, cv::Mat::ones(5, 5, CV_8U));
    const double cell = 0.4;
    for (double u = d.body_u_mm - 2.0; u < d.body_u_mm + 2.0; u += cell) {
      for (double v = d.v_tip_mm; v < d.v_wide_mm + d.front_mm; v += cell) {
        const int c = static_cast<int>(std::lround(p.Col(u + 0.5 * cell)));
        const int r = static_cast<int>(std::lround(p.Row(v + 0.5 * cell)));
        if (r < 0 || r >= p.r.rows || c < 0 || c >= p.r.cols || !inside_mask.at<std::uint8_t>(r, c)) continue;
        const bool light = (std::lround(u / cell) + std::lround(v / cell)) % 2 == 0;
        d.others.push_back({{{u, v}, {u + cell, v}, {u + cell, v + cell}, {u, v + cell}},
                            d.dwell_level + (light ? 0.15 : -0.1)});
      }
    }
  }
  ASSERT_GT(d.others.size(), 20u);
  const testing::StageRun run = RunStages(d, Stage::kRegion);
  ASSERT_FALSE(run.flags.missing()) << run.flags.why();
  const Patch& p = run.patch;
  cv::Mat inside;
  cv::erode(Mask(p, d.Footprint()), inside, cv::Mat::ones(9, 9, CV_8U));
  const double held = cv::countNonZero(inside & run.region.region) / static_cast<double>(cv::countNonZero(inside));
  EXPECT_GT(held, 0.9);
  const double half = 0.5 * d.body_width_mm;
  const cv::Mat behind = Mask(p, {{d.body_u_mm - half, d.v_start_mm}, {d.body_u_mm + half, d.v_start_mm},
                                  {d.body_u_mm + half, d.v_tip_mm - 0.5}, {d.body_u_mm - half, d.v_tip_mm - 0.5}});
  EXPECT_LT(cv::countNonZero(behind & run.region.region), 0.01 * cv::countNonZero(behind));
}

TEST(GradientNoise, TheComponentsSigmaEvenWithSomeEdges) {
  cv::RNG rng(7);
  cv::Mat gx(200, 200, CV_32F), gy(200, 200, CV_32F);
  rng.fill(gx, cv::RNG::NORMAL, 0.0, 0.3);
  rng.fill(gy, cv::RNG::NORMAL, 0.0, 0.3);
  const cv::Mat all(gx.size(), CV_8U, cv::Scalar(255));
  EXPECT_NEAR(GradientNoise(gx, gy, all), 0.3, 0.01);
  // A tenth of the pixels strong edges: the median moves little.
  gx.rowRange(0, 20).setTo(5.0);
  EXPECT_NEAR(GradientNoise(gx, gy, all), 0.3, 0.03);
  // Only the mask's pixels count.
  cv::Mat mask = cv::Mat::zeros(gx.size(), CV_8U);
  mask.rowRange(100, 200).setTo(255);
  gx.rowRange(0, 100).setTo(5.0);
  EXPECT_NEAR(GradientNoise(gx, gy, mask), 0.3, 0.015);
  EXPECT_TRUE(std::isnan(GradientNoise(gx, gy, cv::Mat::zeros(gx.size(), CV_8U))));
}

TEST(FindDarkRegion, GrainyNoiseOverHalfTheStepsPeakDoesNotCutTheRegion) {
  // Noise with a grain (a photo coarser than the patch, and its JPEG):
  // the gradient's noise then passes the smoothing, and half a low step's
  // blurred peak lies 1.3 noise sigmas up: a fifth of the flat body's
  // pixels would count as edge, cutting the footprint's region to a fifth
  // or a third of it.
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SyntheticStroke d;
    d.blur_px = 2.0;
    d.dwell_level = 0.42;  // a step of 0.13
    d.noise = 0.04;
    d.noise_grain_px = 1.5;
    d.seed = seed;
    const testing::StageRun run = RunStages(d, Stage::kRegion);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why() << " seed " << seed;
    const Patch& p = run.patch;
    const double half = 0.5 * d.body_width_mm - 0.5;
    cv::Mat inside;
    cv::erode(Mask(p, d.Footprint()), inside, cv::Mat::ones(9, 9, CV_8U));
    const double held = cv::countNonZero(inside & run.region.region) / static_cast<double>(cv::countNonZero(inside));
    EXPECT_GT(held, 0.9) << seed;
    const cv::Mat behind = Mask(p, {{d.body_u_mm - half, d.v_start_mm}, {d.body_u_mm + half, d.v_start_mm},
                                    {d.body_u_mm + half, d.v_tip_mm - 1.0}, {d.body_u_mm - half, d.v_tip_mm - 1.0}});
    EXPECT_LT(cv::countNonZero(behind & run.region.region), 0.02 * cv::countNonZero(behind)) << seed;
    EXPECT_TRUE(run.region.others.empty()) << seed;
  }
}

}  // namespace
}  // namespace brushlab::extraction
