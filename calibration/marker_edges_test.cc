// Marker corners from edge lines on drawn markers whose corners are known:
// a dark square area-sampled and blurred, straight or seen through a lens.

#include "calibration/marker_edges.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/test_support.h"

namespace brushlab {
namespace {

constexpr int kSize = 400;
constexpr int kSuper = 4;

// A square of side 180 px turned by 17 degrees about (203.3, 196.8), in
// undistorted pixels; corner order around the square.
std::array<PixelPoint, 4> TrueCorners() {
  const double a = 17.0 * std::numbers::pi / 180.0, h = 90.0;
  std::array<PixelPoint, 4> c;
  const double offsets[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  for (int k = 0; k < 4; ++k) {
    const double x = offsets[k][0], y = offsets[k][1];
    c[static_cast<std::size_t>(k)] = {203.3 + x * std::cos(a) - y * std::sin(a),
                                      196.8 + x * std::sin(a) + y * std::cos(a)};
  }
  return c;
}

bool InsideConvex(const std::array<PixelPoint, 4>& quad, double x, double y) {
  for (int k = 0; k < 4; ++k) {
    const PixelPoint& a = quad[static_cast<std::size_t>(k)];
    const PixelPoint& b = quad[static_cast<std::size_t>((k + 1) % 4)];
    if ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) < 0) return false;
  }
  return true;
}

// The photo of the square (black 30, paper 220): each pixel the mean of
// kSuper^2 samples, each sample's undistorted position tested against the
// square, then a Gaussian blur of `blur_px`.
Image8 DrawMarker(const CameraModel& lens, double blur_px) {
  const int fine = kSize * kSuper;
  std::vector<cv::Point2d> samples;
  samples.reserve(static_cast<std::size_t>(fine) * fine);
  for (int j = 0; j < fine; ++j) {
    for (int i = 0; i < fine; ++i) samples.emplace_back((i + 0.5) / kSuper - 0.5, (j + 0.5) / kSuper - 0.5);
  }
  std::vector<cv::Point2d> undistorted = samples;
  if (lens.HasDistortion()) {
    const cv::Matx33d k(lens.fx_px, 0, lens.cx_px, 0, lens.fy_px, lens.cy_px, 0, 0, 1);
    const std::vector<double> d(lens.distortion.begin(), lens.distortion.end());
    cv::undistortPoints(samples, undistorted, k, d, cv::noArray(), k,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-10));
  }
  const std::array<PixelPoint, 4> square = TrueCorners();
  cv::Mat level(fine, fine, CV_32F);
  for (int j = 0; j < fine; ++j) {
    for (int i = 0; i < fine; ++i) {
      const cv::Point2d& u = undistorted[static_cast<std::size_t>(j * fine + i)];
      level.at<float>(j, i) = InsideConvex(square, u.x, u.y) ? 30.0f : 220.0f;
    }
  }
  cv::Mat coarse, blurred;
  cv::resize(level, coarse, cv::Size(kSize, kSize), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(coarse, blurred, cv::Size(0, 0), blur_px);
  Image8 image;
  image.width = image.height = kSize;
  image.channels = 1;
  image.pixels.resize(static_cast<std::size_t>(kSize) * kSize);
  for (int j = 0; j < kSize; ++j) {
    for (int i = 0; i < kSize; ++i) {
      image.pixels[static_cast<std::size_t>(j * kSize + i)] = cv::saturate_cast<std::uint8_t>(blurred.at<float>(j, i));
    }
  }
  return image;
}

// Where the detector starts: cornerSubPix's corners, a few tenths of a
// pixel off. (Starting 1.5 px off, the profile's ends no longer reach the
// flat black and white under a 2 px blur, and the corners come out 0.4 px
// off.)
std::array<PixelPoint, 4> RoughCorners(const std::array<PixelPoint, 4>& corners) {
  std::array<PixelPoint, 4> rough = corners;
  const double offsets[4][2] = {{0.3, -0.2}, {-0.15, 0.3}, {0.25, 0.2}, {-0.3, -0.1}};
  for (int k = 0; k < 4; ++k) {
    rough[static_cast<std::size_t>(k)][0] += offsets[k][0];
    rough[static_cast<std::size_t>(k)][1] += offsets[k][1];
  }
  return rough;
}

double WorstError(const std::array<PixelPoint, 4>& found, const std::array<PixelPoint, 4>& truth) {
  double worst = 0;
  for (int k = 0; k < 4; ++k) {
    worst = std::max(worst, std::hypot(found[static_cast<std::size_t>(k)][0] - truth[static_cast<std::size_t>(k)][0],
                                       found[static_cast<std::size_t>(k)][1] - truth[static_cast<std::size_t>(k)][1]));
  }
  return worst;
}

TEST(MarkerEdges, CornersOfABlurredSquareAreItsTrueCorners) {
  const CameraModel none = NominalCameraModel(kSize, kSize);
  const Image8 photo = DrawMarker(none, 1.5);
  const MarkerEdges edges = FindMarkerEdges(photo, RoughCorners(TrueCorners()));
  for (const auto& side : edges.sides) EXPECT_EQ(side.size(), 40u);
  std::array<PixelPoint, 4> corners{};
  ASSERT_TRUE(CornersFromEdges(edges, none, &corners));
  EXPECT_LT(WorstError(corners, TrueCorners()), 0.05) << "px";
}

TEST(MarkerEdges, ThroughALensTheCornersAreTheDistortedTrueOnes) {
  CameraModel lens = NominalCameraModel(kSize, kSize);
  // Strong for a 400 px photo: the marker's sides bow by a few tenths of a
  // pixel, as they do for small markers near a real photo's corners.
  lens.distortion = {-0.02, 0.004, 0.0, 0.0, 0.0};
  const Image8 photo = DrawMarker(lens, 1.5);
  std::array<PixelPoint, 4> truth = TrueCorners();
  for (PixelPoint& p : truth) lens.Distort(p[0], p[1], &p[0], &p[1]);
  const MarkerEdges edges = FindMarkerEdges(photo, RoughCorners(truth));
  std::array<PixelPoint, 4> corners{};
  ASSERT_TRUE(CornersFromEdges(edges, lens, &corners));
  const double with_lens = WorstError(corners, truth);
  // Looser than without a lens: the profiles run across the straight quad
  // between the corners, and where the bowed side lies off its middle their
  // ends do not reach the flat black and white (0.05 px here; profiles
  // twice as long remove most of it).
  EXPECT_LT(with_lens, 0.08) << "px";
  // The sides are curved: straight lines through them miss the corners.
  ASSERT_TRUE(CornersFromEdges(edges, NominalCameraModel(kSize, kSize), &corners));
  EXPECT_GT(WorstError(corners, truth), 3 * with_lens);
}

TEST(MarkerEdges, ALowContrastOrSmallMarkerHasNoCorners) {
  const CameraModel none = NominalCameraModel(kSize, kSize);
  Image8 faint = DrawMarker(none, 2.0);
  for (std::uint8_t& p : faint.pixels) p = static_cast<std::uint8_t>(100 + p / 20);  // 10 levels apart
  std::array<PixelPoint, 4> corners{};
  EXPECT_FALSE(CornersFromEdges(FindMarkerEdges(faint, TrueCorners()), none, &corners));
  // Sides shorter than min_side_px: no points at all.
  std::array<PixelPoint, 4> small = {PixelPoint{100, 100}, PixelPoint{150, 100}, PixelPoint{150, 150},
                                     PixelPoint{100, 150}};
  const MarkerEdges edges = FindMarkerEdges(DrawMarker(none, 2.0), small);
  for (const auto& side : edges.sides) EXPECT_TRUE(side.empty());
  EXPECT_FALSE(CornersFromEdges(edges, none, &corners));
}

TEST(MarkerEdgeOptions, CheckNamesTheViolatedConstraint) {
  const auto error = [](const std::function<void(MarkerEdgeOptions&)>& change) {
    return test::ErrorOf([&] {
      MarkerEdgeOptions o;
      change(o);
      o.Check();
    });
  };
  EXPECT_EQ(error([](MarkerEdgeOptions&) {}), "");
  EXPECT_THAT(error([](MarkerEdgeOptions& o) { o.side_fraction = 1.0; }), ::testing::HasSubstr("side_fraction must be in (0, 1)"));
  EXPECT_THAT(error([](MarkerEdgeOptions& o) { o.points_per_side = 1; }), ::testing::HasSubstr("points_per_side must be >= 2"));
  EXPECT_THAT(error([](MarkerEdgeOptions& o) { o.min_contrast = 0; }), ::testing::HasSubstr("min_contrast must be > 0"));
  EXPECT_THAT(error([](MarkerEdgeOptions& o) { o.min_side_px = 20; }),
              ::testing::HasSubstr("min_side_px must be >= 4 profile_half_length_px"));
  EXPECT_THAT(error([](MarkerEdgeOptions& o) { o.min_points_per_side = 41; }),
              ::testing::HasSubstr("min_points_per_side must be in [2, points_per_side]"));
}

}  // namespace
}  // namespace brushlab
