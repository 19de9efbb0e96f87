#pragma once

// Fiducial markers and the homography photo -> sheet, on the photo decoded
// to grey (imaging/photo_io.h).
//
// Markers: cv::aruco with the plan's dictionary, detected on a downscaled
// copy (speed), their corners refined on the full image (cornerSubPix) and
// then taken from lines fitted to the markers' sides (marker_edges.h: a
// blurred corner is found inside the square by cornerSubPix).
// Corner order (acquisition/virtual/sheet_renderer.h): 0 = the marker's (-x, +y)
// corner in the sheet frame, then (+x, +y), (+x, -y), (-x, -y); the corners
// are the outer corners of the black square of side size_mm.
//
// Homography: all corners of the plan's markers that were found, detected on
// the photo as it is; RANSAC (rejects a marker detected at the wrong place,
// e.g. a stray id), then a least-squares fit on the inliers refined by
// Levenberg-Marquardt on the reprojection error in photo pixels. With a lens
// model (calibration/marker_lens_fit.h: from a camera file, or
// self-calibrated from these corners where they show one) the homography is
// between the sheet and undistorted pixels (calibration/camera_model.h), and
// the residuals are in photo pixels through the lens: whoever samples the
// photo by `image_from_sheet` maps through `homography.camera` too
// (calibration/lens_resampling.h), as the footprint extraction and
// RenderRectifiedTopView do; the photo itself is never undistorted.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "calibration/camera_model.h"
#include "calibration/marker_edges.h"
#include "calibration/marker_lens_fit.h"
#include "datasets/session.h"

namespace brushlab {

struct HomographyOptions {
  // Longest side of the downscaled copy markers are detected on, px
  // (0 = detect on the full image).
  int detection_max_side_px = 2000;
  // Half side of the corner refinement window on the full image, px.
  int corner_refine_half_window_px = 5;
  // Corners from the lines of the markers' sides (false: cornerSubPix's).
  bool corners_from_edges = true;
  MarkerEdgeOptions edges;
  // RANSAC inlier threshold, photo px.
  double ransac_threshold_px = 3.0;
  // Least number of the plan's markers that must be found (4 corners each).
  int min_markers = 3;
  // Largest acceptable reprojection RMS over the inlier corners, px.
  double max_rms_px = 1.5;
  // Self-calibration of the lens from the corners, where no camera is given.
  LensFitOptions lens;
  // A camera calibrated once (source kFile, from ReadCameraFile): its lens is
  // taken and none fitted; it must hold for the photo's size. Source kNone:
  // `lens` decides.
  CameraModel camera;

  void Check() const;
};

struct CornerResidual {
  int marker_id = 0;
  int corner = 0;  // 0..3, see above
  double image_x_px = 0.0;
  double image_y_px = 0.0;
  double sheet_x_mm = 0.0;
  double sheet_y_mm = 0.0;
  // Distance between the detected corner and the sheet corner mapped into
  // the photo by the estimated homography and lens, px; that difference,
  // detected minus predicted, photo px.
  double residual_px = 0.0;
  double residual_x_px = 0.0;
  double residual_y_px = 0.0;
  // The distance from a plain homography's prediction (no lens, fitted to
  // the same inlier corners), px.
  double residual_before_distortion_px = 0.0;
  bool inlier = true;
};

struct SheetHomography {
  // Row-major 3x3, (x_mm, y_mm, 1) ~ H (col, row, 1); pixel centres at
  // integer coordinates (OpenCV convention).
  std::array<double, 9> sheet_from_image{};
  std::array<double, 9> image_from_sheet{};
  std::vector<CornerResidual> corners;
  // Ids of the plan's markers found, ascending; ids found that the plan
  // does not have on this sheet.
  std::vector<int> markers_found;
  std::vector<int> foreign_markers;
  // Reprojection RMS over the inlier corners, px: with the lens model, and of
  // a plain homography (no lens) over the same corners.
  double rms_px = 0.0;
  double rms_before_distortion_px = 0.0;
  int num_inliers = 0;
  // The lens `image_from_sheet` is in: none (photo pixels), self or file.
  CameraModel camera;
  // The lens models tried and the one chosen (marker_lens_fit.h).
  std::string lens_selection;
  double image_width_px = 0.0;
  double image_height_px = 0.0;
  // Wall time of finding the markers and their corners, and of fitting the
  // homography and lens to them, s.
  double markers_s = 0.0;
  double fit_s = 0.0;

  bool IsUsable() const { return num_inliers >= 8; }
  // "6/6 markers, 24/24 corners, RMS 0.12 px" and, with a lens, "(0.83 px
  // without the lens), lens self: k1 ..."
  std::string BriefReport(int markers_planned) const;
};

// Finds the markers and estimates the homography (and lens). Throws
// brushlab::Error naming `what` and the markers found when fewer than
// options.min_markers of the plan's markers are found or the RMS is over
// options.max_rms_px, and when options.camera is for another photo size.
SheetHomography EstimateSheetHomography(const Image8& gray, const SheetPlan& sheet,
                                        const std::string& what,
                                        const HomographyOptions& options = {});

// Applies a row-major homography.
void MapPoint(const std::array<double, 9>& h, double x, double y, double* out_x, double* out_y);

struct TopViewRenderOptions {
  // Resolution of the top view, px/mm.
  double px_per_mm = 10.0;

  void Check() const;
};

// The photo (as it is, not undistorted) rectified to the sheet frame: row 0
// at y = height_mm, pixel (c, r) centred at x = (c + 0.5) / px_per_mm, y =
// height_mm - (r + 0.5) / px_per_mm; through the homography's lens where it
// has one. For viewing; measurements map coordinates instead.
TopView RenderRectifiedTopView(const Image8& gray, const SheetHomography& homography,
                               const SheetPlan& sheet, int sheet_index,
                               const TopViewRenderOptions& options = {});

}  // namespace brushlab
