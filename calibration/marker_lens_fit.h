#pragma once

// The photo -> sheet mapping fitted to the sheet's marker corners: a
// homography between the sheet and undistorted pixels, and the lens that
// bends it (calibration/camera_model.h), from a camera file or
// self-calibrated from the corners themselves.
//
// Self-calibration: the principal point at the image centre and f fixed
// (NominalCameraModel: only f times the coefficients shows in one photo of a
// plane); the homography (8) and the terms k1, k2 (radial) and p1, p2
// (tangential, as a pair) fitted by Levenberg-Marquardt (Ceres) on the
// reprojection error in photo pixels. Robustly: inliers of a homography
// alone within a wide threshold first (a lens leaves a homography a few px
// off, a marker at the wrong place is off by far more), then the richest
// model fitted with a Huber loss, then the inliers within
// `inlier_threshold_px` of it. Model selection: among none, k1, k1 k2,
// k1 p1 p2 and k1 k2 p1 p2 on those inliers, the least BIC (2n residuals,
// 8 + terms parameters), and a lens only where it also lowers the RMS by
// `min_rms_gain_px`: an undistorted photo keeps no lens, and then the
// homography is exactly the plain one (RANSAC, then least squares).
//
// Corners only along the sheet's border constrain the lens where they are
// and, through the radial model, between them; the default layout carries
// markers along its top and bottom edges for that (acquisition/grid_plan.h).

#include <array>
#include <string>
#include <vector>

#include "calibration/camera_model.h"

namespace brushlab {

struct LensFitOptions {
  // Self-calibrate a lens from the corners (false: a plain homography, unless
  // a camera model is given).
  bool self_calibrate = true;
  // The first inliers, of a homography alone: within this fraction of the
  // photo's diagonal.
  double search_threshold_fraction = 0.005;
  // Terms model selection may choose besides k1: k2, and p1 with p2.
  bool allow_k2 = true;
  bool allow_tangential = true;
  // A lens is kept only where it lowers the corners' RMS by at least this
  // much as well as the BIC, px (a marker's corners err together, so the
  // BIC's independent residuals overrate a small gain).
  double min_rms_gain_px = 0.03;

  void Check() const;
};

struct SheetCameraFit {
  // Sheet mm -> undistorted px, row-major, [8] = 1.
  std::array<double, 9> image_from_sheet{};
  // The lens the homography is in: none, self (fitted here) or the given
  // camera file's.
  CameraModel camera;
  // Per corner, in the order given: used in the fit; detected minus
  // predicted (homography and lens), photo px; distance from the prediction
  // of a plain homography (no lens) fitted to the same inliers, px.
  std::vector<bool> inlier;
  std::vector<std::array<double, 2>> residual_px;
  std::vector<double> residual_before_distortion_px;
  // RMS over the inliers, with the lens and with the plain homography, px.
  double rms_px = 0.0;
  double rms_before_distortion_px = 0.0;
  int num_inliers = 0;
  // The models tried and chosen, e.g. "none 0.83 px, k1 0.12 px, ... -> k1".
  std::string selection;
};

// Fits the mapping to corners `sheet_mm[i]` seen at `photo_px[i]` in a photo of
// width_px x height_px. `camera`: a camera file's model (source kFile; it must
// hold for this photo size) or none (then self-calibration as options say).
// Returns false when no homography fits 8 corners.
bool FitSheetCamera(const std::vector<std::array<double, 2>>& sheet_mm,
                    const std::vector<std::array<double, 2>>& photo_px, int width_px,
                    int height_px, const CameraModel& camera, double inlier_threshold_px,
                    const LensFitOptions& options, SheetCameraFit* fit);

}  // namespace brushlab
