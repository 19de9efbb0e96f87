#include "calibration/lens_resampling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "datasets/error.h"

namespace brushlab {

void ResamplePatch(const cv::Mat& photo, const cv::Mat& roi, int x0, int y0,
                   const cv::Matx33d& image_from_patch, const CameraModel& lens, cv::Size size,
                   cv::Mat* patch) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (!lens.HasDistortion()) {
    const cv::Matx33d shift(1, 0, -x0, 0, 1, -y0, 0, 0, 1);
    cv::warpPerspective(roi, *patch, cv::Mat(shift * image_from_patch), size,
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                        cv::Scalar(nan));
    return;
  }
  THROW_CHECK(photo.type() == CV_8UC1);
  // The exact photo points at the nodes.
  const int node_cols = (size.width - 1) / kLensNodeStep + 2;
  const int node_rows = (size.height - 1) / kLensNodeStep + 2;
  std::vector<cv::Point2d> node(static_cast<std::size_t>(node_cols * node_rows));
  double x_lo = 1e18, x_hi = -1e18, y_lo = 1e18, y_hi = -1e18;
  for (int j = 0; j < node_rows; ++j) {
    for (int i = 0; i < node_cols; ++i) {
      const cv::Vec3d q =
          image_from_patch * cv::Vec3d(i * kLensNodeStep, j * kLensNodeStep, 1.0);
      cv::Point2d& p = node[static_cast<std::size_t>(j * node_cols + i)];
      lens.Distort(q[0] / q[2], q[1] / q[2], &p.x, &p.y);
      x_lo = std::min(x_lo, p.x);
      x_hi = std::max(x_hi, p.x);
      y_lo = std::min(y_lo, p.y);
      y_hi = std::max(y_hi, p.y);
    }
  }
  patch->create(size, CV_32F);
  // The photo region the points fall in (bilinear reads one pixel beyond).
  const int bx0 = std::max(0, static_cast<int>(std::floor(x_lo)) - 2);
  const int by0 = std::max(0, static_cast<int>(std::floor(y_lo)) - 2);
  const int bx1 = std::min(photo.cols, static_cast<int>(std::ceil(x_hi)) + 3);
  const int by1 = std::min(photo.rows, static_cast<int>(std::ceil(y_hi)) + 3);
  if (bx1 - bx0 < 2 || by1 - by0 < 2) {
    patch->setTo(cv::Scalar(nan));
    return;
  }
  cv::Mat region;
  photo(cv::Rect(bx0, by0, bx1 - bx0, by1 - by0)).convertTo(region, CV_32F);
  cv::Mat map_x(size, CV_32F), map_y(size, CV_32F);
  for (int r = 0; r < size.height; ++r) {
    const int j = r / kLensNodeStep;
    const double wy = static_cast<double>(r % kLensNodeStep) / kLensNodeStep;
    const cv::Point2d* n0 = &node[static_cast<std::size_t>(j * node_cols)];
    const cv::Point2d* n1 = n0 + node_cols;
    float* mx = map_x.ptr<float>(r);
    float* my = map_y.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      const int i = c / kLensNodeStep;
      const double wx = static_cast<double>(c % kLensNodeStep) / kLensNodeStep;
      const cv::Point2d top = n0[i] + wx * (n0[i + 1] - n0[i]);
      const cv::Point2d bottom = n1[i] + wx * (n1[i + 1] - n1[i]);
      const cv::Point2d p = top + wy * (bottom - top);
      mx[c] = static_cast<float>(p.x - bx0);
      my[c] = static_cast<float>(p.y - by0);
    }
  }
  cv::remap(region, *patch, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(nan));
}

}  // namespace brushlab
