#include "calibration/extraction/stroke_body.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <opencv2/imgproc.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/edge_models.h"
#include "datasets/error.h"

namespace brushlab::extraction {
namespace {

// Otsu's histogram spans reflectance [0, kOtsuRangeHigh]: paper ~ 1, its
// highlights and the lighting's residue a little above.
constexpr double kOtsuRangeHigh = 1.3;
// The fewest pixels between an edge and the level read beside it.
constexpr int kMinLevelDepthPx = 2;
// Patch columns at the border: ink there runs out of the patch.
constexpr int kBorderPx = 1;
// A darkest-pixel search starts above any reflectance.
constexpr float kAboveAnyReflectance = 10;
// The paper's reflectance once the lighting is divided out.
constexpr double kPaper = 1.0;
// The blur fit's samples are patch pixels, 1 px apart.
constexpr double kBlurSampleStepPx = 1.0;

bool AtFullWidth(double width, double full_width, const BodyOptions& o) {
  return std::abs(width - full_width) < o.full_width_tolerance * full_width + o.full_width_tolerance_px;
}

}  // namespace

StrokeBody SegmentStroke(const Patch& p, const PlannedStroke& stroke, const BodyOptions& o, FlagCollector* flags) {
  StrokeBody out;
  // Ink: Otsu over the patch.
  THROW_CHECK(p.smooth.isContinuous());  // GaussianBlur allocates it whole
  const double ink_t =
      std::min(o.max_ink_threshold, OtsuThreshold(p.smooth.ptr<float>(), p.smooth.total(), 0.0, kOtsuRangeHigh));
  out.ink = p.smooth < ink_t;
  cv::Mat labels;
  const int n = cv::connectedComponents(out.ink, labels, 8, CV_32S);
  // The stroke: the component with most pixels in the corridor along the
  // stroke's first part (behind any footprint).
  std::vector<int> votes(static_cast<std::size_t>(n), 0);
  const int c_lo = static_cast<int>(p.Col(-o.corridor_half_width_mm));
  const int c_hi = static_cast<int>(p.Col(o.corridor_half_width_mm));
  const int r_lo = static_cast<int>(p.Row(-stroke.length_mm + o.corridor_start_mm));
  const int r_hi = static_cast<int>(p.Row(-stroke.length_mm * o.corridor_end_fraction));
  for (int r = std::max(0, r_lo); r < std::min(p.r.rows, r_hi); ++r) {
    for (int c = std::max(0, c_lo); c < std::min(p.r.cols, c_hi); ++c) {
      const int l = labels.at<int>(r, c);
      if (l > 0) ++votes[static_cast<std::size_t>(l)];
    }
  }
  const int body_label = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
  if (body_label == 0 || votes[static_cast<std::size_t>(body_label)] < o.min_corridor_pixels) {
    flags->Missing(0, "no ink on the planned stroke");
    return out;
  }
  cv::Mat& body = out.body;
  body = labels == body_label;
  // Another stroke's ink can touch the footprint's front (a long footprint
  // reaching the next row's stroke). Walking forwards along the path from
  // the stroke's middle, the front narrows to its end within a fraction of
  // its width once under half of it; ink running on for more than that
  // width is another's: cut where the narrowing stops (the neck).
  {
    const int r0 = std::max(0, static_cast<int>(p.Row(-o.neck_start_fraction * stroke.length_mm)));
    std::vector<int> widths;  // body pixels per row, from r0
    int widest = 0, half = -1;
    for (int r = r0; r < body.rows; ++r) {
      const int w = cv::countNonZero(body.row(r));
      if (w == 0) break;  // the body ends on its own
      widths.push_back(w);
      const int i = r - r0;
      if (half < 0) {
        widest = std::max(widest, w);
        if (w < o.neck_narrowing * widest) half = i;
        continue;
      }
      if (i - half <= widest) continue;
      const int floor_width = *std::min_element(widths.begin() + half, widths.end());
      int neck = half;
      while (widths[static_cast<std::size_t>(neck)] >
             floor_width + std::max(o.neck_tolerance_px, o.neck_tolerance * floor_width)) {
        ++neck;
      }
      body.rowRange(r0 + neck + 1, body.rows).setTo(0);
      flags->Raise(kFlagTouchesOtherInk, "other ink runs on from the footprint's front (cut at a neck " +
                                             Figure(widths[static_cast<std::size_t>(neck)] / p.s) + " mm wide)");
      break;
    }
  }
  const cv::Rect box = cv::boundingRect(body);
  // The 3x3 mask: its distances are within 2 % of the Euclidean. Over the
  // body's box and a pixel of background around it: outside it every pixel
  // is background (distance 0), and each body pixel's nearest background
  // pixel lies in it, the chamfer path there too (OpenCV's two passes sum
  // integer steps: the same distances as over the whole patch).
  out.body_distance = cv::Mat::zeros(body.size(), CV_32F);
  {
    const cv::Rect around = cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) & cv::Rect(0, 0, body.cols, body.rows);
    cv::Mat part = out.body_distance(around);
    cv::distanceTransform(body(around), part, cv::DIST_L2, 3);
    THROW_CHECK(part.data == out.body_distance.ptr(around.y, around.x));  // written in place
  }
  {
    // Ink running out of the patch sideways joins a neighbour's stroke or
    // reference line (the ends of the patch reach the next row's strokes).
    if (box.x <= kBorderPx || box.x + box.width >= p.r.cols - kBorderPx) {
      flags->Raise(kFlagTouchesOtherInk, "the stroke's ink runs out of its patch sideways");
    }
  }
  return out;
}

