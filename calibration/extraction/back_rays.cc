#include "calibration/extraction/back_rays.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include <opencv2/imgproc.hpp>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "calibration/extraction/common.h"

namespace brushlab::extraction {
namespace {

// The fewest pixels in each of the two windows a step is read with, and
// the fewest of a jump allowed from one ray to the next.
constexpr int kMinWindowPx = 3;
constexpr int kMinJumpPx = 4;
// Steps are read from two windows out from the centre (the first inside
// window clear of it).
constexpr int kMinRadiusWindows = 2;
// A score no path reaches, and one above which a path reached it.
constexpr double kUnreached = -1e18;
constexpr double kReached = -1e17;
// The back must stand out on the middle rays: one in kSideRayDivisor of
// the rays at each side left out (they run close to the body's edges),
// and more than one in kMinRayDivisor of them counted.
constexpr int kSideRayDivisor = 5;
constexpr int kMinRayDivisor = 4;

#if defined(__x86_64__)
bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

// BestPredecessors' loop four radii at a time in each AVX2 register: per lane the
// same subtraction and the same strict comparison, in the same order, as
// the one radius at a time below. Returns the radii done.
__attribute__((target("avx2"))) int BestPredecessorsAvx2(const double* candidate, const double* pen, int span, int n,
                                                         double* best, int* best_i, int max_jump) {
  // Eight radii a round, two chains of comparisons side by side.
  constexpr int kRound = 8;
  int j = 0;
  for (; j + kRound <= n; j += kRound) {
    __m256d m0 = _mm256_set1_pd(-std::numeric_limits<double>::infinity()), m1 = m0;
    __m256d at0 = _mm256_setzero_pd(), at1 = at0;
    for (int d = 0; d < span; ++d) {
      const __m256d penalty = _mm256_set1_pd(pen[d]), dd = _mm256_set1_pd(d);
      const __m256d v0 = _mm256_sub_pd(_mm256_loadu_pd(candidate + j + d), penalty);
      const __m256d v1 = _mm256_sub_pd(_mm256_loadu_pd(candidate + j + 4 + d), penalty);
      // Ordered: false for a NaN, as v > m is.
      const __m256d greater0 = _mm256_cmp_pd(v0, m0, _CMP_GT_OQ), greater1 = _mm256_cmp_pd(v1, m1, _CMP_GT_OQ);
      m0 = _mm256_blendv_pd(m0, v0, greater0);
      m1 = _mm256_blendv_pd(m1, v1, greater1);
      at0 = _mm256_blendv_pd(at0, dd, greater0);
      at1 = _mm256_blendv_pd(at1, dd, greater1);
    }
    alignas(32) double ms[kRound], ats[kRound];
    _mm256_store_pd(ms, m0);
    _mm256_store_pd(ms + 4, m1);
    _mm256_store_pd(ats, at0);
    _mm256_store_pd(ats + 4, at1);
    for (int l = 0; l < kRound; ++l) {
      if (!(ms[l] > kUnreached)) continue;
      best[j + l] = ms[l];
      best_i[j + l] = j + l + static_cast<int>(ats[l]) - max_jump;
    }
  }
  return j;
}
#endif

}  // namespace

void BestPredecessors(const std::vector<double>& previous, const std::vector<double>& penalty, int max_jump,
                      std::vector<double>* best, std::vector<int>* best_i) {
  const int n = static_cast<int>(previous.size());
  const int span = 2 * max_jump + 1;
  best->assign(previous.size(), kUnreached);
  best_i->assign(previous.size(), -1);
  // The candidates padded by max_jump at both ends, an unreached radius
  // -inf: its value v = -inf - penalty never exceeds the start, as the
  // unreached one skipped never did; a NaN is never greater either. The
  // padding stands for the radii beyond the ray's ends, never greater. So
  // the same values are compared in the same order as radius by radius.
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  std::vector<double> candidate(static_cast<std::size_t>(n + 2 * max_jump), kNone);
  for (int i = 0; i < n; ++i) {
    const double v = previous[static_cast<std::size_t>(i)];
    if (!(v <= kReached)) candidate[static_cast<std::size_t>(i + max_jump)] = v;
  }
  const double* pen = penalty.data();
  // Radius j's candidates are candidate[j .. j + span) (padded indices);
  // the first of the greatest is kept (strictly greater replaces it).
  const auto finish = [&](int j, double m, int d) {
    if (!(m > kUnreached)) return;
    (*best)[static_cast<std::size_t>(j)] = m;
    (*best_i)[static_cast<std::size_t>(j)] = j + d - max_jump;
  };
  int j = 0;
#if defined(__x86_64__)
  if (HasAvx2()) j = BestPredecessorsAvx2(candidate.data(), pen, span, n, best->data(), best_i->data(), max_jump);
#endif
  for (; j < n; ++j) {
    double m = kNone;
    int at = 0;
    const double* c = candidate.data() + j;
    for (int d = 0; d < span; ++d) {
      const double v = c[d] - pen[d];
      const bool greater = v > m;
      at = greater ? d : at;
      m = greater ? v : m;
    }
    finish(j, m, at);
  }
}

BackRays FindBackAlongRays(const Patch& p, const StrokeBody& stroke_body, const BodySides& sides, const Blur& blur,
                           const Levels& levels, const DwellPosition& dwell, const RayOptions& o) {
  BackRays out;
  const cv::Mat& body = stroke_body.body;
  const cv::Mat& body_distance = stroke_body.body_distance;
  const int cu = levels.run.cu;
  const double full_width = sides.full_width_px;
  const double pixel_noise = levels.pixel_noise;
  const auto row_width = [&](int r) {
    int a = cu, b = cu;
    while (a > 0 && body.at<std::uint8_t>(r, a - 1)) --a;
    while (b + 1 < body.cols && body.at<std::uint8_t>(r, b + 1)) ++b;
    return b - a + 1;
  };
  int r_wide = -1;
  for (int r = levels.run.r_front; r > levels.run.r_back; --r) {
    if (body.at<std::uint8_t>(r, cu) &&
        row_width(r) >= full_width - std::max(o.widest_tolerance_px, o.widest_tolerance * full_width)) {
      r_wide = r;
      break;
    }
  }
  out.r_wide = r_wide;
  const double cx = p.Col(sides.u_path_mm), cy = r_wide;
  const int w = std::max(kMinWindowPx, static_cast<int>(std::lround(o.window_mm * p.s)));
  const int n_angles = o.count;
  // Ray k's direction: from one side (pi) through straight back to the
  // other (2 pi).
  const auto ray_angle = [&](int k) { return std::numbers::pi + std::numbers::pi * k / (n_angles - 1); };
  const int n_radii = static_cast<int>(std::max(o.reach_widths * full_width, o.reach_mm * p.s));
  const int r_min = std::max(kMinRadiusWindows * w, static_cast<int>(o.min_radius_widths * full_width));
  // Half-way from the body to the paper: beyond it the ray is on paper.
  const double paper_gate = 0.5 * (levels.body + 1.0);
  if (r_wide <= 0) return out;
  std::vector<std::vector<float>> strength(n_angles, std::vector<float>(n_radii, 0.0f));
  std::vector<int> reach_of(n_angles, 0);
  std::vector<float> ray(n_radii + w + 1);
  std::vector<char> in_body(n_radii + w + 1);
  for (int k = 0; k < n_angles; ++k) {
    const double a = ray_angle(k);
    const double dx = std::cos(a), dy = std::sin(a);
    int last = 0;
    for (int j = 0; j < n_radii + w + 1; ++j) {
      const double x = cx + j * dx, y = cy + j * dy;
      const int xi = static_cast<int>(RoundToNearest(x)), yi = static_cast<int>(RoundToNearest(y));
      // On the body and clear of its paper edges (their blur).
      in_body[j] = xi >= 0 && yi >= 0 && xi < body.cols && yi < body.rows &&
                   body_distance.at<float>(yi, xi) > o.clearance_blurs * blur.max_px + o.clearance_px;
      ray[j] = in_body[j] ? Bilinear(p.smooth, x, y) : 1.0f;
      if (in_body[j] && last == j - 1) last = j;
    }
    reach_of[k] = last;
    for (int j = r_min; j + w <= last && j < n_radii; ++j) {
      double inside = 0, outside = 0;
      for (int t = 1; t <= w; ++t) {
        inside += ray[j - t];
        outside += ray[j + t - 1];
      }
      inside /= w;
      outside /= w;
      if (outside < paper_gate) strength[k][j] = static_cast<float>(outside - inside);
    }
  }
  // Best path: the sum of the steps taken, less a little per pixel of
  // change from one ray to the next.
  const int max_jump = std::max(kMinJumpPx, static_cast<int>(o.max_jump_mm * p.s));
  const double lambda = o.smoothness * pixel_noise;
  std::vector<std::vector<double>> score(n_angles, std::vector<double>(n_radii, kUnreached));
  std::vector<std::vector<int>> from(n_angles, std::vector<int>(n_radii, -1));
  for (int j = 0; j < n_radii; ++j) score[0][j] = strength[0][j];
  std::vector<double> penalty(static_cast<std::size_t>(2 * max_jump + 1));  // by jump + max_jump
  for (int d = -max_jump; d <= max_jump; ++d) penalty[static_cast<std::size_t>(d + max_jump)] = lambda * std::abs(d);
  for (int k = 1; k < n_angles; ++k) {
    BestPredecessors(score[k - 1], penalty, max_jump, &score[k], &from[k]);
    for (int j = 0; j < n_radii; ++j) score[k][j] += strength[k][j];
  }
  int j_end = static_cast<int>(std::max_element(score.back().begin(), score.back().end()) - score.back().begin());
  std::vector<int> path(n_angles);
  for (int k = n_angles - 1; k >= 0; --k) {
    path[k] = j_end;
    if (k > 0) j_end = from[k][j_end];
    if (j_end < 0) break;
  }
  // Ray k found the back: its step lies on the body, clear of the edges.
  const auto found = [&](int k) { return path[k] >= r_min && path[k] + w <= reach_of[k]; };
  // Accept only a back that stands out of the noise on the middle rays.
  double sum = 0;
  int counted = 0;
  for (int k = n_angles / kSideRayDivisor; k < n_angles - n_angles / kSideRayDivisor; ++k) {
    if (found(k)) {
      sum += strength[k][path[k]];
      ++counted;
    }
  }
  // The noise of a difference of two means of w pixels.
  const double step_noise = pixel_noise * std::sqrt(2.0 / w);
  if (!(counted > n_angles / kMinRayDivisor && sum / counted > o.min_back_snr * step_noise)) return out;
  std::vector<cv::Point> polygon, within;
  // Out to the back where a ray found it, to the body's edge (and beyond:
  // the body bounds it) where the ray reached the edges' clearance first;
  // then widened by the step's blur all round.
  const int margin =
      static_cast<int>(std::ceil(std::max(o.region_margin_mm * p.s, o.region_margin_blurs * blur.max_px)));
  const double beyond_edges = n_radii + w + body.cols + body.rows;
  for (int k = 0; k < n_angles; ++k) {
    const double a = ray_angle(k);
    const double radius = std::min(path[k], reach_of[k]);
    const double allowed = found(k) ? path[k] : beyond_edges;
    polygon.push_back(cv::Point(static_cast<int>(std::lround(cx + radius * std::cos(a))),
                                static_cast<int>(std::lround(cy + radius * std::sin(a)))));
    within.push_back(cv::Point(static_cast<int>(std::lround(cx + allowed * std::cos(a))),
                               static_cast<int>(std::lround(cy + allowed * std::sin(a)))));
  }
  // Each polygon filled, with every row from the widest on behind it.
  const auto filled = [&](const std::vector<cv::Point>& outline) {
    cv::Mat mask = cv::Mat::zeros(body.size(), CV_8U);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{outline}, cv::Scalar(255));
    mask.rowRange(r_wide, mask.rows).setTo(255);
    return mask;
  };
  out.back = filled(polygon);
  out.within = filled(within);
  cv::dilate(out.within, out.within,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * margin + 1, 2 * margin + 1)));
  for (const cv::Point& q : polygon) {
    const double v = p.V(q.y) - dwell.v_mm;
    if (!std::isfinite(out.v_tip_mm) || v < out.v_tip_mm) out.v_tip_mm = v;
  }
  return out;
}

