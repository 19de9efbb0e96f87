#include "calibration/extraction/back_rays.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <opencv2/imgproc.hpp>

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

}  // namespace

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
    const std::vector<double>& previous = score[k - 1];
    for (int j = 0; j < n_radii; ++j) {
      // The best predecessor within max_jump; of equal ones, the lowest i.
      double best = score[k][j];
      int best_i = from[k][j];
      for (int i = std::max(0, j - max_jump); i <= std::min(n_radii - 1, j + max_jump); ++i) {
        if (previous[i] <= kReached) continue;
        const double v = previous[i] - penalty[static_cast<std::size_t>(i - j + max_jump)];
        if (v > best) {
          best = v;
          best_i = i;
        }
      }
      score[k][j] = best + strength[k][j];
      from[k][j] = best_i;
    }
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
