#include "calibration/benchmark_overlay.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "acquisition/virtual/virtual_brush.h"
#include "calibration/lens_resampling.h"
#include "datasets/error.h"
#include "imaging/photo_io.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;
// Resolution of the close-up, px/mm.
constexpr double kPxPerMm = 60.0;
// Fixed-point bits of the drawn points (sub-pixel anti-aliased lines).
constexpr int kShift = 4;

}  // namespace

void WriteBenchmarkOverlay(const Image8& gray, const SheetHomography& homography,
                           const PlannedStroke& s, double along_mm, const BrushProfile& profile,
                           const FootprintExtraction& e, const std::string& path) {
  const std::vector<Point2> truth_outline =
      FootprintOutline(profile, s.pressure_mm, s.inclination_deg, 256);
  double u_lo = 1e9, u_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  for (const Point2& q : truth_outline) {
    u_lo = std::min(u_lo, q.u);
    u_hi = std::max(u_hi, q.u);
    v_lo = std::min(v_lo, q.v);
    v_hi = std::max(v_hi, q.v);
  }
  // Room around the footprint: the body behind it, the paper ahead.
  u_lo -= 1.0, u_hi += 1.0, v_lo -= 1.5, v_hi += 1.0;
  const int cols = static_cast<int>((u_hi - u_lo) * kPxPerMm);
  const int rows = static_cast<int>((v_hi - v_lo) * kPxPerMm);
  const double phi = s.direction_deg * kRad;
  const double tx = std::cos(phi), ty = std::sin(phi), rx = std::sin(phi), ry = -std::cos(phi);
  const double x = s.x_mm + along_mm * tx, y = s.y_mm + along_mm * ty;
  // Close-up (col, row): u = u_lo + col / px, v = v_hi - row / px.
  const cv::Matx33d sheet_from_out(rx / kPxPerMm, -tx / kPxPerMm, x + u_lo * rx + v_hi * tx,
                                   ry / kPxPerMm, -ty / kPxPerMm, y + u_lo * ry + v_hi * ty, 0, 0, 1);
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = homography.image_from_sheet[static_cast<std::size_t>(i)];
  const cv::Mat src(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8UC1,
                    const_cast<std::uint8_t*>(gray.pixels.data()));
  cv::Mat out;
  if (homography.camera.HasDistortion()) {
    // The homography is in undistorted pixels: the photo read through the lens.
    ResamplePatch(src, src, 0, 0, image_from_sheet * sheet_from_out, homography.camera,
                  cv::Size(cols, rows), &out);
    cv::patchNaNs(out, 0.0);
  } else {
    cv::warpPerspective(src, out, cv::Mat(image_from_sheet * sheet_from_out), cv::Size(cols, rows),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  }
  cv::normalize(out, out, 0, 255, cv::NORM_MINMAX, CV_8U);
  cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  const auto to_px = [&](const Point2& q) {
    return cv::Point(static_cast<int>(std::lround((q.u - u_lo) * kPxPerMm * (1 << kShift))),
                     static_cast<int>(std::lround((v_hi - q.v) * kPxPerMm * (1 << kShift))));
  };
  const auto draw = [&](const std::vector<Point2>& outline, const FootprintVertices& v,
                        cv::Scalar colour) {
    std::vector<cv::Point> poly;
    for (const Point2& q : outline) poly.push_back(to_px(q));
    if (!poly.empty()) cv::polylines(out, poly, true, colour, 1, cv::LINE_AA, kShift);
    for (const Point2& q : v) {
      if (std::isfinite(q.u)) cv::circle(out, to_px(q), 3 << kShift, colour, 1, cv::LINE_AA, kShift);
    }
  };
  draw(truth_outline, TrueVertices(profile, s.pressure_mm, s.inclination_deg), cv::Scalar(0, 200, 0));
  draw(e.outline, e.vertices, cv::Scalar(0, 0, 255));
  Image8 rgb = AllocateImage(static_cast<std::uint64_t>(out.rows), static_cast<std::uint64_t>(out.cols), 3);
  cv::Mat into(out.rows, out.cols, CV_8UC3, rgb.pixels.data());
  cv::cvtColor(out, into, cv::COLOR_BGR2RGB);
  WritePhoto(rgb, path);
}

}  // namespace brushlab
