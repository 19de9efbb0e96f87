#pragma once

// A camera calibrated once from photos of a printed ChArUco board (OpenCV 4.6
// contrib aruco: a chessboard whose white squares hold ArUco markers, so that
// its corners are found and named even where part of it is out of view).
// The board's corners are detected (cv::aruco::detectMarkers, then
// interpolateCornersCharuco: cornerSubPix on the chessboard's saddle points)
// and the camera fitted to them over all photos (calibrateCameraCharuco:
// camera matrix and distortion k1, k2, p1, p2, k3 fixed at 0 unless asked).
// The result is a CameraModel of source `file` (calibration/camera_model.h)
// to write with WriteCameraFile and use with `calibrate --camera`.

#include <string>
#include <vector>

#include "calibration/camera_model.h"
#include "datasets/session.h"

namespace brushlab {

struct CharucoBoardOptions {
  // Squares across and down (their inner corners are what is found).
  int squares_x = 11;
  int squares_y = 7;
  // Side of a square and of the marker in a white square, mm (as printed).
  double square_mm = 30.0;
  double marker_mm = 22.0;
  // The markers' dictionary (OpenCV name).
  std::string dictionary = "DICT_5X5_100";
  // The printed image: resolution, px/mm, and its white margin, mm.
  double px_per_mm = 10.0;
  double margin_mm = 15.0;

  void Check() const;
};

// The board as a grey image to print at options.px_per_mm (the margin
// white). Its frame: x to the right, y up, origin at the image's lower-left
// corner, mm.
Image8 RenderCharucoBoard(const CharucoBoardOptions& options);

// The board's inner corners in that frame, mm, by ChArUco id.
std::vector<std::array<double, 2>> CharucoCornerPositions(const CharucoBoardOptions& options);

// The corners found in one photo: ids and photo px.
struct CharucoView {
  std::vector<int> ids;
  std::vector<std::array<double, 2>> corners_px;
};

// Finds the board's corners in a grey photo.
CharucoView DetectCharucoCorners(const Image8& gray, const CharucoBoardOptions& options);

struct CameraCalibrationOptions {
  CharucoBoardOptions board;
  // A photo with fewer corners found than this is refused.
  int min_corners_per_photo = 12;
  // Fewest photos (from different angles: one view of a plane cannot give
  // the focal length and the distortion apart).
  int min_photos = 3;
  // Fit k3 too (wide-angle lenses; with few photos it overfits).
  bool fit_k3 = false;
  // Largest acceptable reprojection RMS over all corners, px.
  double max_rms_px = 1.0;

  void Check() const;
};

struct CameraCalibrationSummary {
  CameraModel model;
  // Per photo, as given: its name and the corners found.
  std::vector<std::string> photos;
  std::vector<int> corners;
  // "6 photos, 312 corners, RMS 0.08 px; f 5108.2 px, k1 -0.0301 ..."
  std::string BriefReport() const;
  // "  NAME: N corners\n" per photo.
  std::string PhotoReport() const;
};

// Calibrates the camera from the corners found in photos named `names`, all
// width_px x height_px. Throws brushlab::Error naming the photo with too few
// corners found, and for too few photos or an RMS over the limit.
CameraCalibrationSummary CalibrateCameraFromViews(const std::vector<CharucoView>& views,
                                                  const std::vector<std::string>& names,
                                                  int width_px, int height_px,
                                                  const CameraCalibrationOptions& options = {});

// The same from grey photos; one of another size than the first is refused,
// named.
CameraCalibrationSummary CalibrateCameraFromCharuco(const std::vector<Image8>& photos,
                                                    const std::vector<std::string>& names,
                                                    const CameraCalibrationOptions& options = {});

// The same from photo files (PNG, JPEG, TIFF), decoded one at a time (only
// their corners are kept). The model's file_name is left empty.
CameraCalibrationSummary CalibrateCameraFromPhotoFiles(const std::vector<std::string>& paths,
                                                       const CameraCalibrationOptions& options = {});

}  // namespace brushlab
