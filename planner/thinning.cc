#include "planner/thinning.h"

#include <vector>

#include "datasets/error.h"

namespace brushlab {
namespace {

// One sub-iteration (`second` = the second): removes, all at once, the
// pixels of `image` (0/1) that are on the boundary (B in 2..6 neighbours),
// simple (one 0-to-1 transition around them, A = 1) and on the side the
// sub-iteration thins (south-east, then north-west). True if any went.
bool ThinOnce(cv::Mat* image, bool second, std::vector<std::uint8_t>* marker) {
  const int rows = image->rows, cols = image->cols;
  marker->assign(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols), 0);
  bool changed = false;
  for (int i = 1; i < rows - 1; ++i) {
    const std::uint8_t* up = image->ptr<std::uint8_t>(i - 1);
    const std::uint8_t* row = image->ptr<std::uint8_t>(i);
    const std::uint8_t* down = image->ptr<std::uint8_t>(i + 1);
    for (int j = 1; j < cols - 1; ++j) {
      if (row[j] == 0) continue;
      const int p2 = up[j], p3 = up[j + 1], p4 = row[j + 1], p5 = down[j + 1];
      const int p6 = down[j], p7 = down[j - 1], p8 = row[j - 1], p9 = up[j - 1];
      const int a = (p2 == 0 && p3 == 1) + (p3 == 0 && p4 == 1) + (p4 == 0 && p5 == 1) +
                    (p5 == 0 && p6 == 1) + (p6 == 0 && p7 == 1) + (p7 == 0 && p8 == 1) +
                    (p8 == 0 && p9 == 1) + (p9 == 0 && p2 == 1);
      const int b = p2 + p3 + p4 + p5 + p6 + p7 + p8 + p9;
      const int m1 = second ? p2 * p4 * p8 : p2 * p4 * p6;
      const int m2 = second ? p2 * p6 * p8 : p4 * p6 * p8;
      if (a == 1 && b >= 2 && b <= 6 && m1 == 0 && m2 == 0) {
        (*marker)[static_cast<std::size_t>(i) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(j)] = 1;
        changed = true;
      }
    }
  }
  if (!changed) return false;
  for (int i = 1; i < rows - 1; ++i) {
    std::uint8_t* row = image->ptr<std::uint8_t>(i);
    const std::uint8_t* m = marker->data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(cols);
    for (int j = 1; j < cols - 1; ++j) {
      if (m[j]) row[j] = 0;
    }
  }
  return true;
}

}  // namespace

cv::Mat ThinZhangSuen(const cv::Mat& binary) {
  THROW_CHECK(binary.type() == CV_8UC1);
  cv::Mat image(binary.size(), CV_8UC1);
  for (int i = 0; i < binary.rows; ++i) {
    const std::uint8_t* in = binary.ptr<std::uint8_t>(i);
    std::uint8_t* out = image.ptr<std::uint8_t>(i);
    for (int j = 0; j < binary.cols; ++j) out[j] = in[j] >= 128 ? 1 : 0;
  }
  std::vector<std::uint8_t> marker;
  // Until a pass of both sub-iterations removes nothing.
  for (;;) {
    const bool first = ThinOnce(&image, false, &marker);
    const bool second = ThinOnce(&image, true, &marker);
    if (!first && !second) break;
  }
  image *= 255;
  return image;
}

}  // namespace brushlab
