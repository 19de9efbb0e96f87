// The photo's optics, measured on rendered photos of one marker's straight
// edge by the slanted-edge method (ISO 12233): every pixel near the edge is
// placed by its distance from the true edge (the true homography), so the
// edge's profile is sampled far finer than the pixels.

#include "acquisition/virtual/photo_optics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <opencv2/core.hpp>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_renderer.h"

namespace brushlab {
namespace {

// A 60 x 40 mm sheet with one 20 mm marker at its centre: its left side
// (x = 20 mm) is a straight edge from black (marker) to paper.
SheetPlan OneMarkerSheet() {
  SheetPlan sheet;
  sheet.width_mm = 60.0;
  sheet.height_mm = 40.0;
  sheet.markers = {{0, 30.0, 20.0, 20.0}};
  return sheet;
}

// A clean photo from straight above, turned 3 deg so that the edge is
// slanted across the pixels; no texture, light falloff or noise.
PhotoOptions CleanPhoto() {
  PhotoOptions o;
  o.width_px = 640;
  o.height_px = 440;
  o.tilt_deg = 0.0;
  o.roll_deg = 3.0;
  o.vignette = 0.0;
  o.light_gradient = 0.0;
  o.paper_texture = 0.0;
  o.noise_sigma = 0.0;
  o.color = false;
  o.blur_sigma_px = 0.0;
  return o;
}

BrushProfile NoBleed() {
  BrushProfile profile;
  profile.ink.bleed_mm = 0.0;
  profile.ink.body_variation = 0.0;
  return profile;
}

// The edge profile across x = 20 mm (y in [14, 26] mm): brightness scaled to
// 0 (marker) .. 1 (paper), in bins of 0.1 px of signed distance from the
// edge (> 0 on the paper). Also each photo row's 50 % crossing's distance
// from the true edge, px.
struct EdgeProfile {
  std::map<int, double> esf;  // bin (distance / 0.1 px) -> level
  std::vector<double> row_offsets_px;

  double At(double x_px) const {
    const auto it = esf.find(static_cast<int>(std::lround(x_px / 0.1)));
    return it == esf.end() ? std::nan("") : it->second;
  }
  // Where the profile first crosses `level`, px (linear between bins).
  double Crossing(double level) const {
    for (auto it = esf.begin(); std::next(it) != esf.end(); ++it) {
      const auto next = std::next(it);
      if (it->second < level && next->second >= level) {
        return 0.1 * (it->first + (level - it->second) / (next->second - it->second));
      }
    }
    return std::nan("");
  }
  // Standard deviation of the line-spread function (the profile's
  // derivative) within +-range px, px.
  double SpreadPx(double range) const {
    double sum = 0, mean = 0, second = 0;
    for (auto it = esf.begin(); std::next(it) != esf.end(); ++it) {
      const double x = 0.1 * (it->first + 0.5);
      if (std::abs(x) > range) continue;
      const double w = std::next(it)->second - it->second;
      sum += w;
      mean += w * x;
      second += w * x * x;
    }
    mean /= sum;
    return std::sqrt(second / sum - mean * mean);
  }
};

EdgeProfile MeasureEdge(const PhotoOptions& photo) {
  const SheetPlan sheet = OneMarkerSheet();
  const RenderedPhoto rendered = RenderSheetPhoto(sheet, {}, NoBleed(), photo);
  const cv::Mat image(static_cast<int>(rendered.image.height), static_cast<int>(rendered.image.width),
                      CV_8UC1, const_cast<std::uint8_t*>(rendered.image.pixels.data()));
  cv::Matx33d h;
  for (int i = 0; i < 9; ++i) h.val[i] = rendered.photo_from_sheet[static_cast<std::size_t>(i)];
  const cv::Matx33d sheet_from_photo = h.inv();
  // Photo px per mm (straight above: the same everywhere and in every
  // direction).
  double x0, y0, x1, y1;
  ApplyHomography(rendered.photo_from_sheet, 20.0, 20.0, &x0, &y0);
  ApplyHomography(rendered.photo_from_sheet, 21.0, 20.0, &x1, &y1);
  const double px_per_mm = std::hypot(x1 - x0, y1 - y0);
  // Levels well away from the edge.
  // The marker's border cell is 3.3 mm wide: black 1.5 mm inside.
  const double black = image.at<std::uint8_t>(static_cast<int>(y0), static_cast<int>(x0 + 1.5 * px_per_mm));
  const double paper = image.at<std::uint8_t>(static_cast<int>(y0), static_cast<int>(x0 - 5 * px_per_mm));
  std::map<int, std::pair<double, int>> bins;
  std::map<int, std::vector<std::pair<double, double>>> rows;  // row -> (distance, level)
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const cv::Vec3d q = sheet_from_photo * cv::Vec3d(c, r, 1.0);
      const double x = q[0] / q[2], y = q[1] / q[2];
      const double distance_px = (20.0 - x) * px_per_mm;
      if (y < 14.0 || y > 26.0 || std::abs(distance_px) > 10.0) continue;
      const double level = (image.at<std::uint8_t>(r, c) - black) / (paper - black);
      auto& bin = bins[static_cast<int>(std::lround(distance_px / 0.1))];
      bin.first += level;
      ++bin.second;
      rows[r].push_back({distance_px, level});
    }
  }
  EdgeProfile profile;
  for (const auto& [bin, sum] : bins) profile.esf[bin] = sum.first / sum.second;
  for (auto& [r, samples] : rows) {
    std::sort(samples.begin(), samples.end());
    for (std::size_t i = 0; i + 1 < samples.size(); ++i) {
      const auto& [da, la] = samples[i];
      const auto& [db, lb] = samples[i + 1];
      if (la < 0.5 && lb >= 0.5 && db - da < 1.5) {
        profile.row_offsets_px.push_back(da + (0.5 - la) / (lb - la) * (db - da));
        break;
      }
    }
  }
  return profile;
}

