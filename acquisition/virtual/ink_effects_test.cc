// Feathering and mottled drying, measured on the clean top view of one
// straight stroke against the same stroke without them.

#include "acquisition/virtual/ink_effects.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/virtual_brush.h"

namespace brushlab {
namespace {

constexpr double kPxPerMm = 20.0;
constexpr double kPressureMm = 6.0;
constexpr double kInclinationDeg = 20.0;

SheetPlan Sheet() {
  SheetPlan sheet;
  sheet.width_mm = 100.0;
  sheet.height_mm = 60.0;
  return sheet;
}

// Along +x at y = 30 mm from x = 20 to 60 mm, dwelling 3 s at the end.
std::vector<InkTrace> Stroke() {
  InkTrace trace{0, {}};
  for (int i = 0; i <= 80; ++i) {
    ContactSample s;
    s.x_mm = 20.0 + 0.5 * i;
    s.y_mm = 30.0;
    s.pressure_mm = kPressureMm;
    s.inclination_deg = kInclinationDeg;
    s.heading_deg = 0.0;
    s.dwell_s = i == 80 ? 3.0 : 0.0;
    trace.samples.push_back(s);
  }
  return {trace};
}

cv::Mat TopView(const BrushProfile& profile, std::uint64_t seed = 1) {
  TopViewOptions o;
  o.px_per_mm = kPxPerMm;
  o.seed = seed;
  const RenderedPhoto view = RenderTopView(Sheet(), Stroke(), profile, o);
  return cv::Mat(static_cast<int>(view.image.height), static_cast<int>(view.image.width), CV_8UC1,
                 const_cast<std::uint8_t*>(view.image.pixels.data()))
      .clone();
}

int Row(double y_mm) { return static_cast<int>(std::lround((60.0 - y_mm) * kPxPerMm - 0.5)); }
int Col(double x_mm) { return static_cast<int>(std::lround(x_mm * kPxPerMm - 0.5)); }

TEST(InkEffects, HaloDarkensThePaperBeyondTheMarkAndLeavesTheMark) {
  BrushProfile plain;
  BrushProfile feathered = plain;
  feathered.ink.halo_mm = 0.4;
  feathered.ink.halo_darkening = 0.15;
  const cv::Mat before = TopView(plain);
  const cv::Mat after = TopView(feathered);
  // The mark's own pixels are untouched; only paper changed.
  int changed = 0;
  for (int r = 0; r < before.rows; ++r) {
    for (int c = 0; c < before.cols; ++c) {
      if (before.at<std::uint8_t>(r, c) < 255) {
        ASSERT_EQ(after.at<std::uint8_t>(r, c), before.at<std::uint8_t>(r, c)) << r << ", " << c;
      } else if (after.at<std::uint8_t>(r, c) != 255) {
        ++changed;
      }
    }
  }
  EXPECT_GT(changed, 1000);
  // Across the body's upper side at x = 30 mm: the side is at half the
  // width above the path.
  const double edge_y = 30.0 + 0.5 * TrueFootprintSize(plain, kPressureMm, kInclinationDeg).width_mm;
  const int c = Col(30.0);
  const auto darkening_at = [&](double beyond_mm) {
    return 1.0 - after.at<std::uint8_t>(Row(edge_y + beyond_mm), c) / 255.0;
  };
  // Just beyond the mark: a pixel wholly outside it (the raster inks a
  // pixel by the share of it the footprint covers).
  const double just_beyond = 1.0 / kPxPerMm + 0.01;
  EXPECT_GT(darkening_at(just_beyond), 0.10);
  EXPECT_LE(darkening_at(just_beyond), 0.15 + 1e-9);
  EXPECT_GT(darkening_at(0.2), 0.03);
  EXPECT_LT(darkening_at(0.2), darkening_at(just_beyond));
  EXPECT_LT(darkening_at(0.6), 0.005);
  // The mark's 50 % edge (halfway between the body and the paper next to
  // it) is where the outline is, within a raster pixel.
  const double body = after.at<std::uint8_t>(Row(30.0), c);
  const double paper_next = after.at<std::uint8_t>(Row(edge_y + just_beyond), c);
  double crossing_y = std::nan("");
  for (int r = Row(30.0); r > Row(edge_y + 1.0); --r) {
    const double level = after.at<std::uint8_t>(r, c);
    if (level >= 0.5 * (body + paper_next)) {
      crossing_y = 60.0 - (r + 0.5) / kPxPerMm;
      break;
    }
  }
  EXPECT_NEAR(crossing_y, edge_y, 1.0 / kPxPerMm);
}

TEST(InkEffects, MottleVariesTheDwellDarkeningAtMillimetreScale) {
  BrushProfile plain;
  BrushProfile mottled = plain;
  mottled.ink.dwell_mottle = 0.3;
  mottled.ink.mottle_scale_mm = 1.0;
  const cv::Mat before = TopView(plain);
  const cv::Mat after = TopView(mottled);
  const double body = 255.0 * plain.ink.body_transmittance;
  std::vector<double> relative;  // darkening over the body, relative to the even one
  for (int r = 0; r < before.rows; ++r) {
    for (int c = 0; c < before.cols; ++c) {
      const double b = before.at<std::uint8_t>(r, c);
      const double a = after.at<std::uint8_t>(r, c);
      if (b >= std::round(body)) {
        ASSERT_EQ(a, b) << "only the dwell footprint changes, " << r << ", " << c;
      } else {
        relative.push_back((std::round(body) - a) / (std::round(body) - b));
      }
    }
  }
  ASSERT_GT(relative.size(), 10000u);
  double mean = 0, var = 0;
  for (double x : relative) mean += x / relative.size();
  for (double x : relative) var += (x - mean) * (x - mean) / relative.size();
  // The footprint holds a few dozen patches: their mean is 1 to about
  // 0.3 / sqrt(12).
  EXPECT_NEAR(mean, 1.0, 0.2);
  EXPECT_NEAR(std::sqrt(var), 0.3, 0.12);
  // Patches of about a millimetre: neighbours 0.1 mm apart agree, points
  // 5 mm apart do not.
  const auto relative_at = [&](double x, double y) {
    const double b = before.at<std::uint8_t>(Row(y), Col(x));
    return (std::round(body) - after.at<std::uint8_t>(Row(y), Col(x))) / (std::round(body) - b);
  };
  double near = 0, far = 0;
  int n = 0;
  for (double x = 50.0; x <= 56.0; x += 0.5) {
    near += std::abs(relative_at(x, 30.0) - relative_at(x + 0.1, 30.0));
    far += std::abs(relative_at(x, 29.0) - relative_at(x - 5.0, 31.0));
    ++n;
  }
  EXPECT_LT(near / n, 0.5 * far / n);
  // Another seed, another pattern.
  EXPECT_GT(cv::norm(after, TopView(mottled, 2), cv::NORM_L1), 1000.0);
}

}  // namespace
}  // namespace brushlab
