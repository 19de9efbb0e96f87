// The homography and lens fitted to marker corners, against the renderer's
// true camera (acquisition/virtual/sheet_renderer.h PhotoGeometry): corners placed
// exactly, then with noise, then with a marker at the wrong place; compared
// by where the fit sees the sheet, not by its coefficients.

#include "calibration/marker_lens_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "datasets/session.h"

namespace brushlab {
namespace {

using Point = std::array<double, 2>;

struct Corners {
  std::vector<Point> sheet_mm;
  std::vector<Point> photo_px;
};

// The plan's marker corners as the true camera sees them, with Gaussian
// noise of `sigma_px` per coordinate.
Corners TrueCorners(const SheetPlan& sheet, const PhotoGeometry& truth, double sigma_px,
                    std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Corners c;
  for (const Marker& m : sheet.markers) {
    const double h = m.size_mm / 2;
    for (const auto& [x, y] : std::vector<Point>{{m.x_mm - h, m.y_mm + h},
                                                 {m.x_mm + h, m.y_mm + h},
                                                 {m.x_mm + h, m.y_mm - h},
                                                 {m.x_mm - h, m.y_mm - h}}) {
      double col = 0, row = 0;
      truth.PhotoPoint(x, y, &col, &row);
      c.sheet_mm.push_back({x, y});
      c.photo_px.push_back({col + sigma_px * noise(random), row + sigma_px * noise(random)});
    }
  }
  return c;
}

// The worst distance over the stroke area between where the fit and the
// truth see a sheet point, photo px.
double WorstMappingError(const SheetCameraFit& fit, const PhotoGeometry& truth,
                         const SheetPlan& sheet) {
  double worst = 0.0;
  for (double x = 10; x <= sheet.width_mm - 10; x += 10) {
    for (double y = 35; y <= sheet.height_mm - 35; y += 10) {
      const auto& h = fit.image_from_sheet;
      const double w = h[6] * x + h[7] * y + h[8];
      double col = (h[0] * x + h[1] * y + h[2]) / w, row = (h[3] * x + h[4] * y + h[5]) / w;
      fit.camera.Distort(col, row, &col, &row);
      double tc = 0, tr = 0;
      truth.PhotoPoint(x, y, &tc, &tr);
      worst = std::max(worst, std::hypot(col - tc, row - tr));
    }
  }
  return worst;
}

PhotoOptions WideAngle(double k1, double k2 = 0.0, double p1 = 0.0, double p2 = 0.0) {
  PhotoOptions o;
  o.focal_length_mm = 20.0;
  o.k1 = k1;
  o.k2 = k2;
  o.p1 = p1;
  o.p2 = p2;
  return o;
}

const SheetPlan& DefaultSheet() {
  static const Plan* plan = new Plan(MakeGridPlan(GridOptions(), LayoutOptions()));
  return plan->sheets[0];
}

TEST(MarkerLensFit, ExactCornersOfABarrelLensGiveTheTrueMapping) {
  const PhotoOptions options = WideAngle(-0.0301);
  const PhotoGeometry truth(DefaultSheet(), options);
  const Corners c = TrueCorners(DefaultSheet(), truth, 0.0, 1);
  SheetCameraFit fit;
  ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px,
                             CameraModel(), 3.0, LensFitOptions(), &fit));
  EXPECT_EQ(fit.camera.source, CameraModelSource::kSelf) << fit.selection;
  EXPECT_EQ(fit.num_inliers, static_cast<int>(c.sheet_mm.size()));
  EXPECT_LT(fit.rms_px, 0.01);
  EXPECT_GT(fit.rms_before_distortion_px, 1.0);
  EXPECT_LT(WorstMappingError(fit, truth, DefaultSheet()), 0.1) << fit.selection;
}

TEST(MarkerLensFit, NoisyCornersOfABarrelLensGiveTheMappingWithinTheirNoise) {
  const PhotoOptions options = WideAngle(-0.0301);
  const PhotoGeometry truth(DefaultSheet(), options);
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Corners c = TrueCorners(DefaultSheet(), truth, 0.2, seed);
    SheetCameraFit fit;
    ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px,
                               CameraModel(), 3.0, LensFitOptions(), &fit));
    EXPECT_EQ(fit.num_inliers, static_cast<int>(c.sheet_mm.size())) << fit.selection;
    worst = std::max(worst, WorstMappingError(fit, truth, DefaultSheet()));
  }
  EXPECT_LT(worst, 0.25) << "px";
}

