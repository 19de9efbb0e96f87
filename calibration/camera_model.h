#pragma once

// A camera's lens in OpenCV's model (calib3d): a pinhole with camera matrix
// K = [fx 0 cx; 0 fy cy; 0 0 1], px, and a distortion of the normalised
// coordinates (x, y) = ((col - cx) / fx, (row - cy) / fy):
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
// Photo pixels are distorted. "Undistorted pixels" are where the same
// pinhole (the same K) would have seen the point without the lens; a sheet's
// homography is between the sheet and undistorted pixels.
//
// A model comes from nowhere (none: undistorted pixels are the photo's), from
// the sheet's own marker corners (self, calibration/marker_lens_fit.h), or
// from a camera calibrated once from photos of a ChArUco board (file,
// calibration/charuco_calibration.h), kept as YAML (cv::FileStorage).

#include <array>
#include <string>

#include "datasets/session.h"

namespace brushlab {

enum class CameraModelSource { kNone, kSelf, kFile };
// "none", "self", "file".
std::string CameraModelSourceToString(CameraModelSource source);
CameraModelSource StringToCameraModelSource(const std::string& text);

struct CameraModel {
  CameraModelSource source = CameraModelSource::kNone;
  // The photo size the model holds for, px.
  int width_px = 0;
  int height_px = 0;
  // Focal lengths and principal point, px.
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  // OpenCV's order: k1, k2, p1, p2, k3 (unitless).
  std::array<double, 5> distortion{};
  // Reprojection RMS of the calibration that made the model, px: over the
  // board's corners (file), over the sheet's marker corners (self).
  double rms_px = 0.0;
  // What a camera file was calibrated from: photos and board corners.
  int views = 0;
  int corners = 0;
  // The camera file's name (file), for the session's record.
  std::string file_name;

  bool HasDistortion() const;
  // Photo pixel -> undistorted pixel; false where the inversion does not
  // converge (far outside the model's field).
  bool Undistort(double col, double row, double* out_col, double* out_row) const;
  // Undistorted pixel -> photo pixel.
  void Distort(double col, double row, double* out_col, double* out_row) const;
  // "self: k1 -0.0152 k2 0 p1 0 p2 0 k3 0, RMS 0.081 px"
  std::string BriefReport() const;
  // Throws brushlab::Error naming `what` and the violated constraint.
  void Check(const std::string& what) const;
};

// The base of a self-calibrated model for a photo of this size: principal
// point at the image centre, fx = fy = half the diagonal, no distortion. Only
// the product of f and the coefficients shows in one photo of a plane, so f
// is fixed; with it, k1 is the radial distortion at the photo's corner.
CameraModel NominalCameraModel(int width_px, int height_px);

// Throws brushlab::Error naming `what` when `model` holds for another photo
// size than width_px x height_px.
void CheckCameraFitsPhoto(const CameraModel& model, int width_px, int height_px,
                          const std::string& what);

// The camera file (YAML, cv::FileStorage): image_width, image_height,
// camera_matrix, distortion_coefficients, rms_px, views, corners. Throws
// brushlab::Error naming the file for a missing or malformed entry.
CameraModel ReadCameraFile(const std::string& path);
// Writes it whole or not at all (a temporary file renamed).
void WriteCameraFile(const CameraModel& model, const std::string& path);

}  // namespace brushlab