void JoinBack(const BackRays& rays, const StrokeBody& body, FootprintRegion* region) {
  region->v_tip_rays = rays.v_tip_mm;
  if (rays.back.empty()) return;
  region->region = (rays.back | region->region) & body.body;
}

bool CutAtBack(const BackRays& rays, const StrokeBody& body, const Patch& p, const std::string& refused_why,
               FootprintRegion* region, FlagCollector* flags) {
  region->v_tip_rays = rays.v_tip_mm;
  if (rays.back.empty()) return false;
  const cv::Mat removed = region->region & ~rays.within & body.body;
  if (cv::countNonZero(removed) == 0) return false;
  region->region = ((region->region & rays.within) | rays.back) & body.body;
  // How far the region ran on beyond what is kept: the cut part's furthest
  // pixel from the kept region.
  cv::Mat from_kept;
  cv::distanceTransform(~region->region, from_kept, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  double farthest_px = 0;
  cv::minMaxLoc(from_kept, nullptr, &farthest_px, nullptr, nullptr, removed);
  flags->Raise(kFlagIrregularOutline, "refused with the whole dark region (" + refused_why + "); the region ran on " +
                                          Figure(farthest_px / p.s) + " mm beyond the back the rays found, cut there");
  return true;
}

}  // namespace brushlab::extraction
