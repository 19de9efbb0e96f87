// The benchmark's close-up on the small sheet's photo through the renderer's
// true homography: the photo resampled in the true footprint frame (the
// footprint dark where the truth puts it, paper ahead of it), the truth in
// green and the extraction in red where their vertices are.

#include "calibration/benchmark_overlay.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"
#include "imaging/photo_io.h"
#include "tests/small_sheet_photo.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

constexpr double kPxPerMm = 60.0;  // the close-up's documented resolution

TEST(BenchmarkOverlay, ShowsTheFootprintAndBothOutlinesInTheTrueFrame) {
  const test::SmallSheetPhoto& r = test::SharedSmallSheetPhoto();
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  SheetHomography truth;
  std::copy(r.photo.photo_from_sheet.begin(), r.photo.photo_from_sheet.end(), truth.image_from_sheet.begin());
  const PlannedStroke& stroke = r.plan.strokes[4];
  ASSERT_EQ(stroke.sheet, 0);
  const FootprintVertices true_vertices = TrueVertices(r.profile, stroke.pressure_mm, stroke.inclination_deg);
  const std::vector<Point2> outline = FootprintOutline(r.profile, stroke.pressure_mm, stroke.inclination_deg, 256);
  // An extraction 0.5 mm to the right of the truth.
  FootprintExtraction extracted;
  extracted.found = true;
  for (int k = 0; k < 8; ++k) {
    extracted.vertices[static_cast<std::size_t>(k)] = {true_vertices[static_cast<std::size_t>(k)].u + 0.5,
                                                       true_vertices[static_cast<std::size_t>(k)].v};
  }
  test::TempDir dir;
  const std::string path = dir.File("overlay.png");
  WriteBenchmarkOverlay(gray, truth, stroke, 0.0, r.profile, extracted, path);

  const cv::Mat out = cv::imread(path, cv::IMREAD_COLOR);  // BGR
  ASSERT_FALSE(out.empty());
  double u_lo = 1e9, u_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  for (const Point2& q : outline) {
    u_lo = std::min(u_lo, q.u), u_hi = std::max(u_hi, q.u);
    v_lo = std::min(v_lo, q.v), v_hi = std::max(v_hi, q.v);
  }
  // 1 mm each side, 1.5 mm behind, 1 mm ahead.
  EXPECT_EQ(out.cols, static_cast<int>((u_hi - u_lo + 2.0) * kPxPerMm));
  EXPECT_EQ(out.rows, static_cast<int>((v_hi - v_lo + 2.5) * kPxPerMm));
  const auto pixel = [&](double u, double v) {
    const int col = static_cast<int>(std::lround((u - (u_lo - 1.0)) * kPxPerMm));
    const int row = static_cast<int>(std::lround(((v_hi + 1.0) - v) * kPxPerMm));
    return out.at<cv::Vec3b>(std::clamp(row, 0, out.rows - 1), std::clamp(col, 0, out.cols - 1));
  };
  // Travel up: the paper ahead of the footprint is bright, the footprint
  // (half way between its tip and its front) dark.
  const Point2 centre = FootprintCentre(true_vertices);
  const cv::Vec3b paper = pixel(centre.u, v_hi + 0.8);
  const cv::Vec3b ink = pixel(centre.u, 0.5 * (true_vertices[0].v + true_vertices[4].v));
  EXPECT_GT(paper[1], ink[1] + 100) << "paper " << paper << ", footprint " << ink;
  // The vertices' circles (3 px radius): green for the truth, red for the
  // extraction.
  for (int k : {2, 6}) {
    const Point2 t = true_vertices[static_cast<std::size_t>(k)];
    const cv::Vec3b green = pixel(t.u, t.v + 3.0 / kPxPerMm);
    EXPECT_GT(green[1], 120) << "vertex " << k + 1 << ": " << green;
    EXPECT_LT(green[2], 80) << "vertex " << k + 1 << ": " << green;
    const cv::Vec3b red = pixel(t.u + 0.5, t.v + 3.0 / kPxPerMm);
    EXPECT_GT(red[2], 150) << "vertex " << k + 1 << ": " << red;
    EXPECT_LT(red[1], 80) << "vertex " << k + 1 << ": " << red;
  }
}

TEST(BenchmarkOverlay, AnUnwritablePathIsNamed) {
  Image8 blank;
  blank.width = 200;
  blank.height = 100;
  blank.pixels.assign(200 * 100, 200);
  SheetHomography identity;
  identity.image_from_sheet = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  PlannedStroke stroke;
  stroke.x_mm = 100;
  stroke.y_mm = 50;
  stroke.pressure_mm = 4;
  stroke.inclination_deg = 10;
  test::TempDir dir;
  try {
    WriteBenchmarkOverlay(blank, identity, stroke, 0.0, LoadBrushProfile("fresh"), FootprintExtraction(),
                          dir.File("no/such/folder/o.png"));
    ADD_FAILURE() << "written";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("o.png"));
  }
}

}  // namespace
}  // namespace brushlab
