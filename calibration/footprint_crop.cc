#include "calibration/footprint_crop.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/error.h"

namespace brushlab {
namespace {

cv::Mat Wrap(const Image8& image) {
  return cv::Mat(static_cast<int>(image.height), static_cast<int>(image.width),
                 CV_8UC(static_cast<int>(image.channels)), const_cast<std::uint8_t*>(image.pixels.data()));
}

}  // namespace

void FootprintCropOptions::Check() const {
  if (!(margin_mm >= 0)) throw Error("footprint crop: margin_mm must be >= 0");
  if (!(px_per_mm > 0)) throw Error("footprint crop: px_per_mm must be > 0");
  if (!(max_pixels >= 1)) throw Error("footprint crop: max_pixels must be >= 1");
}

FootprintCropBox FootprintCropBoxAround(const std::vector<Point2>& points,
                                        const FootprintCropOptions& options) {
  options.Check();
  double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
  for (const Point2& p : points) {
    if (!std::isfinite(p.u) || !std::isfinite(p.v)) continue;
    u_lo = std::min(u_lo, p.u), u_hi = std::max(u_hi, p.u);
    v_lo = std::min(v_lo, p.v), v_hi = std::max(v_hi, p.v);
  }
  if (u_lo > u_hi) u_lo = -6, u_hi = 6, v_lo = -10, v_hi = 4;
  const double m = options.margin_mm;
  u_lo -= m, u_hi += m, v_lo -= m, v_hi += m;
  const double q = std::min(options.px_per_mm, std::sqrt(options.max_pixels / ((u_hi - u_lo) * (v_hi - v_lo))));
  return {u_lo, v_hi, q, static_cast<int>(std::ceil((u_hi - u_lo) * q)) + 1,
          static_cast<int>(std::ceil((v_hi - v_lo) * q)) + 1};
}

Image8 CropTopView(const TopView& view, double sheet_height_mm, double origin_x_mm,
                   double origin_y_mm, double direction_deg, const FootprintCropBox& box) {
  // The sheet point of (u, v) is origin + u * (+u axis) + v * (+v axis),
  // +v = (cos phi, sin phi), +u = (sin phi, -cos phi) (right of travel);
  // top-view pixel centres are at x = (col + 0.5) / s, y = H - (row + 0.5) / s
  // (sheet_homography.h).
  const double q = box.px_per_mm, sp = view.px_per_mm;
  const double phi = direction_deg * std::numbers::pi / 180.0, c = std::cos(phi), sn = std::sin(phi);
  const double x0 = origin_x_mm + box.u_min * sn + box.v_max * c;
  const double y0 = origin_y_mm - box.u_min * c + box.v_max * sn;
  const cv::Matx23d top_from_crop(sp * sn / q, -sp * c / q, x0 * sp - 0.5,
                                  sp * c / q, sp * sn / q, (sheet_height_mm - y0) * sp - 0.5);
  cv::Mat out;
  cv::warpAffine(Wrap(view.image), out, cv::Mat(top_from_crop), cv::Size(box.width, box.height),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar::all(128));
  Image8 crop;
  crop.height = static_cast<std::uint64_t>(out.rows);
  crop.width = static_cast<std::uint64_t>(out.cols);
  crop.channels = static_cast<std::uint64_t>(out.channels());
  crop.pixels.assign(out.data, out.data + out.total() * out.elemSize());
  return crop;
}

}  // namespace brushlab
