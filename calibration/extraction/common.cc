#include "calibration/extraction/common.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "datasets/error.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace brushlab::extraction {

double OtsuThreshold(const std::vector<float>& values, double lo, double hi) {
  return OtsuThreshold(values.data(), values.size(), lo, hi);
}

double OtsuThreshold(const float* values, std::size_t n, double lo, double hi) {
  constexpr int kLast = kOtsuBins - 1;
  // Counted as integers (a double's sum of ones is exact: the same
  // histogram), two values' bins at a time where SSE2 is (the division is
  // most of the loop: per lane the same double arithmetic and truncation).
  // Four histograms, added up at the end (integers: the same counts),
  // so that a run of values in one bin (the paper, most of a patch) is not
  // one chain of increments of the same counter.
  constexpr std::size_t kCopies = 4;
  std::vector<std::int64_t> count(kCopies * kOtsuBins, 0);
  std::int64_t* copy[kCopies] = {count.data(), count.data() + kOtsuBins, count.data() + 2 * kOtsuBins,
                                 count.data() + 3 * kOtsuBins};
  const double range = hi - lo;
  std::size_t k = 0;
#if defined(__SSE2__)
  const __m128d lo2 = _mm_set1_pd(lo), range2 = _mm_set1_pd(range), last2 = _mm_set1_pd(kLast);
  const auto bins = [&](std::size_t at) {
    const __m128d v = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(values + at))));
    return _mm_cvttpd_epi32(_mm_mul_pd(_mm_div_pd(_mm_sub_pd(v, lo2), range2), last2));
  };
  for (; k + 4 <= n; k += 4) {
    const __m128i a = bins(k), b = bins(k + 2);
    ++copy[0][std::clamp(_mm_cvtsi128_si32(a), 0, kLast)];
    ++copy[1][std::clamp(_mm_cvtsi128_si32(_mm_shuffle_epi32(a, 1)), 0, kLast)];
    ++copy[2][std::clamp(_mm_cvtsi128_si32(b), 0, kLast)];
    ++copy[3][std::clamp(_mm_cvtsi128_si32(_mm_shuffle_epi32(b, 1)), 0, kLast)];
  }
#endif
  for (; k < n; ++k) {
    const int b = std::clamp(static_cast<int>((values[k] - lo) / range * kLast), 0, kLast);
    ++copy[0][b];
  }
  std::vector<double> hist(kOtsuBins);
  for (int i = 0; i < kOtsuBins; ++i) {
    hist[static_cast<std::size_t>(i)] = static_cast<double>(copy[0][i] + copy[1][i] + copy[2][i] + copy[3][i]);
  }
  double total = 0, sum = 0;
  for (int i = 0; i < kOtsuBins; ++i) {
    total += hist[i];
    sum += i * hist[i];
  }
  double w0 = 0, sum0 = 0, best = -1;
  int best_i = kOtsuBins / 2 - 1;
  for (int i = 0; i < kLast; ++i) {
    w0 += hist[i];
    sum0 += i * hist[i];
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_i = i;
    }
  }
  // The bin's middle.
  return lo + (best_i + 0.5) / kLast * (hi - lo);
}

Components LabelComponents(const cv::Mat& mask) {
  Components c;
  // Labelled over the set pixels' box alone (a patch's masks are mostly
  // empty), its corner moved to even coordinates: OpenCV numbers the
  // components in the order its 2 x 2 blocks first meet them, and the
  // blocks stay those of the whole mask, so the labels are the same.
  const cv::Rect box = cv::boundingRect(mask);
  c.labels = cv::Mat::zeros(mask.size(), CV_32S);
  if (box.empty()) {
    c.area.assign(1, 0);  // the background alone
    return c;
  }
  const int x0 = box.x & ~1, y0 = box.y & ~1;
  const cv::Rect roi(x0, y0, box.x + box.width - x0, box.y + box.height - y0);
  cv::Mat part = c.labels(roi);
  const cv::Mat set_part = mask(roi);
  const int n = cv::connectedComponents(set_part, part, 8, CV_32S);
  THROW_CHECK(part.data == c.labels.ptr(roi.y, roi.x));  // written in place
  c.area.assign(static_cast<std::size_t>(n), 0);
  // A pixel is labelled where the mask is set: the mask's bytes are read,
  // eight at a time over its empty stretches (most of a patch), and a
  // label only under a set byte.
  int* area = c.area.data();
  for (int r = 0; r < part.rows; ++r) {
    const int* row = part.ptr<int>(r);
    const std::uint8_t* set = set_part.ptr<std::uint8_t>(r);
    const int cols = part.cols;
    int col = 0;
    while (col < cols) {
      if (col + 8 <= cols) {
        std::uint64_t word;
        std::memcpy(&word, set + col, sizeof(word));
        if (word == 0) {
          col += 8;
          continue;
        }
      }
      if (row[col] != 0) ++area[row[col]];
      ++col;
    }
  }
  return c;
}

std::vector<cv::Point> RowEnds(const cv::Mat& mask) {
  std::vector<cv::Point> ends;
  for (int r = 0; r < mask.rows; ++r) {
    const std::uint8_t* row = mask.ptr<std::uint8_t>(r);
    const int cols = mask.cols;
    // Over empty stretches eight bytes at a time, from either end.
    int first = 0;
    std::uint64_t word;
    while (first + 8 <= cols && (std::memcpy(&word, row + first, sizeof(word)), word == 0)) first += 8;
    while (first < cols && row[first] == 0) ++first;
    if (first == cols) continue;
    int last = cols - 1;
    while (last - 7 > first && (std::memcpy(&word, row + last - 7, sizeof(word)), word == 0)) last -= 8;
    while (row[last] == 0) --last;
    ends.emplace_back(first, r);
    if (last != first) ends.emplace_back(last, r);
  }
  return ends;
}

std::vector<Point2>::const_iterator Rearmost(const std::vector<Point2>& outline) {
  return std::min_element(outline.begin(), outline.end(), [](const Point2& a, const Point2& b) { return a.v < b.v; });
}

std::vector<Point2>::const_iterator Foremost(const std::vector<Point2>& outline) {
  return std::max_element(outline.begin(), outline.end(), [](const Point2& a, const Point2& b) { return a.v < b.v; });
}

std::vector<double> SecondNeighbourDeviations(const std::vector<Point2>& outline) {
  const std::size_t m = outline.size();
  std::vector<double> deviation(m);
  for (std::size_t i = 0; i < m; ++i) {
    const Point2& a = outline[(i + m - 2) % m];
    const Point2& b = outline[i];
    const Point2& c = outline[(i + 2) % m];
    deviation[i] = std::hypot(b.u - 0.5 * (a.u + c.u), b.v - 0.5 * (a.v + c.v));
  }
  return deviation;
}

}  // namespace brushlab::extraction
