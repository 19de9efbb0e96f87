#include "calibration/charuco_calibration.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "calibration/sheet_homography.h"
#include "datasets/error.h"
#include "datasets/marker_dictionary.h"
#include "datasets/provenance.h"
#include "imaging/photo_io.h"

namespace brushlab {
namespace {

cv::Ptr<cv::aruco::CharucoBoard> MakeBoard(const CharucoBoardOptions& o) {
  const int id = FindMarkerDictionary(o.dictionary).opencv_id;
  return cv::aruco::CharucoBoard::create(
      o.squares_x, o.squares_y, static_cast<float>(o.square_mm), static_cast<float>(o.marker_mm),
      cv::aruco::getPredefinedDictionary(static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(id)));
}

void CheckSameSize(const Image8& photo, const std::string& name, const Image8& first,
                   const std::string& first_name) {
  if (photo.width != first.width || photo.height != first.height) {
    throw Error(name + ": the photo is " + std::to_string(photo.width) + " x " +
                std::to_string(photo.height) + " px, " + first_name + " is " +
                std::to_string(first.width) + " x " + std::to_string(first.height) +
                " px (one camera, one resolution)");
  }
}

cv::Mat View(const Image8& gray) {
  return cv::Mat(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8UC1,
                 const_cast<std::uint8_t*>(gray.pixels.data()));
}

}  // namespace

void CharucoBoardOptions::Check() const {
  const auto fail = [](const std::string& what) { throw Error("ChArUco board: " + what); };
  if (squares_x < 3 || squares_y < 3) fail("squares_x and squares_y must be >= 3");
  if (!(square_mm > 0.0)) fail("square_mm must be > 0");
  if (!(marker_mm > 0.0 && marker_mm < square_mm)) fail("marker_mm must be in (0, square_mm)");
  const MarkerDictionary& dictionary = FindMarkerDictionary(this->dictionary);
  if ((squares_x * squares_y) / 2 > dictionary.size) {
    fail(std::to_string(squares_x * squares_y / 2) + " markers are needed, " + this->dictionary +
         " has " + std::to_string(dictionary.size));
  }
  if (!(px_per_mm >= 1.0 && px_per_mm <= 100.0)) fail("px_per_mm must be in [1, 100]");
  // Whole pixels per square, so that every square is drawn the same.
  if (std::abs(square_mm * px_per_mm - std::round(square_mm * px_per_mm)) > 1e-9) {
    fail("square_mm * px_per_mm must be a whole number of pixels");
  }
  if (!(margin_mm >= 0.0)) fail("margin_mm must be >= 0");
}

Image8 RenderCharucoBoard(const CharucoBoardOptions& o) {
  o.Check();
  const int square_px = static_cast<int>(std::lround(o.square_mm * o.px_per_mm));
  const int margin_px = static_cast<int>(std::lround(o.margin_mm * o.px_per_mm));
  const cv::Size size(o.squares_x * square_px + 2 * margin_px, o.squares_y * square_px + 2 * margin_px);
  cv::Mat image;
  MakeBoard(o)->draw(size, image, margin_px, 1);
  Image8 out = AllocateImage(static_cast<std::uint64_t>(size.height),
                             static_cast<std::uint64_t>(size.width), 1);
  for (int r = 0; r < image.rows; ++r) {
    std::copy(image.ptr(r), image.ptr(r) + image.cols,
              out.pixels.begin() + static_cast<std::ptrdiff_t>(r) * image.cols);
  }
  return out;
}

std::vector<std::array<double, 2>> CharucoCornerPositions(const CharucoBoardOptions& o) {
  o.Check();
  // OpenCV 4.6's board frame has y down from its top-left square's corner
  // (as its drawing: row 0 at the top); the printed image adds the margin,
  // rounded to whole pixels as drawn.
  const double margin = std::lround(o.margin_mm * o.px_per_mm) / o.px_per_mm;
  const double board_height = o.squares_y * o.square_mm;
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeBoard(o);
  std::vector<std::array<double, 2>> out;
  for (const cv::Point3f& p : board->chessboardCorners) {
    out.push_back({margin + p.x, margin + board_height - p.y});
  }
  return out;
}

CharucoView DetectCharucoCorners(const Image8& gray, const CharucoBoardOptions& o) {
  o.Check();
  THROW_CHECK(gray.channels == 1 && gray.pixels.size() == gray.width * gray.height);
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeBoard(o);
  const cv::Mat image = View(gray);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  cv::aruco::detectMarkers(image, board->dictionary, marker_corners, marker_ids, parameters);
  CharucoView view;
  if (marker_ids.empty()) return view;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, image, board, corners, ids);
  // OpenCV 4.6 shifts the corners by +0.5 px around its cornerSubPix
  // (opencv_contrib PR 3024; the bias is opencv issue 25539, removed
  // upstream later): taken back here, so that the corners are in the pixel
  // centre convention of everything else (findChessboardCorners agrees).
  constexpr double kOpenCvCharucoShiftPx = 0.5;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    view.ids.push_back(ids[i]);
    view.corners_px.push_back({corners[i].x - kOpenCvCharucoShiftPx, corners[i].y - kOpenCvCharucoShiftPx});
  }
  return view;
}

void CameraCalibrationOptions::Check() const {
  board.Check();
  if (min_corners_per_photo < 6) {
    throw Error("camera calibration: min_corners_per_photo must be >= 6");
  }
  if (min_photos < 2) throw Error("camera calibration: min_photos must be >= 2");
  if (!(max_rms_px > 0.0)) throw Error("camera calibration: max_rms_px must be > 0");
}

