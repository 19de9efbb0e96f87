#include "calibration/sheet_homography.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/error.h"
#include "datasets/marker_dictionary.h"

namespace brushlab {
namespace {

std::string IdList(const std::vector<int>& ids) {
  if (ids.empty()) return "none";
  std::string s;
  for (std::size_t i = 0; i < ids.size(); ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  return s;
}

// The shared table's id, checked against OpenCV's enumeration.
int DictionaryId(const std::string& name) {
  static_assert(cv::aruco::DICT_4X4_50 == 0 && cv::aruco::DICT_7X7_1000 == 15 &&
                    cv::aruco::DICT_ARUCO_ORIGINAL == 16,
                "datasets/marker_dictionary.cc follows cv::aruco's numbering");
  return static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(FindMarkerDictionary(name).opencv_id);
}

// The sheet position of corner `c` of a marker (order of the header).
cv::Point2d CornerInSheet(const Marker& m, int c) {
  const double h = 0.5 * m.size_mm;
  static const int kSx[4] = {-1, 1, 1, -1};
  static const int kSy[4] = {1, 1, -1, -1};
  return {m.x_mm + kSx[c] * h, m.y_mm + kSy[c] * h};
}

std::array<double, 9> ToArray(const cv::Mat& h) {
  std::array<double, 9> a{};
  cv::Mat n = h / h.at<double>(2, 2);
  for (int i = 0; i < 9; ++i) a[static_cast<std::size_t>(i)] = n.at<double>(i / 3, i % 3);
  return a;
}

}  // namespace

void HomographyOptions::Check() const {
  if (detection_max_side_px < 0) throw Error("HomographyOptions: detection_max_side_px must be >= 0");
  if (corner_refine_half_window_px < 1) {
    throw Error("HomographyOptions: corner_refine_half_window_px must be >= 1");
  }
  if (!(ransac_threshold_px > 0)) throw Error("HomographyOptions: ransac_threshold_px must be > 0");
  if (min_markers < 2) throw Error("HomographyOptions: min_markers must be >= 2 (8 corners)");
  if (!(max_rms_px > 0)) throw Error("HomographyOptions: max_rms_px must be > 0");
  lens.Check();
  edges.Check();
  if (camera.source == CameraModelSource::kSelf) {
    throw Error("HomographyOptions: camera must come from a camera file or be none");
  }
  if (camera.source == CameraModelSource::kFile) camera.Check("HomographyOptions: camera");
}

void TopViewRenderOptions::Check() const {
  if (!(px_per_mm > 0 && px_per_mm <= 100)) {
    throw Error("TopViewRenderOptions: px_per_mm must be in (0, 100]");
  }
}

void MapPoint(const std::array<double, 9>& h, double x, double y, double* ox, double* oy) {
  const double w = h[6] * x + h[7] * y + h[8];
  *ox = (h[0] * x + h[1] * y + h[2]) / w;
  *oy = (h[3] * x + h[4] * y + h[5]) / w;
}

std::string SheetHomography::BriefReport(int markers_planned) const {
  std::ostringstream out;
  out.precision(3);
  out << markers_found.size() << "/" << markers_planned << " markers, " << num_inliers << "/"
      << corners.size() << " corners, RMS " << rms_px << " px";
  if (camera.source != CameraModelSource::kNone) {
    out << " (" << rms_before_distortion_px << " px without the lens), lens "
        << camera.BriefReport();
  }
  return out.str();
}

SheetHomography EstimateSheetHomography(const Image8& gray, const SheetPlan& sheet,
                                        const std::string& what,
                                        const HomographyOptions& options) {
  options.Check();
  THROW_CHECK(gray.channels == 1 && gray.pixels.size() == gray.width * gray.height);
  using Clock = std::chrono::steady_clock;
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  const auto start = Clock::now();
  if (options.camera.source == CameraModelSource::kFile) {
    CheckCameraFitsPhoto(options.camera, static_cast<int>(gray.width),
                         static_cast<int>(gray.height), what);
  }
  const cv::Mat full(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8U,
                     const_cast<std::uint8_t*>(gray.pixels.data()));
  const int longest = std::max(full.cols, full.rows);
  double scale = 1.0;
  cv::Mat small = full;
  if (options.detection_max_side_px > 0 && longest > options.detection_max_side_px) {
    scale = static_cast<double>(longest) / options.detection_max_side_px;
    cv::resize(full, small, cv::Size(), 1.0 / scale, 1.0 / scale, cv::INTER_AREA);
  }
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(DictionaryId(sheet.dictionary));
  cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> found_corners;
  std::vector<int> found_ids;
  cv::aruco::detectMarkers(small, dictionary, found_corners, found_ids, parameters);

  std::map<int, const Marker*> planned;
  for (const Marker& m : sheet.markers) planned[m.id] = &m;
  SheetHomography result;
  result.image_width_px = full.cols;
  result.image_height_px = full.rows;
  std::vector<std::array<double, 2>> image_points;
  std::vector<std::array<double, 2>> sheet_points;
  // Per marker kept, its sides' edge points (empty where its corners stay
  // cornerSubPix's).
  std::vector<MarkerEdges> marker_edges;
  std::set<int> seen;
  for (std::size_t i = 0; i < found_ids.size(); ++i) {
    const int id = found_ids[i];
    const auto it = planned.find(id);
    if (it == planned.end() || seen.count(id)) {
      result.foreign_markers.push_back(id);
      continue;
    }
    seen.insert(id);
    std::vector<cv::Point2f> corners;
    for (const cv::Point2f& p : found_corners[i]) {
      corners.emplace_back(static_cast<float>((p.x + 0.5) * scale - 0.5),
                           static_cast<float>((p.y + 0.5) * scale - 0.5));
    }
    const int window = options.corner_refine_half_window_px;
    cv::cornerSubPix(full, corners, cv::Size(window, window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
    marker_edges.emplace_back();
    if (options.corners_from_edges) {
      std::array<PixelPoint, 4> quad{};
      for (int c = 0; c < 4; ++c) quad[c] = {corners[c].x, corners[c].y};
      MarkerEdges edges = FindMarkerEdges(gray, quad, options.edges);
      std::array<PixelPoint, 4> from_edges{};
      if (CornersFromEdges(edges, options.camera, &from_edges, options.edges)) {
        for (int c = 0; c < 4; ++c) {
          corners[c] = cv::Point2f(static_cast<float>(from_edges[c][0]),
                                   static_cast<float>(from_edges[c][1]));
        }
        marker_edges.back() = std::move(edges);
      }
    }
    for (int c = 0; c < 4; ++c) {
      const cv::Point2d s = CornerInSheet(*it->second, c);
      CornerResidual r;
      r.marker_id = id;
      r.corner = c;
      r.image_x_px = corners[static_cast<std::size_t>(c)].x;
      r.image_y_px = corners[static_cast<std::size_t>(c)].y;
      r.sheet_x_mm = s.x;
      r.sheet_y_mm = s.y;
      result.corners.push_back(r);
      image_points.push_back({r.image_x_px, r.image_y_px});
      sheet_points.push_back({s.x, s.y});
    }
  }
  result.markers_found.assign(seen.begin(), seen.end());
  std::sort(result.foreign_markers.begin(), result.foreign_markers.end());
  std::vector<int> planned_ids;
  for (const Marker& m : sheet.markers) planned_ids.push_back(m.id);
  const std::string found_text = "found markers " + IdList(result.markers_found) + " of " +
                                 IdList(planned_ids) +
                                 (result.foreign_markers.empty()
                                      ? std::string()
                                      : ", and markers " + IdList(result.foreign_markers) +
                                            " this sheet does not have");
  // Markers found, but no sheet mapping through them: a lens beyond what
  // the markers can fit is the likely cause.
  const std::string lens_hint =
      " (a lens that bends the sheet this much needs a camera file: brushlab camera calibrate, "
      "then calibrate --camera)";
  if (static_cast<int>(result.markers_found.size()) < options.min_markers) {
    throw Error(what + ": " + found_text + "; at least " + std::to_string(options.min_markers) +
                " are needed (is this a photo of this session's sheet, all of it in the frame? "
                "A lens that bends the markers out of shape needs a camera file: brushlab "
                "camera calibrate, then calibrate --camera)");
  }
  result.markers_s = seconds_since(start);
  const auto fit_start = Clock::now();
  // Sheet mm -> image px: the residuals are in photo pixels.
  SheetCameraFit fit;
  if (!FitSheetCamera(sheet_points, image_points, full.cols, full.rows, options.camera,
                      options.ransac_threshold_px, options.lens, &fit)) {
    throw Error(what + ": " + found_text + "; no homography fits their corners" + lens_hint);
  }
  if (fit.camera.source == CameraModelSource::kSelf) {
    // The sides are bent by the lens just found: their lines again, in
    // undistorted pixels, and the fit again on those corners.
    for (std::size_t m = 0; m < marker_edges.size(); ++m) {
      std::array<PixelPoint, 4> from_edges{};
      if (marker_edges[m].sides[0].empty() ||
          !CornersFromEdges(marker_edges[m], fit.camera, &from_edges, options.edges)) {
        continue;
      }
      for (int c = 0; c < 4; ++c) {
        CornerResidual& r = result.corners[m * 4 + static_cast<std::size_t>(c)];
        r.image_x_px = from_edges[c][0];
        r.image_y_px = from_edges[c][1];
        image_points[m * 4 + static_cast<std::size_t>(c)] = from_edges[c];
      }
    }
    if (!FitSheetCamera(sheet_points, image_points, full.cols, full.rows, options.camera,
                        options.ransac_threshold_px, options.lens, &fit)) {
      throw Error(what + ": " + found_text + "; no homography fits their corners" + lens_hint);
    }
  }
  result.image_from_sheet = fit.image_from_sheet;
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = fit.image_from_sheet[static_cast<std::size_t>(i)];
  result.sheet_from_image = ToArray(cv::Mat(image_from_sheet.inv()));
  result.camera = fit.camera;
  result.lens_selection = fit.selection;
  std::set<int> inlier_markers;
  for (std::size_t i = 0; i < result.corners.size(); ++i) {
    CornerResidual& r = result.corners[i];
    r.residual_x_px = fit.residual_px[i][0];
    r.residual_y_px = fit.residual_px[i][1];
    r.residual_px = std::hypot(r.residual_x_px, r.residual_y_px);
    r.residual_before_distortion_px = fit.residual_before_distortion_px[i];
    r.inlier = fit.inlier[i];
    if (r.inlier) inlier_markers.insert(r.marker_id);
  }
  result.num_inliers = fit.num_inliers;
  result.rms_px = fit.rms_px;
  result.rms_before_distortion_px = fit.rms_before_distortion_px;
  if (static_cast<int>(inlier_markers.size()) < options.min_markers) {
    throw Error(what + ": " + found_text + "; only markers " +
                IdList({inlier_markers.begin(), inlier_markers.end()}) +
                " agree on one homography, at least " + std::to_string(options.min_markers) +
                " are needed" + lens_hint);
  }
  result.fit_s = seconds_since(fit_start);
  if (result.rms_px > options.max_rms_px) {
    std::ostringstream out;
    out << what << ": " << found_text << "; the homography's reprojection RMS is "
        << result.rms_px << " px, over the limit of " << options.max_rms_px << " px" << lens_hint;
    throw Error(out.str());
  }
  return result;
}

TopView RenderRectifiedTopView(const Image8& gray, const SheetHomography& homography,
                               const SheetPlan& sheet, int sheet_index,
                               const TopViewRenderOptions& options) {
  options.Check();
  const cv::Mat full(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8U,
                     const_cast<std::uint8_t*>(gray.pixels.data()));
  const double s = options.px_per_mm;
  const int width = static_cast<int>(std::lround(sheet.width_mm * s));
  const int height = static_cast<int>(std::lround(sheet.height_mm * s));
  // top-view px -> sheet mm -> image px.
  const cv::Matx33d sheet_from_top(1 / s, 0, 0.5 / s, 0, -1 / s, sheet.height_mm - 0.5 / s, 0, 0, 1);
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = homography.image_from_sheet[static_cast<std::size_t>(i)];
  const cv::Matx33d image_from_top = image_from_sheet * sheet_from_top;
  TopView view;
  view.sheet = sheet_index;
  view.px_per_mm = s;
  view.image = AllocateImage(static_cast<std::uint64_t>(height), static_cast<std::uint64_t>(width), 1);
  // Rendered in place: warpPerspective and remap keep a destination of the
  // right size and type.
  cv::Mat top(height, width, CV_8U, view.image.pixels.data());
  const CameraModel& lens = homography.camera;
  if (!lens.HasDistortion()) {
    cv::warpPerspective(full, top, cv::Mat(image_from_top), cv::Size(width, height),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
  } else {
    // Through the lens: top view -> undistorted px -> photo px, in bands
    // of rows (no full-size map).
    constexpr int kBand = 16;
    const int bands = (height + kBand - 1) / kBand;
    cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
      cv::Mat map_col(kBand, width, CV_32F), map_row(kBand, width, CV_32F);
      for (int band = range.start; band < range.end; ++band) {
        const int r0 = band * kBand;
        const int r1 = std::min(height, r0 + kBand);
        for (int r = r0; r < r1; ++r) {
          float* mc = map_col.ptr<float>(r - r0);
          float* mr = map_row.ptr<float>(r - r0);
          for (int c = 0; c < width; ++c) {
            const cv::Vec3d p = image_from_top * cv::Vec3d(c, r, 1.0);
            double col = 0.0, row = 0.0;
            lens.Distort(p[0] / p[2], p[1] / p[2], &col, &row);
            mc[c] = static_cast<float>(col);
            mr[c] = static_cast<float>(row);
          }
        }
        cv::Mat dst = top.rowRange(r0, r1);
        cv::remap(full, dst, map_col.rowRange(0, r1 - r0), map_row.rowRange(0, r1 - r0),
                  cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
      }
    });
  }
  THROW_CHECK(top.data == view.image.pixels.data());
  return view;
}

}  // namespace brushlab
