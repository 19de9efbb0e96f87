// Camera calibration from ChArUco boards photographed by the virtual camera
// through a known lens (acquisition/virtual/sheet_renderer.h PhotoGeometry): judged by
// how well the calibrated model straightens the true image of a new view
// (its residual to a pinhole), not by its coefficients.

#include "calibration/charuco_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "acquisition/virtual/sheet_renderer.h"
#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::brushlab::test::TempDir;

CharucoBoardOptions SmallBoard() {
  CharucoBoardOptions board;
  board.px_per_mm = 8.0;
  board.square_mm = 30.0;
  board.marker_mm = 22.0;
  return board;
}

// The lens of these tests: wide-angle, barrel, a little decentred.
PhotoOptions Camera(double tilt_deg, double azimuth_deg, double roll_deg, std::uint64_t seed) {
  PhotoOptions o;
  o.width_px = 2400;
  o.height_px = 1600;
  o.focal_length_mm = 20.0;
  o.k1 = -0.05;
  o.k2 = 0.01;
  o.p1 = 3e-4;
  o.p2 = -2e-4;
  o.tilt_deg = tilt_deg;
  o.azimuth_deg = azimuth_deg;
  o.roll_deg = roll_deg;
  o.margin_fraction = 0.02;
  o.color = false;
  o.seed = seed;
  return o;
}

struct Shot {
  Image8 gray;
  PhotoOptions options;
};

std::vector<Shot> Shots(const Image8& board, double px_per_mm) {
  std::vector<Shot> shots;
  const double poses[][3] = {{0, -90, 0},   {25, -90, 3}, {30, 0, -4}, {30, 90, 2},
                             {30, 180, 5},  {20, -45, 10}, {35, 135, -8}};
  std::uint64_t seed = 1;
  for (const auto& pose : poses) {
    const PhotoOptions o = Camera(pose[0], pose[1], pose[2], seed++);
    shots.push_back({RenderPlanarTargetPhoto(board, px_per_mm, o).image, o});
  }
  return shots;
}

TEST(CharucoCalibration, CornersAreFoundWhereTheCameraSeesThem) {
  const CharucoBoardOptions board = SmallBoard();
  const Image8 print = RenderCharucoBoard(board);
  const PhotoOptions o = Camera(20, -100, 3, 9);
  const Image8 photo = RenderPlanarTargetPhoto(print, board.px_per_mm, o).image;
  SheetPlan target;
  target.width_mm = print.width / board.px_per_mm;
  target.height_mm = print.height / board.px_per_mm;
  const PhotoGeometry truth(target, o);
  const CharucoView view = DetectCharucoCorners(photo, board);
  const auto positions = CharucoCornerPositions(board);
  EXPECT_EQ(view.ids.size(), positions.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < view.ids.size(); ++i) {
    const auto& p = positions[static_cast<std::size_t>(view.ids[i])];
    double col = 0, row = 0;
    truth.PhotoPoint(p[0], p[1], &col, &row);
    worst = std::max(worst, std::hypot(view.corners_px[i][0] - col, view.corners_px[i][1] - row));
  }
  EXPECT_LT(worst, 0.3) << "px";
}

// The true image of a board's corners in a view not used for the
// calibration, undistorted by `model`, and the residual RMS of the homography
// that best maps the board onto them, px: 0 for a perfect lens model.
double StraightnessResidual(const CameraModel& model, const CharucoBoardOptions& board,
                            const Image8& print) {
  const PhotoOptions o = Camera(28, -80, 2, 99);
  SheetPlan target;
  target.width_mm = print.width / board.px_per_mm;
  target.height_mm = print.height / board.px_per_mm;
  const PhotoGeometry truth(target, o);
  std::vector<cv::Point2d> on_board, undistorted;
  for (const auto& p : CharucoCornerPositions(board)) {
    double col = 0, row = 0;
    truth.PhotoPoint(p[0], p[1], &col, &row);
    double uc = col, ur = row;
    EXPECT_TRUE(model.Undistort(col, row, &uc, &ur));
    on_board.emplace_back(p[0], p[1]);
    undistorted.emplace_back(uc, ur);
  }
  const cv::Matx33d h(cv::findHomography(on_board, undistorted, 0));
  double sum = 0.0;
  for (std::size_t i = 0; i < on_board.size(); ++i) {
    const cv::Vec3d q = h * cv::Vec3d(on_board[i].x, on_board[i].y, 1.0);
    sum += std::pow(q[0] / q[2] - undistorted[i].x, 2) + std::pow(q[1] / q[2] - undistorted[i].y, 2);
  }
  return std::sqrt(sum / on_board.size());
}