bool RowEdges(const Patch& p, int row, int c_hint, double paper, const BodyOptions& o, double* left,
              double* right) {
  const float* r = p.r.ptr<float>(row);
  const int n = p.r.cols;
  // The run's inside level: the darkest near the hint.
  if (c_hint < 1 || c_hint >= n - 1) return false;
  int a = c_hint, b = c_hint;
  double inside = r[c_hint];
  const double ink_level = 0.5 * (paper + inside);
  if (!(inside < o.max_ink_reflectance * paper)) return false;
  while (a > 0 && r[a - 1] < ink_level) --a;
  while (b < n - 1 && r[b + 1] < ink_level) ++b;
  if (a == 0 || b == n - 1) return false;
  // Inside level near each edge, outside level, each side_level_depth_mm away.
  const int k = std::max(kMinLevelDepthPx, static_cast<int>(o.side_level_depth_mm * p.s));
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

BodySides FindBodySides(const Patch& p, const StrokeBody& stroke_body, const PlannedStroke& stroke,
                        const BodyOptions& o, FlagCollector* flags) {
  BodySides out;
  const cv::Mat& body = stroke_body.body;
  // u of the tool path: the body's centre line over its full-pressure part.
  std::vector<double> centres, widths;
  const int c0 = static_cast<int>(std::lround(p.Col(0.0)));
  const int hint_px = static_cast<int>(o.hint_half_width_mm * p.s);
  for (int r = static_cast<int>(p.Row(-o.sides_start_fraction * stroke.length_mm));
       r < static_cast<int>(p.Row(-o.sides_end_mm)); r += o.sides_row_step_px) {
    if (r < 0 || r >= p.r.rows) continue;
    // Hint: the darkest body pixel near the planned centre.
    int best = -1;
    float darkest = kAboveAnyReflectance;
    for (int c = std::max(1, c0 - hint_px); c < std::min(p.r.cols - 1, c0 + hint_px); ++c) {
      if (body.at<std::uint8_t>(r, c) && p.smooth.at<float>(r, c) < darkest) {
        darkest = p.smooth.at<float>(r, c);
        best = c;
      }
    }
    if (best < 0) continue;
    double left, right;
    if (RowEdges(p, r, best, kPaper, o, &left, &right)) {
      centres.push_back(0.5 * (left + right));
      widths.push_back(right - left);
      out.edges.push_back({r, left, right});
    }
  }
  if (centres.size() < static_cast<std::size_t>(o.min_side_rows)) {
    flags->Missing(0, "the stroke body's sides not found");
    return out;
  }
  // Keep the rows of full width (the ramp narrows the start).
  const double full_width = UpperMedian(widths);
  out.full_width_px = full_width;
  out.full_width_mm = full_width / p.s;
  std::vector<double> full_centres;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (AtFullWidth(widths[i], full_width, o)) full_centres.push_back(centres[i]);
  }
  out.u_path_mm = p.U(UpperMedian(full_centres));
  // The body's straight sides over its full-pressure part, extended to the
  // footprint.
  cv::Matx22d a = cv::Matx22d::zeros();
  cv::Vec2d bl(0, 0), br(0, 0);
  for (const auto& [row, left, right] : out.edges) {
    if (!AtFullWidth(right - left, full_width, o)) continue;
    const cv::Vec2d f(1.0, row);
    a += f * f.t();
    bl += f * left;
    br += f * right;
  }
  cv::Vec2d cl, cr;
  if (cv::solve(a, bl, cl, cv::DECOMP_CHOLESKY) && cv::solve(a, br, cr, cv::DECOMP_CHOLESKY)) {
    out.left = {cl[0], cl[1]};
    out.right = {cr[0], cr[1]};
  } else {
    flags->Missing(kFlagIrregularOutline, "the stroke body's sides are not straight lines");
  }
  return out;
}

Blur MeasureBlur(const Patch& p, const BodySides& sides, const BodyOptions& o, FlagCollector* flags) {
  Blur out;
  std::vector<double> sigmas;
  const int half = std::max(o.blur_profile_min_half_px, static_cast<int>(std::lround(o.blur_profile_half_mm * p.s)));
  const std::size_t stride =
      std::max<std::size_t>(1, sides.edges.size() / static_cast<std::size_t>(o.blur_rows));
  for (std::size_t i = 0; i < sides.edges.size(); i += stride) {
    const auto& [row, left, right] = sides.edges[i];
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
      const StepFit f = FitBlurredStep(y, x0, kBlurSampleStepPx, start, o.blur_start_px);
      if (f.ok && f.sigma < o.max_blur_mm * p.s && f.hi > f.lo) sigmas.push_back(f.sigma);
    }
  }
  // As the photo's own blur, px of the photo.
  if (sigmas.size() >= static_cast<std::size_t>(o.min_blur_fits)) out.photo_px = UpperMedian(sigmas) / p.BlurScale(1.0, 0.0);
  if (!std::isfinite(out.photo_px)) {
    flags->Missing(kFlagIrregularOutline, "the blur could not be measured on the body's edges");
    return out;
  }
  out.v_px = out.photo_px * p.BlurScale(0.0, 1.0);
  out.u_px = out.photo_px * p.BlurScale(1.0, 0.0);
  out.max_px = std::max(out.u_px, out.v_px);
  return out;
}

}  // namespace brushlab::extraction
