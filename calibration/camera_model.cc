#include "calibration/camera_model.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "datasets/error.h"
#include "datasets/file_transaction.h"

namespace brushlab {
namespace {

// How close to itself a point undistorted and distorted again must come for
// the inversion to count as converged, px.
constexpr double kInversionTolerancePx = 1e-4;

}  // namespace

std::string CameraModelSourceToString(CameraModelSource source) {
  switch (source) {
    case CameraModelSource::kNone: return "none";
    case CameraModelSource::kSelf: return "self";
    case CameraModelSource::kFile: return "file";
  }
  return "none";
}

CameraModelSource StringToCameraModelSource(const std::string& text) {
  if (text == "none") return CameraModelSource::kNone;
  if (text == "self") return CameraModelSource::kSelf;
  if (text == "file") return CameraModelSource::kFile;
  throw Error("unknown camera model source '" + text + "' (none, self or file)");
}

bool CameraModel::HasDistortion() const {
  return std::any_of(distortion.begin(), distortion.end(), [](double k) { return k != 0.0; });
}

void CameraModel::Distort(double col, double row, double* out_col, double* out_row) const {
  if (!HasDistortion()) {
    *out_col = col;
    *out_row = row;
    return;
  }
  const auto& [k1, k2, p1, p2, k3] = distortion;
  const double x = (col - cx_px) / fx_px, y = (row - cy_px) / fy_px;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  *out_col = cx_px + fx_px * xd;
  *out_row = cy_px + fy_px * yd;
}

bool CameraModel::Undistort(double col, double row, double* out_col, double* out_row) const {
  if (!HasDistortion()) {
    *out_col = col;
    *out_row = row;
    return true;
  }
  const cv::Matx33d k(fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1);
  const std::vector<double> d(distortion.begin(), distortion.end());
  std::vector<cv::Point2d> in = {{col, row}}, out;
  cv::undistortPoints(in, out, k, d, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-9));
  *out_col = out[0].x;
  *out_row = out[0].y;
  double check_col = 0.0, check_row = 0.0;
  Distort(out[0].x, out[0].y, &check_col, &check_row);
  return std::isfinite(out[0].x) && std::isfinite(out[0].y) &&
         std::hypot(check_col - col, check_row - row) < kInversionTolerancePx;
}

std::string CameraModel::BriefReport() const {
  std::ostringstream out;
  out << CameraModelSourceToString(source);
  if (source == CameraModelSource::kNone) return out.str() + " (photo pixels as they are)";
  out << std::setprecision(3) << ": k1 " << distortion[0] << " k2 " << distortion[1] << " p1 "
      << distortion[2] << " p2 " << distortion[3] << " k3 " << distortion[4] << ", f " << fx_px
      << " px, RMS " << rms_px << " px";
  if (source == CameraModelSource::kFile) {
    out << " (" << (file_name.empty() ? "camera file" : file_name) << ", " << views << " photos)";
  }
  return out.str();
}

void CameraModel::Check(const std::string& what) const {
  const auto fail = [&](const std::string& text) { throw Error(what + ": " + text); };
  if (width_px < 1 || height_px < 1) fail("the image size must be positive");
  if (!(fx_px > 0.0) || !(fy_px > 0.0) || !std::isfinite(fx_px) || !std::isfinite(fy_px)) {
    fail("the focal lengths must be positive and finite");
  }
  if (!std::isfinite(cx_px) || !std::isfinite(cy_px)) fail("the principal point must be finite");
  for (double k : distortion) {
    if (!std::isfinite(k)) fail("the distortion coefficients must be finite");
  }
  if (!(rms_px >= 0.0)) fail("the RMS must be >= 0");
}

CameraModel NominalCameraModel(int width_px, int height_px) {
  CameraModel model;
  model.width_px = width_px;
  model.height_px = height_px;
  model.fx_px = model.fy_px = 0.5 * std::hypot(width_px, height_px);
  model.cx_px = 0.5 * (width_px - 1);
  model.cy_px = 0.5 * (height_px - 1);
  return model;
}

void CheckCameraFitsPhoto(const CameraModel& model, int width_px, int height_px,
                          const std::string& what) {
  if (model.width_px != width_px || model.height_px != height_px) {
    throw Error(what + ": the camera model" +
                (model.file_name.empty() ? std::string() : " of " + model.file_name) + " is for " +
                std::to_string(model.width_px) + " x " + std::to_string(model.height_px) +
                " px photos, this photo is " + std::to_string(width_px) + " x " +
                std::to_string(height_px) +
                " px (calibrate the camera at the resolution it photographs the sheets with)");
  }
}

CameraModel ReadCameraFile(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) throw Error(path + ": no such camera file");
  CameraModel model;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) throw Error(path + ": cannot read the camera file");
    const auto need = [&](const char* name) {
      const cv::FileNode node = fs[name];
      if (node.empty()) throw Error(path + ": no '" + std::string(name) + "' in the camera file");
      return node;
    };
    model.width_px = static_cast<int>(need("image_width"));
    model.height_px = static_cast<int>(need("image_height"));
    cv::Mat k, d;
    need("camera_matrix") >> k;
    need("distortion_coefficients") >> d;
    if (k.rows != 3 || k.cols != 3) throw Error(path + ": camera_matrix is not 3 x 3");
    if (d.total() != 5 && d.total() != 4) {
      throw Error(path + ": distortion_coefficients must hold 4 or 5 values (k1 k2 p1 p2 [k3]), has " +
                  std::to_string(d.total()));
    }
    k.convertTo(k, CV_64F);
    d.convertTo(d, CV_64F);
    model.fx_px = k.at<double>(0, 0);
    model.fy_px = k.at<double>(1, 1);
    model.cx_px = k.at<double>(0, 2);
    model.cy_px = k.at<double>(1, 2);
    for (std::size_t i = 0; i < d.total(); ++i) model.distortion[i] = d.at<double>(static_cast<int>(i));
    if (!fs["rms_px"].empty()) model.rms_px = static_cast<double>(fs["rms_px"]);
    if (!fs["views"].empty()) model.views = static_cast<int>(fs["views"]);
    if (!fs["corners"].empty()) model.corners = static_cast<int>(fs["corners"]);
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a camera file OpenCV can read (" + std::string(e.what()) + ")");
  }
  model.source = CameraModelSource::kFile;
  model.file_name = std::filesystem::path(path).filename().string();
  model.Check(path);
  return model;
}

void WriteCameraFile(const CameraModel& model, const std::string& path) {
  model.Check(path);
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs.writeComment(
      "brushlab camera model: OpenCV's pinhole and distortion (k1 k2 p1 p2 k3), made by "
      "brushlab camera calibrate");
  fs << "image_width" << model.width_px << "image_height" << model.height_px;
  fs << "camera_matrix"
     << cv::Mat(cv::Matx33d(model.fx_px, 0, model.cx_px, 0, model.fy_px, model.cy_px, 0, 0, 1));
  fs << "distortion_coefficients"
     << cv::Mat(std::vector<double>(model.distortion.begin(), model.distortion.end())).t();
  fs << "rms_px" << model.rms_px << "views" << model.views << "corners" << model.corners;
  WriteTextFileAtomically(path, fs.releaseAndGetString());
}

}  // namespace brushlab