TEST(CharucoCalibration, TheCalibratedLensStraightensANewView) {
  const CharucoBoardOptions board = SmallBoard();
  const Image8 print = RenderCharucoBoard(board);
  std::vector<Image8> photos;
  std::vector<std::string> names;
  for (Shot& shot : Shots(print, board.px_per_mm)) {
    photos.push_back(std::move(shot.gray));
    names.push_back("board-" + std::to_string(names.size()) + ".png");
  }
  CameraCalibrationOptions options;
  options.board = board;
  const CameraCalibrationSummary summary = CalibrateCameraFromCharuco(photos, names, options);
  EXPECT_EQ(summary.model.source, CameraModelSource::kFile);
  EXPECT_EQ(summary.model.width_px, 2400);
  EXPECT_LT(summary.model.rms_px, 0.3) << summary.BriefReport();
  CameraModel pinhole = summary.model;
  pinhole.distortion = {};
  const double without = StraightnessResidual(pinhole, board, print);
  const double with = StraightnessResidual(summary.model, board, print);
  EXPECT_GT(without, 0.5) << "px: the lens bends the view";
  EXPECT_LT(with, 0.05) << "px (" << without << " px without the lens); " << summary.BriefReport();

  // Written and read back, the same model.
  TempDir dir;
  const std::string path = dir.File("camera.yaml");
  CameraModel written = summary.model;
  WriteCameraFile(written, path);
  const CameraModel back = ReadCameraFile(path);
  EXPECT_EQ(back.source, CameraModelSource::kFile);
  EXPECT_EQ(back.file_name, "camera.yaml");
  EXPECT_EQ(back.width_px, written.width_px);
  EXPECT_DOUBLE_EQ(back.fx_px, written.fx_px);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(back.distortion[i], written.distortion[i]);
  EXPECT_DOUBLE_EQ(back.rms_px, written.rms_px);
  EXPECT_EQ(back.views, 7);
}

TEST(CharucoCalibration, APhotoWithTooFewCornersIsNamed) {
  const CharucoBoardOptions board = SmallBoard();
  const Image8 print = RenderCharucoBoard(board);
  std::vector<Image8> photos;
  std::vector<std::string> names;
  for (Shot& shot : Shots(print, board.px_per_mm)) {
    photos.push_back(std::move(shot.gray));
    names.push_back("board-" + std::to_string(names.size()) + ".png");
    if (photos.size() == 3) break;
  }
  // The third photo: only a corner of the board is left in view.
  Image8& cropped = photos[2];
  for (std::uint64_t r = 0; r < cropped.height; ++r) {
    for (std::uint64_t c = 0; c < cropped.width; ++c) {
      if (c > cropped.width / 5 || r > cropped.height / 4) cropped.pixels[r * cropped.width + c] = 128;
    }
  }
  CameraCalibrationOptions options;
  options.board = board;
  const std::string message = ErrorOf([&] { CalibrateCameraFromCharuco(photos, names, options); });
  EXPECT_NE(message.find("board-2.png: "), std::string::npos) << message;
  EXPECT_NE(message.find("ChArUco corners found, at least 12 are needed"), std::string::npos)
      << message;
  // Too few photos, and photos of two sizes.
  photos.resize(2);
  names.resize(2);
  EXPECT_NE(ErrorOf([&] { CalibrateCameraFromCharuco(photos, names, options); }).find("at least 3"),
            std::string::npos);
}

TEST(CameraFile, MissingAndMalformedFilesAreNamed) {
  TempDir dir;
  EXPECT_NE(ErrorOf([&] { ReadCameraFile(dir.File("none.yaml")); }).find("none.yaml: no such"),
            std::string::npos);
  const std::string bad = dir.File("bad.yaml");
  std::ofstream(bad) << "%YAML:1.0\n---\nimage_width: 6000\n";
  EXPECT_NE(ErrorOf([&] { ReadCameraFile(bad); }).find("bad.yaml: no 'image_height'"),
            std::string::npos);
}

}  // namespace
}  // namespace brushlab
