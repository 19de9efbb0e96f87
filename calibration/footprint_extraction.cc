#include "calibration/footprint_extraction.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <thread>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/patch.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

using namespace extraction;  // NOLINT: the stages' types and helpers

// Sub-pixel left/right paper edges of the ink run through column `c_hint`
// on row `row`; false if none.
bool RowEdges(const Patch& p, int row, int c_hint, double paper, double* left, double* right) {
  const float* r = p.r.ptr<float>(row);
  const int n = p.r.cols;
  // The run's inside level: the darkest near the hint.
  if (c_hint < 1 || c_hint >= n - 1) return false;
  int a = c_hint, b = c_hint;
  double inside = r[c_hint];
  const double ink_level = 0.5 * (paper + inside);
  if (!(inside < 0.75 * paper)) return false;
  while (a > 0 && r[a - 1] < ink_level) --a;
  while (b < n - 1 && r[b + 1] < ink_level) ++b;
  if (a == 0 || b == n - 1) return false;
  // Inside level near each edge (0.35 mm in), outside level (0.35 mm out).
  const int k = std::max(2, static_cast<int>(0.35 * p.s));
  const double in_l = r[std::min(a + k, b)], out_l = r[std::max(0, a - k)];
  const double in_r = r[std::max(b - k, a)], out_r = r[std::min(n - 1, b + k)];
  const double lev_l = 0.5 * (in_l + out_l), lev_r = 0.5 * (in_r + out_r);
  int i = a;
  while (i > 0 && r[i - 1] < lev_l) --i;
  while (i < b && r[i] >= lev_l) ++i;
  if (i == 0) return false;
  *left = (i - 1) + Cross(r[i - 1], r[i], lev_l);
  int j = b;
  while (j < n - 1 && r[j + 1] < lev_r) ++j;
  while (j > a && r[j] >= lev_r) --j;
  if (j == n - 1) return false;
  *right = j + Cross(r[j], r[j + 1], lev_r);
  return true;
}