// Model selection: corners of a pinhole (with the noise of real corners)
// keep no lens.
TEST(MarkerLensFit, UndistortedCornersGetNoLens) {
  PhotoOptions options;
  const PhotoGeometry truth(DefaultSheet(), options);
  int with_lens = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Corners c = TrueCorners(DefaultSheet(), truth, 0.1, seed);
    SheetCameraFit fit;
    ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px,
                               CameraModel(), 3.0, LensFitOptions(), &fit));
    with_lens += fit.camera.source != CameraModelSource::kNone;
    EXPECT_EQ(fit.rms_px, fit.rms_before_distortion_px);
    EXPECT_LT(WorstMappingError(fit, truth, DefaultSheet()), 0.2);
  }
  EXPECT_EQ(with_lens, 0);
}

// Radial and tangential terms in the data: the mapping is found with all
// corners kept.
TEST(MarkerLensFit, TangentialDistortionIsFittedWhereTheCornersCarryIt) {
  const PhotoOptions options = WideAngle(-0.04, 0.01, 1.5e-3, -1e-3);
  const PhotoGeometry truth(DefaultSheet(), options);
  const Corners c = TrueCorners(DefaultSheet(), truth, 0.05, 3);
  SheetCameraFit fit;
  ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px,
                             CameraModel(), 3.0, LensFitOptions(), &fit));
  EXPECT_NE(fit.camera.distortion[2], 0.0) << fit.selection;
  EXPECT_NE(fit.camera.distortion[3], 0.0) << fit.selection;
  EXPECT_EQ(fit.num_inliers, static_cast<int>(c.sheet_mm.size())) << fit.selection;
  EXPECT_LT(WorstMappingError(fit, truth, DefaultSheet()), 0.2) << fit.selection;
  // Without the tangential terms the fit is worse.
  LensFitOptions radial;
  radial.allow_tangential = false;
  SheetCameraFit radial_fit;
  ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px,
                             CameraModel(), 3.0, radial, &radial_fit));
  EXPECT_GT(radial_fit.rms_px, 2.0 * fit.rms_px) << radial_fit.selection;
}

// A marker found at the wrong place (a stray print of its id) is left out
// and the rest fit as without it.
TEST(MarkerLensFit, AMarkerAtTheWrongPlaceIsLeftOut) {
  const PhotoOptions options = WideAngle(-0.0301);
  const PhotoGeometry truth(DefaultSheet(), options);
  Corners c = TrueCorners(DefaultSheet(), truth, 0.05, 5);
  for (int i = 8; i < 12; ++i) c.photo_px[static_cast<std::size_t>(i)][0] += 60.0;
  SheetCameraFit fit;
  ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px,
                             CameraModel(), 3.0, LensFitOptions(), &fit));
  for (int i = 0; i < static_cast<int>(c.sheet_mm.size()); ++i) {
    EXPECT_EQ(fit.inlier[static_cast<std::size_t>(i)], i < 8 || i >= 12) << "corner " << i;
  }
  EXPECT_EQ(fit.camera.source, CameraModelSource::kSelf);
  EXPECT_LT(WorstMappingError(fit, truth, DefaultSheet()), 0.2) << fit.selection;
}

// A calibrated camera's lens is used as it is: the corners undistorted by
// it, the homography fitted in undistorted pixels.
TEST(MarkerLensFit, ACameraFileIsUsedAsItIs) {
  const PhotoOptions options = WideAngle(-0.0301, 0.0, 2e-4, -1e-4);
  const PhotoGeometry truth(DefaultSheet(), options);
  const Corners c = TrueCorners(DefaultSheet(), truth, 0.05, 7);
  CameraModel camera;
  camera.source = CameraModelSource::kFile;
  camera.width_px = options.width_px;
  camera.height_px = options.height_px;
  camera.fx_px = camera.fy_px = truth.camera_matrix()[0];
  camera.cx_px = truth.camera_matrix()[2];
  camera.cy_px = truth.camera_matrix()[5];
  camera.distortion = truth.distortion();
  SheetCameraFit fit;
  ASSERT_TRUE(FitSheetCamera(c.sheet_mm, c.photo_px, options.width_px, options.height_px, camera,
                             3.0, LensFitOptions(), &fit));
  EXPECT_EQ(fit.camera.source, CameraModelSource::kFile);
  EXPECT_EQ(fit.camera.distortion, camera.distortion);
  EXPECT_LT(WorstMappingError(fit, truth, DefaultSheet()), 0.1);
  EXPECT_GT(fit.rms_before_distortion_px, 1.0);
}

}  // namespace
}  // namespace brushlab
