#include "calibration/footprint_crop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <opencv2/imgcodecs.hpp>

#include "datasets/error.h"
#include "imaging/photo_io.h"

namespace brushlab {
namespace {

// A 25 x 25 mm sheet's top view at 10 px/mm whose red is the pixel's column
// and green its row: a crop's pixels say where they were sampled (bilinear
// interpolation reproduces a linear ramp).
TopView RampView() {
  TopView view;
  view.px_per_mm = 10.0;
  view.image.height = 250;
  view.image.width = 250;
  view.image.channels = 3;
  view.image.pixels.resize(250 * 250 * 3);
  for (int r = 0; r < 250; ++r) {
    for (int c = 0; c < 250; ++c) {
      view.image.pixels[(r * 250 + c) * 3] = static_cast<std::uint8_t>(c);
      view.image.pixels[(r * 250 + c) * 3 + 1] = static_cast<std::uint8_t>(r);
    }
  }
  return view;
}

TEST(FootprintCrop, BoxCoversThePointsAndTheMargin) {
  FootprintCropOptions options;
  options.margin_mm = 1.0;
  options.px_per_mm = 10.0;
  const FootprintCropBox box = FootprintCropBoxAround({{-2, -3}, {2, 1}, {NAN, 5}}, options);
  EXPECT_DOUBLE_EQ(box.u_min, -3.0);
  EXPECT_DOUBLE_EQ(box.v_max, 2.0);
  EXPECT_EQ(box.width, 61);
  EXPECT_EQ(box.height, 61);
  // Nothing found: a mid-grid footprint's box around the dwell position.
  const FootprintCropBox none = FootprintCropBoxAround({}, options);
  EXPECT_DOUBLE_EQ(none.u_min, -7.0);
  EXPECT_DOUBLE_EQ(none.v_max, 5.0);
  // A large crop keeps within max_pixels by lowering the resolution.
  options.max_pixels = 1000;
  const FootprintCropBox small = FootprintCropBoxAround({{-2, -3}, {2, 1}}, options);
  EXPECT_LT(small.px_per_mm, 10.0);
  EXPECT_NEAR(6.0 * 6.0 * small.px_per_mm * small.px_per_mm, 1000.0, 1e-6);
  EXPECT_LE((small.width - 1) * (small.height - 1), 1000 + 2 * 32);  // each side rounded up
  options.px_per_mm = 0;
  EXPECT_THROW(FootprintCropBoxAround({}, options), Error);
}

TEST(FootprintCrop, EveryPixelSamplesTheSheetPointOfItsFootprintCoordinates) {
  const TopView view = RampView();
  const double sheet_height_mm = 25.0, x0 = 12.0, y0 = 10.0;
  FootprintCropOptions options;
  options.margin_mm = 1.0;
  options.px_per_mm = 10.0;
  const FootprintCropBox box = FootprintCropBoxAround({{-2, -3}, {2, 1}}, options);
  for (double direction_deg : {90.0, 0.0, 30.0, -135.0}) {
    const Image8 crop = CropTopView(view, sheet_height_mm, x0, y0, direction_deg, box);
    ASSERT_EQ(crop.width, static_cast<std::uint64_t>(box.width));
    ASSERT_EQ(crop.height, static_cast<std::uint64_t>(box.height));
    ASSERT_EQ(crop.channels, 3u);
    const double phi = direction_deg * std::numbers::pi / 180.0;
    for (int r = 0; r < box.height; r += 7) {
      for (int c = 0; c < box.width; c += 5) {
        // docs/design.md: +v along travel, +u to its right seen from above.
        const double u = box.u_min + c / box.px_per_mm, v = box.v_max - r / box.px_per_mm;
        const double x = x0 + v * std::cos(phi) + u * std::sin(phi);
        const double y = y0 + v * std::sin(phi) - u * std::cos(phi);
        const double col = x * view.px_per_mm - 0.5, row = (sheet_height_mm - y) * view.px_per_mm - 0.5;
        const std::uint8_t* p = &crop.pixels[(static_cast<std::size_t>(r) * crop.width + c) * 3];
        EXPECT_NEAR(p[0], col, 0.6) << direction_deg << " deg, crop (" << c << ", " << r << ")";
        EXPECT_NEAR(p[1], row, 0.6) << direction_deg << " deg, crop (" << c << ", " << r << ")";
      }
    }
  }
}

TEST(FootprintCrop, OutsideTheViewIsGrey) {
  const TopView view = RampView();
  const FootprintCropBox box = FootprintCropBoxAround({{-1, -1}, {1, 1}});
  const Image8 crop = CropTopView(view, 25.0, 100.0, 100.0, 90.0, box);
  for (std::uint8_t value : crop.pixels) ASSERT_EQ(value, 128);
}

TEST(FootprintCrop, PngDecodesToThePixels) {
  const TopView view = RampView();
  const std::vector<std::uint8_t> png = EncodePng(view.image);
  ASSERT_GT(png.size(), 8u);
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(decoded.rows, 250);
  ASSERT_EQ(decoded.channels(), 3);
  // OpenCV decodes to BGR; the image is RGB.
  EXPECT_EQ(decoded.at<cv::Vec3b>(17, 200)[2], 200);
  EXPECT_EQ(decoded.at<cv::Vec3b>(17, 200)[1], 17);
  Image8 gray;
  gray.height = 2, gray.width = 3, gray.channels = 1, gray.pixels = {0, 10, 20, 30, 40, 250};
  const cv::Mat g = cv::imdecode(EncodePng(gray), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(g.channels(), 1);
  EXPECT_EQ(g.at<std::uint8_t>(1, 2), 250);
}

}  // namespace
}  // namespace brushlab