std::string CameraCalibrationSummary::PhotoReport() const {
  std::ostringstream out;
  for (std::size_t i = 0; i < photos.size() && i < corners.size(); ++i) {
    out << "  " << photos[i] << ": " << corners[i] << " corners\n";
  }
  return out.str();
}

std::string CameraCalibrationSummary::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << photos.size() << " photos, " << model.corners
      << " corners, RMS " << model.rms_px << " px; f " << std::setprecision(1) << model.fx_px
      << " x " << model.fy_px << " px, principal point (" << model.cx_px << ", " << model.cy_px
      << ") px; k1 " << std::setprecision(5) << model.distortion[0] << " k2 "
      << model.distortion[1] << " p1 " << model.distortion[2] << " p2 " << model.distortion[3]
      << " k3 " << model.distortion[4];
  return out.str();
}

CameraCalibrationSummary CalibrateCameraFromCharuco(const std::vector<Image8>& photos,
                                                    const std::vector<std::string>& names,
                                                    const CameraCalibrationOptions& o) {
  o.Check();
  THROW_CHECK(photos.size() == names.size());
  std::vector<CharucoView> views;
  for (std::size_t i = 0; i < photos.size(); ++i) {
    CheckSameSize(photos[i], names[i], photos.front(), names.front());
    views.push_back(DetectCharucoCorners(photos[i], o.board));
  }
  return CalibrateCameraFromViews(views, names,
                                  photos.empty() ? 0 : static_cast<int>(photos.front().width),
                                  photos.empty() ? 0 : static_cast<int>(photos.front().height), o);
}

CameraCalibrationSummary CalibrateCameraFromPhotoFiles(const std::vector<std::string>& paths,
                                                       const CameraCalibrationOptions& o) {
  o.Check();
  std::vector<CharucoView> views;
  Image8 first;
  for (const std::string& path : paths) {
    Image8 gray = DecodePhotoGray(ReadFileBytes(path), path);
    if (views.empty()) {
      first.width = gray.width;
      first.height = gray.height;
    }
    CheckSameSize(gray, path, first, paths.front());
    views.push_back(DetectCharucoCorners(gray, o.board));
  }
  return CalibrateCameraFromViews(views, paths, static_cast<int>(first.width),
                                  static_cast<int>(first.height), o);
}

CameraCalibrationSummary CalibrateCameraFromViews(const std::vector<CharucoView>& views,
                                                  const std::vector<std::string>& names,
                                                  int width_px, int height_px,
                                                  const CameraCalibrationOptions& o) {
  o.Check();
  THROW_CHECK(views.size() == names.size());
  if (static_cast<int>(views.size()) < o.min_photos) {
    throw Error("camera calibration: " + std::to_string(views.size()) + " photo(s) given, at least " +
                std::to_string(o.min_photos) +
                " are needed, of the board from different angles");
  }
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeBoard(o.board);
  const int width = width_px, height = height_px;
  CameraCalibrationSummary summary;
  std::vector<cv::Mat> all_corners, all_ids;
  int total = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const CharucoView& view = views[i];
    if (static_cast<int>(view.ids.size()) < o.min_corners_per_photo) {
      throw Error(names[i] + ": " + std::to_string(view.ids.size()) +
                  " ChArUco corners found, at least " + std::to_string(o.min_corners_per_photo) +
                  " are needed (is the board of " + std::to_string(o.board.squares_x) + " x " +
                  std::to_string(o.board.squares_y) + " squares, " + o.board.dictionary +
                  ", in the photo, sharp and evenly lit?)");
    }
    cv::Mat corners(static_cast<int>(view.ids.size()), 1, CV_32FC2);
    cv::Mat ids(static_cast<int>(view.ids.size()), 1, CV_32S);
    for (std::size_t k = 0; k < view.ids.size(); ++k) {
      corners.at<cv::Vec2f>(static_cast<int>(k)) =
          cv::Vec2f(static_cast<float>(view.corners_px[k][0]), static_cast<float>(view.corners_px[k][1]));
      ids.at<int>(static_cast<int>(k)) = view.ids[k];
    }
    all_corners.push_back(corners);
    all_ids.push_back(ids);
    summary.photos.push_back(names[i]);
    summary.corners.push_back(static_cast<int>(view.ids.size()));
    total += static_cast<int>(view.ids.size());
  }
  cv::Mat camera_matrix, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  const int flags = o.fit_k3 ? 0 : cv::CALIB_FIX_K3;
  double rms = 0.0;
  try {
    rms = cv::aruco::calibrateCameraCharuco(
        all_corners, all_ids, board, cv::Size(width, height),
        camera_matrix, distortion, rvecs, tvecs, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw Error("camera calibration: OpenCV could not calibrate from these photos (" +
                std::string(e.what()) + ")");
  }
  if (!(rms <= o.max_rms_px)) {
    std::ostringstream out;
    out << "camera calibration: the reprojection RMS is " << rms << " px, over the limit of "
        << o.max_rms_px << " px (a photo of another board, or blurred?)";
    throw Error(out.str());
  }
  CameraModel& model = summary.model;
  model.source = CameraModelSource::kFile;
  model.width_px = width;
  model.height_px = height;
  model.fx_px = camera_matrix.at<double>(0, 0);
  model.fy_px = camera_matrix.at<double>(1, 1);
  model.cx_px = camera_matrix.at<double>(0, 2);
  model.cy_px = camera_matrix.at<double>(1, 2);
  for (int i = 0; i < 5 && i < static_cast<int>(distortion.total()); ++i) {
    model.distortion[static_cast<std::size_t>(i)] = distortion.at<double>(i);
  }
  model.rms_px = rms;
  model.views = static_cast<int>(views.size());
  model.corners = total;
  model.Check("camera calibration");
  return summary;
}

}  // namespace brushlab