FootprintExtraction ExtractOne(const cv::Mat& image, const SheetHomography& h,
                               const PlannedStroke& stroke, double ref_offset, double ref_length,
                               const ExtractionOptions& o) {
  FootprintExtraction e;
  e.stroke = stroke.stroke;
  for (Point2& p : e.vertices) p = {kNaN, kNaN};
  e.quality = kNaN;
  e.dwell_x_mm = stroke.x_mm;
  e.dwell_y_mm = stroke.y_mm;
  e.reference_end_offset_across_mm = kNaN;
  FlagCollector flags;
  const auto flag = [&](std::uint32_t bit, const std::string& why) { flags.Raise(bit, why); };
  const auto figure = [](double x) { return Figure(x); };
  const auto missing = [&](std::uint32_t more, const std::string& why) {
    flags.Missing(more, why);
    return flags.Close(e);
  };
  Patch p = SamplePatch(image, h, stroke, ref_offset, ref_length, o, &flags);
  if (flags.missing()) return flags.Close(e);
  const double sigma_px = p.smoothing_px;

  // Ink: Otsu over the patch.
  THROW_CHECK(p.smooth.isContinuous());  // GaussianBlur allocates it whole
  const float* smooth = p.smooth.ptr<float>();
  std::vector<float> all(smooth, smooth + p.smooth.total());
  const double ink_t = std::min(0.8, OtsuThreshold(all, 0.0, 1.3));
  cv::Mat ink = p.smooth < ink_t;
  cv::Mat labels;
  const int n = cv::connectedComponents(ink, labels, 8, CV_32S);
  // The stroke: the component with most pixels in the corridor |u| < 2 mm
  // along the stroke's first part (behind any footprint).
  std::vector<int> votes(static_cast<std::size_t>(n), 0);
  const int c_lo = static_cast<int>(p.Col(-2.0)), c_hi = static_cast<int>(p.Col(2.0));
  const int r_lo = static_cast<int>(p.Row(-stroke.length_mm + 3)), r_hi = static_cast<int>(p.Row(-stroke.length_mm * 0.4));
  for (int r = std::max(0, r_lo); r < std::min(p.r.rows, r_hi); ++r) {
    for (int c = std::max(0, c_lo); c < std::min(p.r.cols, c_hi); ++c) {
      const int l = labels.at<int>(r, c);
      if (l > 0) ++votes[static_cast<std::size_t>(l)];
    }
  }
  const int body_label = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
  if (body_label == 0 || votes[static_cast<std::size_t>(body_label)] < 20) return missing(0, "no ink on the planned stroke");
  cv::Mat body = labels == body_label;
  // Another stroke's ink can touch the footprint's front (a long footprint
  // reaching the next row's stroke). Walking forwards along the path from
  // the stroke's middle, the front narrows to its end within a fraction of
  // its width once under half of it; ink running on for more than that
  // width is another's: cut where the narrowing stops (the neck).
  {
    const int r0 = std::max(0, static_cast<int>(p.Row(-0.5 * stroke.length_mm)));
    std::vector<int> widths;  // body pixels per row, from r0
    int widest = 0, half = -1;
    for (int r = r0; r < body.rows; ++r) {
      const int w = cv::countNonZero(body.row(r));
      if (w == 0) break;  // the body ends on its own
      widths.push_back(w);
      const int i = r - r0;
      if (half < 0) {
        widest = std::max(widest, w);
        if (w < 0.5 * widest) half = i;
        continue;
      }
      if (i - half <= widest) continue;
      const int floor_width = *std::min_element(widths.begin() + half, widths.end());
      int neck = half;
      while (widths[static_cast<std::size_t>(neck)] > floor_width + std::max(2.0, 0.25 * floor_width)) ++neck;
      body.rowRange(r0 + neck + 1, body.rows).setTo(0);
      flag(kFlagTouchesOtherInk, "other ink runs on from the footprint's front (cut at a neck " +
                                     figure(widths[static_cast<std::size_t>(neck)] / p.s) + " mm wide)");
      break;
    }
  }
  // Distance of each body pixel from the body's edge, px.
  cv::Mat body_distance;
  cv::distanceTransform(body, body_distance, cv::DIST_L2, 3);
  {
    const cv::Rect box = cv::boundingRect(body);
    const int x = box.x;
    const int w = box.width;
    // Ink running out of the patch sideways joins a neighbour's stroke or
    // reference line (the ends of the patch reach the next row's strokes).
    if (x <= 1 || x + w >= p.r.cols - 1) {
      flag(kFlagTouchesOtherInk, "the stroke's ink runs out of its patch sideways");
    }
  }

  // u of the tool path: the body's centre line over its full-pressure part,
  // rows from 40 % of the stroke to 2 mm behind the dwell point.
  std::vector<double> centres, widths;
  std::vector<std::tuple<int, double, double>> side_edges;  // row, left, right (px)
  const int c0 = static_cast<int>(std::lround(p.Col(0.0)));
  for (int r = static_cast<int>(p.Row(-0.6 * stroke.length_mm)); r < static_cast<int>(p.Row(-2.0)); r += 2) {
    if (r < 0 || r >= p.r.rows) continue;
    // Hint: the darkest pixel within 3 mm of the planned centre.
    int best = -1;
    float darkest = 10;
    for (int c = std::max(1, c0 - static_cast<int>(3 * p.s)); c < std::min(p.r.cols - 1, c0 + static_cast<int>(3 * p.s)); ++c) {
      if (body.at<std::uint8_t>(r, c) && p.smooth.at<float>(r, c) < darkest) {
        darkest = p.smooth.at<float>(r, c);
        best = c;
      }
    }
    if (best < 0) continue;
    double left, right;
    if (RowEdges(p, r, best, 1.0, &left, &right)) {
      centres.push_back(0.5 * (left + right));
      widths.push_back(right - left);
      side_edges.push_back({r, left, right});
    }
  }
  if (centres.size() < 10) return missing(0, "the stroke body's sides not found");
  // Keep the rows of full width (the ramp narrows the start).
  const double full_width = Median(widths);
  const auto at_full_width = [&](double width) { return std::abs(width - full_width) < 0.05 * full_width + 2; };
  std::vector<double> full_centres;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (at_full_width(widths[i])) full_centres.push_back(centres[i]);
  }
  const double u_path = p.U(Median(full_centres));
  // Across, the footprint frame's origin is the tool path: the body's
  // centre line follows the path the robot actually took (its deviations
  // across, a sheet placed off its frame), or on request the planned path
  // (a perfectly placed robot: an asymmetric brush keeps its offset from
  // the tool point, which the centre line takes out).
  const double u_origin = o.across_from_plan ? 0.0 : u_path;
  // The body's straight sides over its full-pressure part, col = at0 +
  // slope * row (patch px), extended to the footprint.
  struct SideLine {
    double at0 = 0, slope = 0;
  };
  SideLine left_side, right_side;
  {
    cv::Matx22d a = cv::Matx22d::zeros();
    cv::Vec2d bl(0, 0), br(0, 0);
    for (const auto& [row, left, right] : side_edges) {
      if (!at_full_width(right - left)) continue;
      const cv::Vec2d f(1.0, row);
      a += f * f.t();
      bl += f * left;
      br += f * right;
    }
    cv::Vec2d cl, cr;
    if (cv::solve(a, bl, cl, cv::DECOMP_CHOLESKY) && cv::solve(a, br, cr, cv::DECOMP_CHOLESKY)) {
      left_side = {cl[0], cl[1]};
      right_side = {cr[0], cr[1]};
    } else {
      return missing(kFlagIrregularOutline, "the stroke body's sides are not straight lines");
    }
  }

  // Reference line: per column of its middle part, the ink run near v = 0
  // outside the body; its centre from the two sub-pixel crossings.
  double v_ref = kNaN;
  {
    std::vector<double> vs;
    const double half_cross = 4.0;
    for (double u = ref_offset + 0.25 * ref_length; u <= ref_offset + 0.75 * ref_length; u += 1.0 / p.s) {
      const int c = static_cast<int>(std::lround(p.Col(u)));
      if (c < 0 || c >= p.r.cols) continue;
      const int ra = std::max(1, static_cast<int>(p.Row(-half_cross)));
      const int rb = std::min(p.r.rows - 2, static_cast<int>(p.Row(half_cross)));
      int best = -1;
      float darkest = 10;
      for (int r = ra; r <= rb; ++r) {
        if (!body.at<std::uint8_t>(r, c) && ink.at<std::uint8_t>(r, c) && p.smooth.at<float>(r, c) < darkest) {
          darkest = p.smooth.at<float>(r, c);
          best = r;
        }
      }
      if (best < 0) continue;
      // Column profile of r.
      const double level_in = p.r.at<float>(best, c);
      const int k = std::max(2, static_cast<int>(0.6 * p.s));
      int a = best, b = best;
      const double lev0 = 0.5 * (1.0 + level_in);
      while (a > ra && p.r.at<float>(a - 1, c) < lev0) --a;
      while (b < rb && p.r.at<float>(b + 1, c) < lev0) ++b;
      if (a <= ra || b >= rb || (b - a) > 3.0 * p.s) continue;
      const double out_a = p.r.at<float>(std::max(0, a - k), c);
      const double out_b = p.r.at<float>(std::min(p.r.rows - 1, b + k), c);
      const double la = 0.5 * (level_in + out_a), lb = 0.5 * (level_in + out_b);
      int i = a;
      while (i > 0 && p.r.at<float>(i - 1, c) < la) --i;
      while (i < best && p.r.at<float>(i, c) >= la) ++i;
      int j = b;
      while (j < p.r.rows - 1 && p.r.at<float>(j + 1, c) < lb) ++j;
      while (j > best && p.r.at<float>(j, c) >= lb) --j;
      if (i <= 0 || j >= p.r.rows - 1) continue;
      const double lo = (i - 1) + Cross(p.r.at<float>(i - 1, c), p.r.at<float>(i, c), la);
      const double hi = j + Cross(p.r.at<float>(j, c), p.r.at<float>(j + 1, c), lb);
      vs.push_back(0.5 * (lo + hi));
    }
    const double expected = 0.5 * ref_length * p.s;
    if (vs.size() >= 0.5 * expected) {
      v_ref = p.V(Median(vs));
      // Near end: along the line's centre row, where it first reaches half
      // its darkness, searched from the stroke side.
      const double row = p.Row(v_ref);
      const double level_in = Bilinear(p.r, p.Col(ref_offset + 0.5 * ref_length), row);
      double u_end = kNaN;
      for (double u = ref_offset + 0.5 * ref_length; u > ref_offset - 2.0; u -= 1.0 / p.s) {
        const float a = Bilinear(p.r, p.Col(u), row);
        const float b = Bilinear(p.r, p.Col(u - 1.0 / p.s), row);
        const double lev = 0.5 * (level_in + 1.0);
        if (a < lev && b >= lev) {
          u_end = u - Cross(a, b, lev) / p.s;
          break;
        }
      }
      if (std::isfinite(u_end)) e.reference_end_offset_across_mm = u_end - ref_offset;
    }
  }
  if (!std::isfinite(v_ref)) {
    flag(kFlagReferenceNotFound, "no reference line beside the stroke: the dwell position along it is the plan's");
    v_ref = 0.0;
  }
  e.offset_across_mm = u_origin;
  e.body_centre_offset_mm = u_path;
  e.offset_along_mm = v_ref;
  if (std::isfinite(e.reference_end_offset_across_mm) &&
      std::abs(e.reference_end_offset_across_mm - u_path) > o.reference_tolerance_mm) {
    flag(kFlagReferenceDisagrees, "reference line end " + figure(e.reference_end_offset_across_mm) +
                                      " mm across vs body centre " + figure(u_path) + " mm");
  }
  // Across, the frame's origin is the body's centre line: a line well off
  // the planned path is an asymmetric brush (its offset then missing from
  // the footprint) or a misplaced stroke; the footprint is not to be
  // trusted across by that much.
  if (!o.across_from_plan && std::abs(u_path) > o.max_across_offset_mm) {
    flag(kFlagFarFromPlan, "the body's centre line is " + figure(u_path) +
                               " mm across from the planned path (an asymmetric brush or a misplaced stroke)");
  }
  if (std::hypot(u_path, v_ref) > o.max_plan_offset_mm) {
    flag(kFlagFarFromPlan, "dwell " + figure(std::hypot(u_path, v_ref)) + " mm from the plan");
  }
  {
    const double phi = stroke.direction_deg * kPi / 180.0;
    e.dwell_x_mm = stroke.x_mm + u_origin * std::sin(phi) + v_ref * std::cos(phi);
    e.dwell_y_mm = stroke.y_mm - u_origin * std::cos(phi) + v_ref * std::sin(phi);
  }

  // Blur here: Gaussian-blurred steps fitted to the body's paper edges
  // (patch px; the sweep's sides are clean single steps).
  double blur_px = kNaN;
  {
    std::vector<double> sigmas;
    const int half = std::max(6, static_cast<int>(std::lround(0.6 * p.s)));
    const std::size_t stride = std::max<std::size_t>(1, side_edges.size() / 24);
    for (std::size_t i = 0; i < side_edges.size(); i += stride) {
      const auto& [row, left, right] = side_edges[i];
      const float* r = p.r.ptr<float>(row);
      for (const double edge : {left, right}) {
        const int c0e = static_cast<int>(std::lround(edge));
        if (c0e - half < 0 || c0e + half >= p.r.cols) continue;
        std::vector<double> y;
        for (int c = c0e - half; c <= c0e + half; ++c) y.push_back(r[c]);
        // Outward positive on both sides.
        if (edge == left) std::reverse(y.begin(), y.end());
        const double x0 = -half;
        const double start = edge == left ? c0e - edge : edge - c0e;
        const StepFit f = FitBlurredStep(y, x0, 1.0, start, 1.5);
        if (f.ok && f.sigma < 0.5 * p.s && f.hi > f.lo) sigmas.push_back(f.sigma);
      }
    }
    // As the photo's own blur, px of the photo.
    if (sigmas.size() >= 4) blur_px = Median(sigmas) / p.BlurScale(1.0, 0.0);
  }
  if (!std::isfinite(blur_px)) return missing(kFlagIrregularOutline, "the blur could not be measured on the body's edges");
  // In patch px along v (rows), along u (columns), the larger.
  const double blur_v = blur_px * p.BlurScale(0.0, 1.0);
  const double blur_u = blur_px * p.BlurScale(1.0, 0.0);
  const double blur_max = std::max(blur_u, blur_v);

  // Footprint and body levels from the stroke's centre line: a band along
  // v reads the body's level behind the footprint's tip and the darker
  // footprint's from the tip to the front, split at the tip found below
  // (a step along the stroke, whatever the footprint's share of it: Otsu
  // over the whole stroke fails when the footprint is small).
  cv::Mat interior;
  const int erode = std::max(1, static_cast<int>(0.3 * p.s));
  cv::erode(body, interior, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * erode + 1, 2 * erode + 1)));
  const int cu = static_cast<int>(std::lround(p.Col(u_path)));
  const int band = std::max(1, static_cast<int>(std::lround(std::min(1.0, 0.15 * full_width / p.s) * p.s)));
  // The body's run along the centre line, from the frontmost row whose
  // sides were found.
  int r_start = -1;
  for (const auto& [row, left, right] : side_edges) {
    if (cu >= 0 && cu < p.r.cols && body.at<std::uint8_t>(row, cu)) r_start = std::max(r_start, row);
  }
  if (r_start < 0) return missing(0, "the body's centre line not found");
  int r_front = r_start;
  while (r_front + 1 < p.r.rows && body.at<std::uint8_t>(r_front + 1, cu)) ++r_front;
  int r_back = r_start;
  while (r_back > 0 && body.at<std::uint8_t>(r_back - 1, cu)) --r_back;
  const int edge_rows = static_cast<int>(std::ceil(0.2 * p.s + 3 * blur_v));
  std::vector<double> along;  // band mean per row, from the back
  std::vector<int> along_rows;
  for (int r = r_back + edge_rows; r <= r_front - edge_rows; ++r) {
    double sum = 0;
    int count = 0;
    for (int c = std::max(0, cu - band); c <= std::min(p.r.cols - 1, cu + band); ++c) {
      if (interior.at<std::uint8_t>(r, c)) {
        sum += p.smooth.at<float>(r, c);
        ++count;
      }
    }
    if (count == 0) continue;
    along.push_back(sum / count);
    along_rows.push_back(r);
  }
  if (along.size() < 8) return missing(0, "the body's centre line too short");
  // The footprint's level just behind the front end, the body's from the
  // lighter part of the run; then the tip: walking back from the front,
  // where the run first stays above half-way for 0.3 mm. Levels again from
  // each side of that tip.
  // The smoothed reflectance's gradient along v (rows): for the tip here,
  // for the footprint's edges below.
  const cv::Mat& gy = p.gy;
  std::size_t split = 0;
  {
    const std::size_t n_all = along.size();
    const std::size_t front_rows = std::max<std::size_t>(2, static_cast<std::size_t>(0.5 * p.s));
    std::vector<double> front(along.end() - static_cast<std::ptrdiff_t>(std::min(n_all, front_rows)), along.end());
    double d_level = Median(front);
    std::vector<double> sorted = along;
    std::sort(sorted.begin(), sorted.end());
    double b_level = sorted[sorted.size() * 3 / 4];
    // The tip is a blurred step darker ahead, sharp unlike the ink's slow
    // unevenness: walking back from the front, the first row where the
    // darkening gradient along v reaches half that of such a step.
    // The darkening gradient per row; the tip is the first peak walking
    // back from the front at least half as strong as the strongest, which
    // must stand out of the gradient's own noise.
    // Only well inside the body: its paper edges are strong steps too.
    const double clear = std::max(0.3 * p.s, 3.0 * std::hypot(blur_max, sigma_px) + 1.0);
    // On a narrow band: on a wide one the wedge's sides, which cross it
    // ahead of the apex, would be taken for the tip.
    const int narrow = std::max(1, static_cast<int>(std::lround(0.1 * p.s)));
    std::vector<double> g(n_all, 0.0);
    for (std::size_t k = 0; k < n_all; ++k) {
      const int r = along_rows[k];
      for (int c = std::max(0, cu - narrow); c <= std::min(p.r.cols - 1, cu + narrow); ++c) {
        if (body_distance.at<float>(r, c) > clear) g[k] = std::max(g[k], -static_cast<double>(gy.at<float>(r, c)));
      }
    }
    const double g_max = *std::max_element(g.begin(), g.end());
    std::vector<double> g_abs;
    for (std::size_t k = 0; k < n_all; ++k) g_abs.push_back(std::abs(g[k]));
    const double g_noise = 1.4826 * Median(g_abs);
    if (b_level > d_level && g_max > 4.0 * g_noise) {
      for (std::size_t k = n_all - 1; k-- > 1;) {
        if (g[k] >= 0.5 * g_max && g[k] >= g[k - 1] && g[k] >= g[k + 1]) {
          split = k;
          break;
        }
      }
      if (split > 0 && split < n_all) {
        std::vector<double> behind(along.begin(), along.begin() + static_cast<std::ptrdiff_t>(split));
        std::vector<double> ahead(along.begin() + static_cast<std::ptrdiff_t>(split), along.end());
        b_level = Median(behind);
        d_level = Median(ahead);
      } else {
        split = 0;
      }
    }
  }
  // Levels: medians of the pixels on each side of the tip, away from it.
  std::vector<double> body_values, dwell_values;
  const auto take_levels = [&](int r_split) {
    body_values.clear();
    dwell_values.clear();
    for (int r = r_back + edge_rows; r <= r_front - edge_rows; ++r) {
      const bool is_body = r < r_split - edge_rows;
      const bool is_dwell = r > r_split + edge_rows;
      if (!is_body && !is_dwell) continue;
      for (int c = std::max(0, cu - band); c <= std::min(p.r.cols - 1, cu + band); ++c) {
        if (interior.at<std::uint8_t>(r, c)) (is_body ? body_values : dwell_values).push_back(p.smooth.at<float>(r, c));
      }
    }
    return body_values.size() >= 20 && dwell_values.size() >= 4;
  };
  int r_tip = along_rows[split];
  if (!take_levels(r_tip)) {
    // No sharp step stands out of the gradient's noise (a blurred, noisy
    // photo; a footprint darkening gradually from its tip): the one
    // breakpoint of two levels that fits the run best, darker ahead. The
    // tip itself comes from the outline; this only sets the levels.
    const std::size_t n_all = along.size();
    const std::size_t min_rows = std::max<std::size_t>(4, static_cast<std::size_t>(0.5 * p.s));
    std::vector<double> sum(n_all + 1, 0.0), sum2(n_all + 1, 0.0);
    for (std::size_t k = 0; k < n_all; ++k) {
      sum[k + 1] = sum[k] + along[k];
      sum2[k + 1] = sum2[k] + along[k] * along[k];
    }
    const auto sse = [&](std::size_t a, std::size_t b) {  // of [a, b) about its mean
      const double n = static_cast<double>(b - a), m = (sum[b] - sum[a]) / n;
      return (sum2[b] - sum2[a]) - n * m * m;
    };
    std::size_t best_k = 0;
    double best_sse = 0;
    for (std::size_t k = min_rows; k + min_rows <= n_all; ++k) {
      const double mean_behind = sum[k] / k, mean_ahead = (sum[n_all] - sum[k]) / (n_all - k);
      if (!(mean_behind > mean_ahead)) continue;
      const double e = sse(0, k) + sse(k, n_all);
      if (best_k == 0 || e < best_sse) {
        best_k = k;
        best_sse = e;
      }
    }
    if (best_k == 0 || !take_levels(along_rows[best_k])) {
      return missing(kFlagLowContrast, "no darker footprint on the centre line");
    }
    r_tip = along_rows[best_k];
  }
  const double body_level = Median(body_values);
  const double dwell_level = Median(dwell_values);
  std::vector<double> deviation;
  for (double x : body_values) deviation.push_back(std::abs(x - body_level));
  const double noise = std::max(1e-4, 1.4826 * Median(deviation));
  // The pixel noise (what the edges' positions suffer from), apart from the
  // ink's slow unevenness: the body's pixels less their smoothed values.
  double pixel_noise = noise;
  {
    std::vector<double> fine;
    for (int r = r_back + edge_rows; r < r_tip - edge_rows; r += 2) {
      for (int c = std::max(0, cu - band); c <= std::min(p.r.cols - 1, cu + band); ++c) {
        if (interior.at<std::uint8_t>(r, c)) fine.push_back(std::abs(p.r.at<float>(r, c) - p.smooth.at<float>(r, c)));
      }
    }
    if (fine.size() >= 20) pixel_noise = std::max(1e-4, 1.4826 * Median(fine));
  }
  e.contrast_snr = (body_level - dwell_level) / pixel_noise;
  // Standard error of one edge point on the footprint/body step: for a
  // blurred step of height A in noise s sampled each pixel,
  // s / A sqrt(2 sqrt(pi) sigma) px.
  const double edge_se_mm = std::sqrt(3.5449077 * blur_max) / std::max(1e-6, e.contrast_snr) / p.s;
  if (edge_se_mm > o.max_edge_se_mm) {
    flag(kFlagLowContrast, "edge standard error " + figure(edge_se_mm) + " mm (contrast/noise " +
                               figure(e.contrast_snr) + ")");
  }
  if (!(body_level > dwell_level)) return missing(kFlagLowContrast, "the footprint is not darker than the body");

  // The footprint: the dark region (below half-way between the levels)
  // that holds the centre line's dark run, not reaching far behind its tip.
  // The ink's slow unevenness can be as deep as the footprint's darkening,
  // but it is smooth; the footprint's edge is a blurred step. So the region
  // is bounded by edges as strong as half that step's, not by a level alone.
  const cv::Mat& gx = p.gx;
  cv::Mat edge;
  {
    const double sigma_total = std::hypot(blur_v, sigma_px);
    const double step_gradient = 8.0 * (body_level - dwell_level) / (sigma_total * 2.5066282746);
    cv::Mat magnitude;
    cv::magnitude(gx, gy, magnitude);
    edge = magnitude > 0.5 * step_gradient;
    cv::dilate(edge, edge, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  }
  const double t_lenient = body_level - 0.2 * (body_level - dwell_level);
  cv::Mat dark = (p.smooth < t_lenient) & body & ~edge;
  cv::morphologyEx(dark, dark, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  // A loose guard behind the tip: the edges bound the region.
  const int behind = static_cast<int>(std::ceil(2.0 * p.s + 0.3 * (r_front - r_tip)));
  cv::Mat behind_tip = dark.clone();
  behind_tip.rowRange(std::max(0, r_tip - behind), behind_tip.rows).setTo(0);
  dark.rowRange(0, std::max(0, r_tip - behind)).setTo(0);
  const Components dark_components = LabelComponents(dark);
  const cv::Mat& dl = dark_components.labels;
  const int dn = dark_components.count();
  int best = 0;
  {
    // The label under the centre line's dark run, nearest its middle.
    const int r_mid = (r_tip + r_front) / 2;
    int best_distance = std::numeric_limits<int>::max();
    for (int r = r_tip; r <= r_front; ++r) {
      for (int c = std::max(0, cu - band); c <= std::min(p.r.cols - 1, cu + band); ++c) {
        const int l = dl.at<int>(r, c);
        const int distance = std::abs(r - r_mid) + std::abs(c - cu);
        if (l > 0 && distance < best_distance) {
          best_distance = distance;
          best = l;
        }
      }
    }
  }
  if (best == 0) return missing(0, "no dark region at the stroke's end");
  const int best_area = dark_components.area[static_cast<std::size_t>(best)];
  if (best_area < 0.25 * p.s * p.s) return missing(0, "the dark region at the stroke's end is too small");
  // Dark regions on the stroke besides the footprint (drawn twice?); judged
  // against the footprint's final outline at the end.
  struct OtherFootprint {
    cv::Mat mask;
    std::string why;
  };
  std::vector<OtherFootprint> other_footprints;
  {
    // Another dark region as large elsewhere on the stroke, and bounded by
    // sharp edges as a footprint is (not a smooth patch of uneven ink):
    // drawn twice?
    const cv::Mat ring_kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5));
    const cv::Mat well_inside = body_distance > std::max(0.3 * p.s, 3.0 * std::hypot(blur_max, sigma_px) + 1.0);
    const auto footprint_like = [&](const Components& components, int label) {
      const cv::Mat& labels = components.labels;
      const int area = components.area[static_cast<std::size_t>(label)];
      if (!(area > 0.25 * best_area && area > 2 * p.s * p.s)) return false;
      const cv::Mat component = labels == label;
      // Solid and convex as a footprint is, not a mottled patch of ink
      // (holes and ragged sides): its area most of its convex hull's.
      {
        std::vector<cv::Point> points, hull;
        cv::findNonZero(component, points);
        cv::convexHull(points, hull);
        const double solidity = area / std::max(1.0, cv::contourArea(hull));
        if (solidity < 0.8) return false;
      }
      // As dark as a footprint, not a patch of uneven ink just below the
      // lenient level.
      if (!(cv::mean(p.smooth, component)[0] < body_level - 0.5 * (body_level - dwell_level))) return false;
      cv::Mat ring;
      cv::dilate(component, ring, ring_kernel);
      // Only inside the body: its paper edges bound everything on it.
      ring &= ~component & well_inside;
      const int ring_pixels = cv::countNonZero(ring);
      if (!(ring_pixels > 0 && cv::countNonZero(ring & edge) > 0.5 * ring_pixels)) return false;
      // And a step as deep as the footprint's down from the body around
      // it (0.2-0.5 mm out), not a slope of uneven ink.
      const int near_px = std::max(2, static_cast<int>(std::lround(0.2 * p.s)));
      const int far_px = std::max(near_px + 2, static_cast<int>(std::lround(0.5 * p.s)));
      cv::Mat near_zone, far_zone;
      cv::dilate(component, near_zone,
                 cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * near_px + 1, 2 * near_px + 1)));
      cv::dilate(component, far_zone,
                 cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * far_px + 1, 2 * far_px + 1)));
      const cv::Mat around = far_zone & ~near_zone & well_inside;
      if (cv::countNonZero(around) < 10) return false;
      const double step_down = cv::mean(p.smooth, around)[0] - cv::mean(p.smooth, component)[0];
      return step_down > 0.6 * (body_level - dwell_level);
    };
    for (int l = 1; l < dn; ++l) {
      if (l != best && footprint_like(dark_components, l)) {
        other_footprints.push_back({dl == l, "another edge-bounded dark region of " +
                                                 figure(dark_components.area[static_cast<std::size_t>(l)] / (p.s * p.s)) +
                                                 " mm2 on the stroke"});
      }
    }
    const Components behind_components = LabelComponents(behind_tip);
    const cv::Mat& bl = behind_components.labels;
    for (int l = 1; l < behind_components.count(); ++l) {
      if (footprint_like(behind_components, l)) {
        other_footprints.push_back({bl == l, "an edge-bounded dark region of " +
                                                 figure(behind_components.area[static_cast<std::size_t>(l)] / (p.s * p.s)) +
                                                 " mm2 behind the tip"});
      }
    }
  }
  cv::Mat region = dl == best;
  // Back over the edge band the barrier took away.
  cv::dilate(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  region &= body;
  // The footprint ends the stroke: ahead of its widest part (where the
  // body, walking back from its front, first reaches its full width) it is
  // the body. Behind, its back is found along rays from the widest part's
  // centre, fanning backwards from one side to the other: on each ray the
  // step from dark to lighter body (not to the paper: that is the body's
  // side), chosen jointly over the rays by dynamic programming so that the
  // back is one smooth curve. Edges, not levels: where the footprint barely
  // stands out of the body the ink's slow unevenness is as deep as the
  // footprint's darkening, and the dark region above then stops short or
  // leaks.
  double v_tip_rays = kNaN;  // the back's furthest point along the rays, frame mm
  {
    const auto row_width = [&](int r) {
      int a = cu, b = cu;
      while (a > 0 && body.at<std::uint8_t>(r, a - 1)) --a;
      while (b + 1 < body.cols && body.at<std::uint8_t>(r, b + 1)) ++b;
      return b - a + 1;
    };
    int r_wide = -1;
    for (int r = r_front; r > r_back; --r) {
      if (body.at<std::uint8_t>(r, cu) && row_width(r) >= full_width - std::max(2.0, 0.03 * full_width)) {
        r_wide = r;
        break;
      }
    }
    const double cx = p.Col(u_path), cy = r_wide;
    const int w = std::max(3, static_cast<int>(std::lround(0.3 * p.s)));
    const int n_angles = 181;
    // Ray k's direction: from one side (pi) through straight back to the
    // other (2 pi).
    const auto ray_angle = [&](int k) { return kPi + kPi * k / (n_angles - 1); };
    const int n_radii = static_cast<int>(std::max(3.0 * full_width, 3.0 * p.s));
    const int r_min = std::max(2 * w, static_cast<int>(0.15 * full_width));
    const double paper_gate = 0.5 * (body_level + 1.0);
    std::vector<std::vector<float>> strength(n_angles, std::vector<float>(n_radii, 0.0f));
    std::vector<int> reach_of(n_angles, 0);
    if (r_wide > 0) {
      std::vector<float> ray(n_radii + w + 1);
      std::vector<char> in_body(n_radii + w + 1);
      for (int k = 0; k < n_angles; ++k) {
        const double a = ray_angle(k);
        const double dx = std::cos(a), dy = std::sin(a);
        int last = 0;
        for (int j = 0; j < n_radii + w + 1; ++j) {
          const double x = cx + j * dx, y = cy + j * dy;
          const int xi = static_cast<int>(std::lround(x)), yi = static_cast<int>(std::lround(y));
          // On the body and clear of its paper edges (their blur).
          in_body[j] = xi >= 0 && yi >= 0 && xi < body.cols && yi < body.rows &&
                       body_distance.at<float>(yi, xi) > 3.0 * blur_max + 1.0;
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
      const int max_jump = std::max(4, static_cast<int>(0.6 * p.s));
      const double lambda = 0.05 * pixel_noise;
      std::vector<std::vector<double>> score(n_angles, std::vector<double>(n_radii, -1e18));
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
            if (previous[i] <= -1e17) continue;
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
      // Accept only a back that stands out of the noise: on the middle
      // rays (the sides run close to the body's edges), its mean step at
      // least 4 noise levels.
      double sum = 0;
      int counted = 0;
      for (int k = n_angles / 5; k < n_angles - n_angles / 5; ++k) {
        if (path[k] >= r_min && path[k] + w <= reach_of[k]) {
          sum += strength[k][path[k]];
          ++counted;
        }
      }
      const double step_noise = pixel_noise * std::sqrt(2.0 / w);
      if (counted > n_angles / 4 && sum / counted > 4.0 * step_noise) {
        std::vector<cv::Point> polygon;
        for (int k = 0; k < n_angles; ++k) {
          const double a = ray_angle(k);
          const double radius = std::min(path[k], reach_of[k]);
          polygon.push_back(cv::Point(static_cast<int>(std::lround(cx + radius * std::cos(a))),
                                      static_cast<int>(std::lround(cy + radius * std::sin(a)))));
        }
        cv::Mat back = cv::Mat::zeros(body.size(), CV_8U);
        cv::fillPoly(back, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
        back.rowRange(r_wide, back.rows).setTo(255);
        // With the dark region, which reaches the sides where the rays stop
        // short of the body's edges.
        region = (back | region) & body;
        for (const cv::Point& q : polygon) {
          const double v = p.V(q.y) - v_ref;
          if (!std::isfinite(v_tip_rays) || v < v_tip_rays) v_tip_rays = v;
        }
      }
    }
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(region, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) return missing(0, "no footprint outline");
  const auto& contour = *std::max_element(contours.begin(), contours.end(),
                                          [](const auto& a, const auto& b) { return a.size() < b.size(); });
  // Where the edges are looked for: the region's convex hull (a footprint
  // is convex), every ~0.06 mm, each with the hull's outward normal. The
  // region's own boundary has notches where it stops short of a strong
  // edge (beside the widest part, where the footprint meets the paper);
  // there the brightness gradient inside the footprint points anywhere.
  struct Sample {
    double x, y, nx, ny;
  };
  std::vector<Sample> sampled;
  {
    std::vector<cv::Point> hull;
    cv::convexHull(contour, hull);
    const double spacing = std::max(1.0, 0.06 * p.s);
    std::vector<cv::Point2d> walk;
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const cv::Point2d a = hull[i], b = hull[(i + 1) % hull.size()];
      const double length = cv::norm(b - a);
      const double start = walk.empty() ? 0.0 : spacing - cv::norm(a - walk.back());
      for (double t = std::max(0.0, start); t < length; t += spacing) walk.push_back(a + (b - a) * (t / length));
    }
    cv::Point2d centre(0, 0);
    for (const cv::Point2d& q : walk) centre += q;
    centre *= 1.0 / std::max<std::size_t>(1, walk.size());
    // The normal from the hull's direction over ±0.15 mm, so that a corner
    // turns it over a few samples.
    const std::size_t n = walk.size();
    const std::size_t k = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(0.15 * p.s / spacing)));
    for (std::size_t i = 0; i < n && n > 2 * k; ++i) {
      const cv::Point2d d = walk[(i + k) % n] - walk[(i + n - k) % n];
      double nx = d.y, ny = -d.x;
      const double g = std::hypot(nx, ny);
      if (g < 1e-9) continue;
      if (nx * (walk[i].x - centre.x) + ny * (walk[i].y - centre.y) < 0) {
        nx = -nx;
        ny = -ny;
      }
      sampled.push_back({walk[i].x, walk[i].y, nx / g, ny / g});
    }
  }
  // Edges: along the normal of each boundary point (every ~0.06 mm), the
  // profile of the unsmoothed reflectance fitted by the footprint-edge model.
  const double step = 0.5;  // px along the normal
  const double reach_px = std::max(0.5 * p.s, 5.0 * blur_max);
  const int reach = static_cast<int>(std::ceil(reach_px / step));
  std::vector<Point2> outline;
  double width_sum = 0;
  int width_n = 0;
  // One boundary point's edge: its normal, the outer step (see below) and
  // the fit, with the body's level fitted or, where the band of body
  // beside the footprint is too narrow to show it, given.
  struct Located {
    bool ok = false;
    Point2 at;
    double nx = 0, ny = 0, blur = 0, outer = kNaN;
    EdgeFit fit;
  };
  const auto locate_along = [&](const Sample& q, double fixed_body) {
    Located l;
    const double nx = q.nx, ny = q.ny;
    l.nx = nx;
    l.ny = ny;
    const double blur_n = blur_px * p.BlurScale(nx, ny);
    l.blur = blur_n;
    const double x0 = -reach * step;
    // Ahead of its widest part the footprint meets the paper (the stroke
    // ends with it); behind, the body swept by the footprints before it
    // runs beside it, out to the body's straight sides: the outer step is
    // where this normal meets them (distance from q, px).
    double outer_q = kNaN;
    if (ny < 0) {
      for (const SideLine& line : {left_side, right_side}) {
        const double denom = nx - line.slope * ny;
        if (std::abs(denom) < 1e-9) continue;
        const double t = (line.at0 + line.slope * q.y - q.x) / denom;
        if (t > -reach_px && (!std::isfinite(outer_q) || t < outer_q)) outer_q = t;
      }
    }
    l.outer = outer_q;
    // The region's boundary can lie a few pixels off the edge (next to a
    // strong edge the region stops short): the profile is re-centred on
    // the edge found until it sits in its middle.
    std::vector<double> prof(static_cast<std::size_t>(2 * reach + 1));
    const double search = std::min(0.6 * reach_px, std::max(4.0, 3.0 * blur_n));
    double centre = 0.0;
    EdgeFit fit;
    for (int pass = 0; pass < 4; ++pass) {
      bool ok = true;
      for (int k = -reach; k <= reach; ++k) {
        const double t = centre + k * step;
        const float x = Bilinear(p.r, q.x + t * nx, q.y + t * ny);
        if (!std::isfinite(x)) {
          ok = false;
          break;
        }
        prof[static_cast<std::size_t>(k + reach)] = x;
      }
      if (!ok) return l;
      fit = FitEdgeProfile(prof, x0, step, blur_n, outer_q - centre, -search, search, fixed_body);
      if (!fit.ok) return l;
      fit.edge += centre;
      if (std::abs(fit.edge - centre) < 0.5 * search) break;
      centre = fit.edge;
    }
    // The dark region stops short of the footprint's strong edges (up to
    // ~0.75 mm at the front): the edge may lie up to 1 mm from it.
    if (std::abs(fit.edge) > 1.0 * p.s) return l;
    // The fit must explain the profile to the noise (a bad model: another
    // ink, a leak into the body), and the step be the footprint's.
    if (fit.rms > 3.0 * noise + 0.02) return l;
    if (!(fit.beyond - fit.inside > 0.5 * (body_level - dwell_level))) return l;
    // Ahead of the widest part the step is to the paper (reflectance ~1
    // after the lighting is divided out), not a fold of uneven ink inside.
    if (ny >= 0 && !(fit.beyond > body_level + 0.5 * (1.0 - body_level))) return l;
    // Behind it, a band of body wide enough to show its level is body, not
    // paper (a step taken at the body's own side).
    if (std::isfinite(outer_q) && fit.band > 3.0 * blur_n && !(fit.beyond < body_level + 0.5 * (1.0 - body_level))) {
      return l;
    }
    l.fit = fit;
    l.at = {p.U(q.x + fit.edge * nx) - u_origin, p.V(q.y + fit.edge * ny) - v_ref};
    l.ok = true;
    return l;
  };
  // The hull's normal can be off the edge's by several degrees (a long
  // straight stretch across a notch), enough to put the outer step where
  // there is none: once found, the edge is fitted again along the
  // brightness gradient there, which is its normal.
  const auto locate = [&](const Sample& q, double fixed_body) {
    const Located l = locate_along(q, fixed_body);
    if (!l.ok) return l;
    const double ex = q.x + l.fit.edge * q.nx, ey = q.y + l.fit.edge * q.ny;
    const double gxe = Bilinear(gx, ex, ey), gye = Bilinear(gy, ex, ey);
    const double g = std::hypot(gxe, gye);
    if (!(g > 1e-6)) return l;
    const Sample along_gradient{ex, ey, gxe / g, gye / g};
    const double turn = along_gradient.nx * q.nx + along_gradient.ny * q.ny;
    if (turn > std::cos(3.0 * kPi / 180) || turn < 0.5) return l;
    Located again = locate_along(along_gradient, fixed_body);
    if (!again.ok) return l;
    const double moved = std::hypot(ex + again.fit.edge * along_gradient.nx - q.x,
                                    ey + again.fit.edge * along_gradient.ny - q.y);
    return moved <= 1.0 * p.s ? again : l;
  };
  std::vector<Located> located;
  for (const Sample& q : sampled) located.push_back(locate(q, kNaN));
  // The body's level beside the footprint, per side, from the fits whose
  // band of body was wide enough to show it; then the narrow bands (near
  // the widest part, where footprint edge and body edge merge) again with
  // that level given: fitted there, two steps close together could stand
  // in for one.
  {
    std::vector<double> levels[2];
    for (const Located& l : located) {
      if (l.ok && l.fit.band > 3.0 * l.blur) levels[l.nx > 0].push_back(l.fit.beyond);
    }
    for (std::size_t i = 0; i < located.size(); ++i) {
      Located& l = located[i];
      if (!std::isfinite(l.outer) || (l.ok && l.fit.band > 3.0 * l.blur)) continue;
      const std::vector<double>& side = levels[l.nx > 0];
      if (side.size() < 3) continue;
      l = locate(sampled[i], Median(side));
    }
  }
  for (const Located& l : located) {
    if (!l.ok) continue;
    outline.push_back(l.at);
    width_sum += 2.563 * l.blur / p.s;
    ++width_n;
  }
  e.edge_width_mm = width_n ? width_sum / width_n : kNaN;
  if (outline.size() < 16) return missing(kFlagIrregularOutline, "edges found at too few outline points");
  // The tip's rounding (a blurred wedge, not a step: its profiles fail
  // the step fit) is the tip model's; the checks of the edges found leave
  // it out.
  const double tip_zone_mm = std::max(0.3, 4.0 * blur_max / p.s);
  const double tip_zone_v = Rearmost(outline)->v + tip_zone_mm;
  {
    std::size_t counted = 0, ok = 0;
    for (std::size_t i = 0; i < located.size(); ++i) {
      const double v = located[i].ok ? located[i].at.v : p.V(sampled[i].y) - v_ref;
      if (v < tip_zone_v) continue;
      ++counted;
      if (located[i].ok) ++ok;
    }
    e.edge_fraction = counted ? static_cast<double>(ok) / counted : 0.0;
  }
  if (e.edge_fraction < o.min_edge_fraction) {
    flag(kFlagIrregularOutline, "edges found on " + figure(100 * e.edge_fraction) + " % of the outline");
    flags.Doubt(e.edge_fraction < 0.5);
  }
  // Spikes along the outline (a profile whose fit took another edge): a
  // point far from both its neighbours, which are close to each other.
  {
    const std::size_t m0 = outline.size();
    const auto gap = [&](std::size_t i, std::size_t j) {
      return std::hypot(outline[i % m0].u - outline[j % m0].u, outline[i % m0].v - outline[j % m0].v);
    };
    std::vector<double> spacing;
    for (std::size_t i = 0; i < m0; ++i) spacing.push_back(gap(i, i + 1));
    const double typical = Median(spacing);
    std::vector<Point2> kept;
    for (std::size_t i = 0; i < m0; ++i) {
      const double before = gap(i + m0 - 1, i), after = gap(i, i + 1), across = gap(i + m0 - 1, i + 1);
      const bool spike = before > 3.0 * typical + 0.05 && after > 3.0 * typical + 0.05 &&
                         across < 0.5 * std::min(before, after);
      if (!spike) kept.push_back(outline[i]);
    }
    if (kept.size() >= 16) outline = std::move(kept);
  }
  // Points off the outline (fits that took another step, in a zigzag or a
  // notch): far from the midpoint of their second neighbours compared with
  // the outline's own roughness; removed a few times over, leaving gaps the
  // checks below weigh. The tip's corner is left to the tip model.
  {
    const double zone = Rearmost(outline)->v + tip_zone_mm;
    for (int pass = 0; pass < 3 && outline.size() >= 16; ++pass) {
      const std::size_t m0 = outline.size();
      const std::vector<double> deviation = SecondNeighbourDeviations(outline);
      const double limit = std::max(0.03, 4.0 * 1.4826 * Median(deviation));
      std::vector<Point2> kept;
      for (std::size_t i = 0; i < m0; ++i) {
        if (deviation[i] <= limit || outline[i].v < zone) kept.push_back(outline[i]);
      }
      if (kept.size() == m0 || kept.size() < 16) break;
      outline = std::move(kept);
    }
  }
  // Light smoothing along the outline (±1 point) against pixel noise.
  std::vector<Point2> smoothed(outline.size());
  const std::size_t m = outline.size();
  for (std::size_t i = 0; i < m; ++i) {
    const Point2& a = outline[(i + m - 1) % m];
    const Point2& b = outline[i];
    const Point2& c = outline[(i + 1) % m];
    smoothed[i] = {(a.u + 2 * b.u + c.u) / 4, (a.v + 2 * b.v + c.v) / 4};
  }
  // A ragged outline (edges taken from another step here and there, as
  // where the footprint barely stands out of the body): the distance of
  // each point from the midpoint of its second neighbours, robustly (1.48
  // median: a lone spike or the tip's corner does not count), against what
  // a smooth outline's curvature and the edges' own noise give.
  {
    e.outline_roughness_mm = 1.4826 * Median(SecondNeighbourDeviations(smoothed));
    if (e.outline_roughness_mm > o.max_outline_roughness_mm + edge_se_mm) {
      flag(kFlagIrregularOutline, "ragged outline (" + figure(e.outline_roughness_mm) + " mm)");
    }
  }
  // A gap in the outline (edges not found over a stretch): the
  // construction's crossings there fall on a chord.
  {
    // A gap matters by how far its chord may lie from the outline: on an
    // arc, g * (turn across it) / 8; the turn from the outline's direction
    // either side of the gap.
    const std::size_t m3 = smoothed.size();
    const auto direction = [&](std::size_t from, std::size_t to) {
      const Point2& a = smoothed[from % m3];
      const Point2& b = smoothed[to % m3];
      return std::atan2(b.v - a.v, b.u - a.u);
    };
    double widest = 0, worst_sag = 0;
    for (std::size_t i = 0; i < m3; ++i) {
      const Point2& a = smoothed[i];
      const Point2& b = smoothed[(i + 1) % m3];
      if (a.v < tip_zone_v && b.v < tip_zone_v) continue;
      const double g = std::hypot(a.u - b.u, a.v - b.v);
      if (g <= o.max_outline_gap_mm) continue;
      double turn = std::abs(direction(i + m3 - 3, i) - direction(i + 1, i + 4));
      if (turn > kPi) turn = 2 * kPi - turn;
      widest = std::max(widest, g);
      worst_sag = std::max(worst_sag, g * turn / 8.0);
    }
    if (widest > 4.0 * o.max_outline_gap_mm || worst_sag > o.max_gap_sag_mm) {
      flag(kFlagIrregularOutline, "no edge over " + figure(widest) + " mm of the outline (chord up to " +
                                      figure(worst_sag) + " mm off)");
      flags.Doubt(worst_sag > 0.2);
    }
  }
  // A footprint is convex; two overlapping ones (a stroke drawn twice,
  // stopping short the second time) make one dark region with a notch
  // where their outlines cross: the outline's deepest point inside its
  // convex hull.
  {
    std::vector<cv::Point2f> points;
    for (const Point2& q : smoothed) points.emplace_back(static_cast<float>(q.u), static_cast<float>(q.v));
    std::vector<cv::Point2f> hull;
    cv::convexHull(points, hull);
    double concave = 0;
    for (const cv::Point2f& q : points) concave = std::max(concave, std::abs(cv::pointPolygonTest(hull, q, true)));
    if (concave > o.max_concavity_mm) {
      flag(kFlagMultipleFootprints, "the outline is concave (" + figure(concave) +
                                        " mm deep): two footprints overlapping?");
    }
  }
  // The tip as the half-way contour has it, before any apex restoration
  // (compared below with the centre line's step, the same contour).
  const double v_tip_contour = Rearmost(smoothed)->v;
  // The tip: blur rounds it, and the rounded outline's extreme point lies
  // inside the true one (by over a sigma at a sharp wedge). Beyond the
  // rounding (3 sigma) the sides are measured well; each is fitted by a
  // quadratic u(v). Near the tip the footprint is taken as the region
  // between them cut off at v_a, blurred by the measured blur, and v_a is
  // fitted to the body's pixels around the tip (levels by least squares):
  // a sharp wedge gives the apex where the sides meet, a blunt tip its
  // extreme point.
  {
    const double su = blur_u / p.s, sv = blur_v / p.s;  // mm
    const double sigma_mm = std::max(su, sv);
    const Point2 tip = *Rearmost(smoothed);
    const double v_top = Foremost(smoothed)->v;
    struct Side {
      cv::Vec3d c{0, 0, 0};  // u = c0 + c1 x + c2 x^2, x = v - tip_v
      double tip_v = 0;
      double At(double v) const {
        const double x = v - tip_v;
        return c[0] + c[1] * x + c[2] * x * x;
      }
    } left, right;
    left.tip_v = right.tip_v = tip.v;
    // The sides from where the wedge is wide enough (5 sigma) that each
    // side's edge is clear of the other's blur: nearer the apex both are
    // drawn in.
    const auto fit_sides = [&](double lo, double hi) {
      cv::Matx33d a[2] = {cv::Matx33d::zeros(), cv::Matx33d::zeros()};
      cv::Vec3d b[2] = {{0, 0, 0}, {0, 0, 0}};
      int n[2] = {0, 0};
      for (const Point2& q : smoothed) {
        if (q.v < lo || q.v > hi) continue;
        const int side = q.u < tip.u ? 0 : 1;
        const double x = q.v - tip.v;
        const cv::Vec3d f(1, x, x * x);
        a[side] += f * f.t();
        b[side] += f * q.u;
        ++n[side];
      }
      for (int i = 0; i < 2; ++i) {
        if (n[i] < 6 || !(cv::determinant(a[i]) > 1e-18)) return false;
      }
      left.c = a[0].solve(b[0], cv::DECOMP_CHOLESKY);
      right.c = a[1].solve(b[1], cv::DECOMP_CHOLESKY);
      return true;
    };
    double from = tip.v + 3.0 * sigma_mm;
    const double span = std::max(1.2, 0.4 * (v_top - tip.v));
    bool ok = fit_sides(from, from + span);
    if (ok) {
      double v = from;
      while (v < from + 0.5 * span && right.At(v) - left.At(v) < 5.0 * su) v += 0.01;
      if (v > from) {
        from = v;
        ok = fit_sides(from, from + span);
      }
    }
    // Rows of the region, finely (h mm apart), from well below the tip up
    // to beyond the window; pixels of the window well inside the body.
    const double h = 0.25 / p.s;
    const double v_lo = tip.v - 6.0 * sigma_mm - 0.3;
    const double v_win_lo = tip.v - 4.0 * sigma_mm - 0.2, v_win_hi = from + 0.1;
    const double v_hi = v_win_hi + 4.0 * sv;
    std::vector<double> rows_v;
    for (double v = v_lo; v <= v_hi; v += h) rows_v.push_back(v);
    // Where the sides cross below the tip, the region ends.
    double v_cross = -1e9;
    for (double v : rows_v) {
      if (v < tip.v && left.At(v) >= right.At(v)) v_cross = std::max(v_cross, v);
    }
    struct Pixel {
      double value;
      std::vector<float> weights;  // per fine row
    };
    std::vector<Pixel> pixels;
    if (ok) {
      double u_lo = 1e9, u_hi = -1e9;
      for (double v = std::max(v_win_lo, v_cross); v <= v_win_hi; v += h) {
        u_lo = std::min(u_lo, left.At(v));
        u_hi = std::max(u_hi, right.At(v));
      }
      u_lo -= 3.0 * su + 0.1;
      u_hi += 3.0 * su + 0.1;
      const double margin = 3.0 * std::hypot(blur_max, 1.0) + 1.0;
      const int c_a = std::max(0, static_cast<int>(std::floor(p.Col(u_lo + u_origin))));
      const int c_b = std::min(p.r.cols - 1, static_cast<int>(std::ceil(p.Col(u_hi + u_origin))));
      const int r_a = std::max(0, static_cast<int>(std::floor(p.Row(v_win_lo + v_ref))));
      const int r_b = std::min(p.r.rows - 1, static_cast<int>(std::ceil(p.Row(v_win_hi + v_ref))));
      for (int r = r_a; r <= r_b; ++r) {
        for (int c = c_a; c <= c_b; ++c) {
          if (body_distance.at<float>(r, c) <= margin) continue;
          const double u = p.U(c) - u_origin, v = p.V(r) - v_ref;
          Pixel px{p.r.at<float>(r, c), std::vector<float>(rows_v.size(), 0.0f)};
          for (std::size_t k = 0; k < rows_v.size(); ++k) {
            const double dv = (v - rows_v[k]) / sv;
            if (std::abs(dv) > 4.0 || rows_v[k] < v_cross) continue;
            const double l = left.At(rows_v[k]), rr = right.At(rows_v[k]);
            if (!(rr > l)) continue;
            const double across = Phi((rr - u) / su) - Phi((l - u) / su);
            px.weights[k] = static_cast<float>(across * PhiDensity(dv) * h / sv);
          }
          pixels.push_back(std::move(px));
        }
      }
    }
    if (ok && pixels.size() >= 30) {
      // The region's blurred indicator for each cut: sums from the top.
      const std::size_t nk = rows_v.size();
      std::vector<double> sse(nk, kNaN);
      std::vector<double> cover(pixels.size(), 0.0);
      std::size_t k_first = 0;
      while (k_first < nk && rows_v[k_first] < v_cross) ++k_first;
      std::size_t k_last = k_first;
      while (k_last + 1 < nk && rows_v[k_last + 1] <= tip.v + 2.0 * sigma_mm) ++k_last;
      // Start the sums above the last cut tried.
      for (std::size_t i = 0; i < pixels.size(); ++i) {
        for (std::size_t k = k_last + 1; k < nk; ++k) cover[i] += pixels[i].weights[k];
      }
      for (std::size_t k = k_last + 1; k-- > k_first;) {
        double s1 = 0, sc = 0, scc = 0, sy = 0, scy = 0, syy = 0;
        for (std::size_t i = 0; i < pixels.size(); ++i) {
          cover[i] += pixels[i].weights[k];
          const double c = cover[i], y = pixels[i].value;
          s1 += 1;
          sc += c;
          scc += c * c;
          sy += y;
          scy += c * y;
          syy += y * y;
        }
        double outer_level, step_level;  // y = B + (D - B) c
        if (!Solve2(s1, sc, scc, sy, scy, &outer_level, &step_level)) continue;
        if (!(step_level < 0)) continue;
        sse[k] = syy - outer_level * sy - step_level * scy;
      }
      std::size_t best = nk;
      for (std::size_t k = k_first; k <= k_last; ++k) {
        if (std::isfinite(sse[k]) && (best == nk || sse[k] < sse[best])) best = k;
      }
      // Cutting a thin wedge's end changes little: where the data cannot
      // tell a cut from the full wedge, the wedge's apex is taken; the
      // minimum alone would lean forward, the cut only ever being ahead of
      // where the sides meet. "Cannot tell": the squared error within 4
      // residual variances (2 sigma for one parameter) per independent
      // pixel: the residuals (pixel noise through the blur, the ink's
      // unevenness) are alike over about the blur's area (that of its
      // Gaussian, 2 pi sigma_u sigma_v), not pixel by pixel.
      if (best < nk && best > k_first && std::isfinite(sse[k_first])) {
        const double variance = sse[best] / std::max<double>(1.0, static_cast<double>(pixels.size()) - 3.0);
        const double correlated = std::max(1.0, 2.0 * kPi * blur_u * blur_v);
        if (sse[k_first] - sse[best] < 4.0 * correlated * variance) best = k_first;
      }
      // At the first row the sides meet: the wedge's apex.
      if (best < nk && best >= k_first && best < k_last) {
        // Parabola through the minimum and its neighbours.
        double shift = 0;
        if (best > k_first) {
          const double a = sse[best - 1], b = sse[best], c = sse[best + 1];
          if (std::isfinite(a) && std::isfinite(c) && a + c - 2 * b > 0) shift = 0.5 * (a - c) / (a + c - 2 * b);
        }
        const double v_apex = rows_v[best] + std::clamp(shift, -1.0, 1.0) * h;
        const double l = left.At(v_apex), rr = right.At(v_apex);
        const double u_apex = 0.5 * (l + rr);
        // The blur only ever rounds a tip inwards: a cut ahead of the
        // outline's own tip is the model's mistake.
        if (v_apex > tip.v + 0.1) {
          flag(kFlagIrregularOutline, "the tip model cuts " + figure(v_apex - tip.v) +
                                          " mm ahead of the outline's tip");
        }
        // And it rounds a tip back along the wedge's axis, not sideways
        // (the axis tilted 15 degrees at most): sides that meet well aside
        // of the outline's own tip (extrapolated from a short footprint's
        // curved sides) do not give its apex, and the outline's tip stays.
        const double aside = std::abs(u_apex - tip.u);
        const bool along_axis = aside <= 2.0 * su + 0.27 * std::abs(tip.v - v_apex) + 0.05;
        // The rounded points give way to the tip.
        if (along_axis) {
          std::vector<Point2> sharp;
          bool placed = false;
          for (const Point2& q : smoothed) {
            if (q.v < from) {
              if (!placed) sharp.push_back({u_apex, v_apex});
              placed = true;
              continue;
            }
            sharp.push_back(q);
          }
          if (placed && sharp.size() >= 16) smoothed = std::move(sharp);
        }
      }
    }
  }
  // The bottom (5), the extreme point of a front that is often blunt: the
  // top of a parabola v(u) fitted to the front's points, not the single
  // highest point (whose u is noise along a flat front).
  std::optional<FootprintVertices> vertices;
  {
    const auto lowest = Rearmost(smoothed);
    const auto highest = Foremost(smoothed);
    Point2 bottom = *highest;
    const double depth = std::max(0.04, blur_v / p.s);
    cv::Matx33d a = cv::Matx33d::zeros();
    cv::Vec3d b(0, 0, 0);
    int n_front = 0;
    for (const Point2& q : smoothed) {
      if (q.v < highest->v - depth) continue;
      const double x = q.u - highest->u;
      const cv::Vec3d f(1, x, x * x);
      a += f * f.t();
      b += f * q.v;
      ++n_front;
    }
    if (n_front >= 5 && cv::determinant(a) > 1e-18) {
      const cv::Vec3d c = a.solve(b, cv::DECOMP_CHOLESKY);
      if (c[2] < 0) {
        const double x = -c[1] / (2 * c[2]);
        if (std::abs(x) < 0.5 * std::max(0.1, (*highest).v - (*lowest).v)) {
          bottom = {highest->u + x, c[0] + c[1] * x + c[2] * x * x};
        }
      }
    }
    vertices = ConstructVertices(smoothed, *lowest, bottom);
  }
  if (!vertices) return missing(kFlagIrregularOutline, "the 8-vertex construction failed on the outline");
  e.vertices = *vertices;
  // A brush's footprint narrows from its widest part to the tip: at the
  // 1/4 line it is not as wide as the body it swept. There, the outline
  // took the body's sides for the footprint's back.
  {
    const double width_mm = full_width / p.s;
    const double quarter = std::abs(e.vertices[1].u - e.vertices[7].u);
    if (quarter > 0.95 * width_mm) {
      flag(kFlagIrregularOutline, "as wide at the 1/4 line as the body (" + figure(quarter) + " of " +
                                      figure(width_mm) + " mm): its back along the body's sides?");
      flags.Doubt(true);
    }
  }
  // A footprint's tip lies near its axis: one far to the side of the
  // bottom is the extreme point of a back too flat to locate it.
  {
    const double width = std::max({std::abs(e.vertices[1].u - e.vertices[7].u),
                                   std::abs(e.vertices[2].u - e.vertices[6].u),
                                   std::abs(e.vertices[3].u - e.vertices[5].u)});
    const double aside = std::abs(e.vertices[0].u - e.vertices[4].u);
    if (aside > 0.3 * width) {
      flag(kFlagIrregularOutline, "the tip " + figure(aside) + " mm aside of the bottom, on a footprint " +
                                      figure(width) + " mm wide");
    }
  }
  // The other dark regions that are not part of the footprint found.
  {
    std::vector<cv::Point> polygon;
    for (const Point2& q : smoothed) {
      polygon.emplace_back(static_cast<int>(std::lround(p.Col(q.u + u_origin))),
                           static_cast<int>(std::lround(p.Row(q.v + v_ref))));
    }
    cv::Mat footprint = cv::Mat::zeros(body.size(), CV_8U);
    if (polygon.size() >= 3) cv::fillPoly(footprint, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
    for (const OtherFootprint& other : other_footprints) {
      const int area = cv::countNonZero(other.mask);
      if (cv::countNonZero(other.mask & footprint) < 0.2 * area) flag(kFlagMultipleFootprints, other.why);
    }
  }
  // Cross-checks with the centre line: the tip where its sharp step is, the
  // front where the body ends (the stroke stops at the dwell).
  {
    const double v_tip_line = p.V(r_tip) - v_ref;
    const double v_front_line = p.V(r_front + 0.5) - v_ref;
    // Against the back the rays found, and against the centre line's
    // first sharp step. That step can be a fold of uneven ink on a long
    // footprint, or lost in a blurred photo's noise: the rays' agreement
    // (a whole back, not one line) outweighs it.
    const bool rays_agree = std::isfinite(v_tip_rays) && std::abs(v_tip_contour - v_tip_rays) <= 0.3;
    if (std::isfinite(v_tip_rays) && !rays_agree) {
      flag(kFlagIrregularOutline, "tip " + figure(v_tip_contour - v_tip_rays) +
                                      " mm from the back the rays found");
      flags.Doubt(std::abs(v_tip_contour - v_tip_rays) > 1.0);
    }
    if (std::abs(v_tip_contour - v_tip_line) > 0.3 && !rays_agree) {
      flag(kFlagIrregularOutline, "tip " + figure(v_tip_contour - v_tip_line) +
                                      " mm from the centre line's darkening step");
    }
    if (std::abs(e.vertices[4].v - v_front_line) > 0.2) {
      flag(kFlagIrregularOutline, "bottom " + figure(e.vertices[4].v - v_front_line) +
                                      " mm from the body's front end");
      flags.Doubt(std::abs(e.vertices[4].v - v_front_line) > 1.0);
    }
  }
  if (flags.doubtful()) return missing(kFlagIrregularOutline, "too uncertain to give");
  e.outline = std::move(smoothed);
  e.found = true;
  // Quality in [0, 1]: contrast, edges found, agreement with the plan.
  const double contrast_term = std::min(1.0, 0.5 * o.max_edge_se_mm / edge_se_mm);
  const double plan_term = std::exp(-std::hypot(u_path, v_ref) / o.max_plan_offset_mm);
  e.quality = contrast_term * e.edge_fraction * (0.5 + 0.5 * plan_term);
  return flags.Close(std::move(e));
}

}  // namespace

std::vector<std::string> FootprintFlagNames() {
  return {"missing",        "low_contrast",       "reference_not_found",
          "touches_other_ink", "far_from_plan",   "irregular_outline",
          "reference_disagrees", "multiple_footprints", "not_photographed"};
}

std::string FootprintFlagsToString(std::uint32_t flags) {
  const auto names = FootprintFlagNames();
  std::string s;
  for (std::size_t b = 0; b < names.size(); ++b) {
    if (flags & (1u << b)) s += (s.empty() ? "" : "|") + names[b];
  }
  return s;
}

void ExtractionOptions::Check() const {
  if (!(patch_px_per_mm >= 4 && patch_px_per_mm <= 64)) {
    throw Error("ExtractionOptions: patch_px_per_mm must be in [4, 64]");
  }
  if (!(side_margin_mm > 0 && end_margin_mm > 0)) throw Error("ExtractionOptions: margins must be > 0");
  if (!(max_plan_offset_mm > 0)) throw Error("ExtractionOptions: max_plan_offset_mm must be > 0");
  if (!(max_edge_se_mm > 0)) throw Error("ExtractionOptions: max_edge_se_mm must be > 0");
  if (!(reference_tolerance_mm > 0)) throw Error("ExtractionOptions: reference_tolerance_mm must be > 0");
  if (!(min_edge_fraction >= 0 && min_edge_fraction <= 1)) {
    throw Error("ExtractionOptions: min_edge_fraction must be in [0, 1]");
  }
  if (!(smoothing_mm >= 0)) throw Error("ExtractionOptions: smoothing_mm must be >= 0");
  if (!(max_outline_gap_mm > 0)) throw Error("ExtractionOptions: max_outline_gap_mm must be > 0");
  if (threads < 0) throw Error("ExtractionOptions: threads must be >= 0");
  patch.Check();
}

std::vector<FootprintExtraction> ExtractFootprints(const Image8& gray,
                                                   const SheetHomography& homography,
                                                   const std::vector<PlannedStroke>& strokes,
                                                   double reference_offset_mm,
                                                   double reference_length_mm,
                                                   const ExtractionOptions& options) {
  options.Check();
  THROW_CHECK(gray.channels == 1);
  const cv::Mat image(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8U,
                      const_cast<std::uint8_t*>(gray.pixels.data()));
  std::vector<FootprintExtraction> out(strokes.size());
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < strokes.size(); i = next++) {
      out[i] = ExtractOne(image, homography, strokes[i], reference_offset_mm, reference_length_mm,
                          options);
    }
  };
  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return out;
}

std::string ExtractionBriefReport(const std::vector<FootprintExtraction>& extractions) {
  int found = 0, clean = 0;
  std::vector<double> quality;
  for (const auto& e : extractions) {
    found += e.found;
    clean += e.found && e.flags == 0;
    if (e.found) quality.push_back(e.quality);
  }
  std::ostringstream out;
  out.precision(3);
  out << found << "/" << extractions.size() << " found, " << clean << " unflagged, median quality "
      << (quality.empty() ? kNaN : Median(quality));
  return out.str();
}

}  // namespace brushlab
