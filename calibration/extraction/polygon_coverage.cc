#include "calibration/extraction/polygon_coverage.h"

#include <algorithm>
#include <cmath>

#include "datasets/error.h"

namespace brushlab {
namespace {

// Accumulates one edge into `acc` (rows x (cols + 1), row-major): per row,
// the signed area the edge puts to the right of it in each cell. Coordinates
// are cell corners: cell (c, r) covers [c, c + 1) x [r, r + 1).
void AccumulateEdge(double x0, double y0, double x1, double y1, int cols, int rows,
                    std::vector<float>* acc) {
  if (y0 == y1) return;
  const double direction = y0 < y1 ? 1.0 : -1.0;
  if (y0 > y1) {
    std::swap(x0, x1);
    std::swap(y0, y1);
  }
  const double dxdy = (x1 - x0) / (y1 - y0);
  // Cut at the top and bottom of the grid.
  if (y0 < 0.0) {
    x0 -= y0 * dxdy;
    y0 = 0.0;
  }
  if (y1 > rows) {
    x1 -= (y1 - rows) * dxdy;
    y1 = rows;
  }
  if (!(y1 > y0)) return;
  const std::size_t stride = static_cast<std::size_t>(cols) + 1;
  // Left of the grid, the edge's area lands in cell 0 (clamped below).
  const double x_lo = 0.0, x_hi = static_cast<double>(cols);
  double x = x0;
  const int r_begin = static_cast<int>(std::floor(y0));
  const int r_end = static_cast<int>(std::ceil(y1));
  for (int r = r_begin; r < r_end; ++r) {
    const double dy = std::min(r + 1.0, y1) - std::max(static_cast<double>(r), y0);
    const double x_next = x + dxdy * dy;
    const double d = dy * direction;
    double xa = std::clamp(std::min(x, x_next), x_lo, x_hi);
    double xb = std::clamp(std::max(x, x_next), x_lo, x_hi);
    float* row = acc->data() + static_cast<std::size_t>(r) * stride;
    const int ca = static_cast<int>(std::floor(xa));
    const int cb = static_cast<int>(std::ceil(xb));
    if (ca >= cols) {
      // Right of the grid: nothing it covers is in it.
      x = x_next;
      continue;
    }
    if (cb <= ca + 1) {
      // Within one cell: the area right of the edge's mean x.
      const double xm = 0.5 * (xa + xb) - ca;
      row[ca] += static_cast<float>(d - d * xm);
      row[ca + 1] += static_cast<float>(d * xm);
    } else {
      const double s = 1.0 / (xb - xa);
      const double fa = xa - ca;
      const double a0 = 0.5 * s * (1.0 - fa) * (1.0 - fa);
      const double fb = xb - cb + 1.0;
      const double am = 0.5 * s * fb * fb;
      row[ca] += static_cast<float>(d * a0);
      if (cb == ca + 2) {
        row[ca + 1] += static_cast<float>(d * (1.0 - a0 - am));
      } else {
        const double a1 = s * (1.5 - fa);
        row[ca + 1] += static_cast<float>(d * (a1 - a0));
        for (int c = ca + 2; c < cb - 1; ++c) row[c] += static_cast<float>(d * s);
        const double a2 = a1 + (cb - ca - 3) * s;
        row[cb - 1] += static_cast<float>(d * (1.0 - a2 - am));
      }
      row[cb] += static_cast<float>(d * am);
    }
    x = x_next;
  }
}

}  // namespace

void AddPolygonCoverage(const std::vector<cv::Point2d>& points, cv::Mat* coverage) {
  THROW_CHECK(coverage != nullptr && coverage->type() == CV_32F);
  const int cols = coverage->cols, rows = coverage->rows;
  if (points.size() < 3 || cols == 0 || rows == 0) return;
  std::vector<float> acc(static_cast<std::size_t>(rows) * (cols + 1), 0.0f);
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2d& a = points[i];
    const cv::Point2d& b = points[(i + 1) % n];
    // Cell centres at integers: corners at half-integers.
    AccumulateEdge(a.x + 0.5, a.y + 0.5, b.x + 0.5, b.y + 0.5, cols, rows, &acc);
  }
  for (int r = 0; r < rows; ++r) {
    const float* in = acc.data() + static_cast<std::size_t>(r) * (cols + 1);
    float* out = coverage->ptr<float>(r);
    float sum = 0.0f;
    for (int c = 0; c < cols; ++c) {
      sum += in[c];
      out[c] = std::min(1.0f, out[c] + std::min(1.0f, std::abs(sum)));
    }
  }
}

}  // namespace brushlab