double Rms(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / values.size());
}

// A defocus disc has a hard edge to its spread: the edge's profile is flat
// a pixel beyond the radius, where a Gaussian of the same 25-75 % width
// still lacks percents; a Gaussian blur of that width does.
TEST(PhotoOptics, DefocusDiscEdgeIsNotGaussian) {
  constexpr double kRadius = 5.0;
  PhotoOptions disc = CleanPhoto();
  disc.defocus_radius_px = kRadius;
  const EdgeProfile e = MeasureEdge(disc);
  EXPECT_NEAR(e.Crossing(0.5), 0.0, 0.15) << "the edge stays where it is, px";
  const double sigma_equal = (e.Crossing(0.75) - e.Crossing(0.25)) / 1.349;
  EXPECT_GT(sigma_equal, 0.5 * kRadius);
  EXPECT_LT(sigma_equal, 0.7 * kRadius);
  const double x = kRadius + 1.2;
  const double gaussian_lack = 0.5 * std::erfc(x / (sigma_equal * std::sqrt(2.0)));
  EXPECT_GT(gaussian_lack, 0.015);
  EXPECT_LT(1.0 - e.At(x), 0.005) << "paper side, " << x << " px from the edge";
  EXPECT_LT(e.At(-x), 0.005) << "marker side";

  PhotoOptions gauss = CleanPhoto();
  gauss.blur_sigma_px = sigma_equal;
  const EdgeProfile g = MeasureEdge(gauss);
  EXPECT_GT(1.0 - g.At(x), 0.01) << "a Gaussian's profile is not flat there";
}

// A slight motion smear along the edge leaves it sharp; across it, it
// widens the edge by its length (a box: spread length / sqrt(12)).
TEST(PhotoOptics, MotionSmearsAlongItsDirection) {
  PhotoOptions along = CleanPhoto();
  along.motion_length_px = 4.0;
  along.motion_deg = 93.0;  // image y, the edge's direction (roll 3 deg)
  PhotoOptions across = along;
  across.motion_deg = 3.0;
  const double sharp = MeasureEdge(CleanPhoto()).SpreadPx(5.0);
  EXPECT_NEAR(MeasureEdge(along).SpreadPx(5.0), sharp, 0.1);
  const double smeared = MeasureEdge(across).SpreadPx(5.0);
  EXPECT_NEAR(smeared * smeared - sharp * sharp, 16.0 / 12.0, 0.25);
}

// A sharp photo whose sensor integrates over its pixels: the edge's spread
// is the Gaussian's with a pixel's square (variance sigma^2 + 1/12), and
// the edge follows the true line in every row, not the ink raster's steps.
TEST(PhotoOptics, AreaSampledSharpPhotoHasThePsfsEdgeWidth) {
  constexpr double kSigma = 0.4;
  PhotoOptions sharp = CleanPhoto();
  sharp.blur_sigma_px = kSigma;
  sharp.sensor_supersampling = 3;
  const EdgeProfile e = MeasureEdge(sharp);
  EXPECT_NEAR(e.Crossing(0.5), 0.0, 0.1);
  EXPECT_NEAR(e.SpreadPx(3.0), std::sqrt(kSigma * kSigma + 1.0 / 12.0), 0.07);

  PhotoOptions point_sampled = sharp;
  point_sampled.sensor_supersampling = 1;
  const EdgeProfile p = MeasureEdge(point_sampled);
  ASSERT_GT(e.row_offsets_px.size(), 50u);
  ASSERT_GT(p.row_offsets_px.size(), 50u);
  EXPECT_LT(Rms(e.row_offsets_px), 0.6 * Rms(p.row_offsets_px))
      << "rows' edge offsets from the true line, px";
}

TEST(PhotoOptics, KernelsAreNormalisedAndCentred) {
  for (const cv::Mat& k : {PsfKernel(0.0, 2.5, 0.0, 0.0), PsfKernel(0.7, 1.0, 3.0, 30.0)}) {
    EXPECT_EQ(k.rows % 2, 1);
    EXPECT_NEAR(cv::sum(k)[0], 1.0, 1e-5);
    double mx = 0, my = 0;
    for (int r = 0; r < k.rows; ++r) {
      for (int c = 0; c < k.cols; ++c) {
        mx += k.at<float>(r, c) * (c - k.cols / 2);
        my += k.at<float>(r, c) * (r - k.rows / 2);
      }
    }
    EXPECT_NEAR(mx, 0.0, 1e-3);
    EXPECT_NEAR(my, 0.0, 1e-3);
  }
}

TEST(PhotoOptics, BadOptionsAreRefused) {
  PhotoOptions o;
  o.sensor_supersampling = 5;
  EXPECT_ANY_THROW(o.Check());
  o = PhotoOptions();
  o.defocus_radius_px = -1.0;
  EXPECT_ANY_THROW(o.Check());
}

}  // namespace
}  // namespace brushlab
