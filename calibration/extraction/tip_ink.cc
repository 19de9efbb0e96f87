#include "calibration/extraction/tip_ink.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>

#include "calibration/extraction/edge_models.h"

namespace brushlab::extraction {
namespace {

// A Gaussian's support, sigmas: beyond it its weight is negligible.
constexpr double kGaussianSupport = 4.0;
// The resampling's own blur, px, combined with the photo's in the
// clearance from the body's edges (as the tip model's window).
constexpr double kResamplingBlurPx = 1.0;
// Fewest background pixels each side of a row (a median of a few).
constexpr int kMinSidePixels = 3;
// A row whose background is less than this part of the footprint's step
// above the footprint's level is no row of footprint against lighter ink
// (another footprint's, a blot): its width would be noise over nothing.
constexpr double kMinContrastFraction = 0.5;
// The width profiles' parameters besides the apex: the constant and the
// sharp wedge's slope and curvature; the cut's width besides.
constexpr int kSharpParameters = 3;
constexpr int kCutParameters = 4;
// The normal equations' determinant below which they are singular.
constexpr double kMinDeterminant = 1e-30;

// The closed outline's extent across at v: its leftmost and rightmost
// crossings of the line v; false where it does not reach v.
bool ExtentAt(const std::vector<Point2>& outline, double v, double* lo, double* hi) {
  bool any = false;
  const std::size_t n = outline.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = outline[i];
    const Point2& b = outline[(i + 1) % n];
    if ((a.v < v) == (b.v < v)) continue;
    const double u = a.u + (v - a.v) / (b.v - a.v) * (b.u - a.u);
    *lo = any ? std::min(*lo, u) : u;
    *hi = any ? std::max(*hi, u) : u;
    any = true;
  }
  return any;
}

// One row across the axis: its v (footprint frame, mm), the band's pixels
// and the background's.
struct Row {
  double v = 0.0;
  double axis_u = 0.0;
  std::vector<cv::Point3d> band;  // (u, v, reflectance), footprint frame
  std::vector<cv::Point2d> left, right;  // (u, reflectance) beside the band
  double left_level = 0.0, right_level = 0.0, left_u = 0.0, right_u = 0.0;
};

// The width profile fitted with its apex at fine-grid index `a`.
struct ProfileFit {
  bool ok = false;
  double sse = kNaN;
};

}  // namespace

TipInk MeasureTipInk(const Patch& p, const StrokeBody& stroke_body, const Blur& blur, const Levels& levels,
                     const DwellPosition& dwell, const std::vector<Point2>& outline, const Point2& tip,
                     const TipInkOptions& o) {
  TipInk out;
  const double u_origin = dwell.u_origin_mm, v_ref = dwell.v_mm;
  const double su = blur.u_px / p.s, sv = blur.v_px / p.s;  // mm
  const double step = levels.Step();
  if (!(step > 0) || !(sv > 0) || outline.size() < 3) {
    out.failure = "no footprint step or blur to measure the tip's ink by";
    return out;
  }
  // How far ahead the rows go: until the footprint is max_width_mm wide.
  const double row_mm = 1.0 / p.s;
  double ahead = 0.0;
  {
    double lo = 0, hi = 0;
    while (ahead + row_mm <= o.ahead_max_mm && ExtentAt(outline, tip.v + ahead + row_mm, &lo, &hi) &&
           hi - lo < o.max_width_mm) {
      ahead += row_mm;
    }
    ahead = std::max(ahead, o.ahead_min_mm);
  }
  const double behind = o.behind_mm + o.behind_blurs * sv;
  // The axis: the outline's middle ahead of the tip; behind it, the line
  // from the tip along the middle's mean slope.
  double slope = 0.0;
  {
    double sxx = 0, sxy = 0, lo = 0, hi = 0;
    for (double x = row_mm; x <= ahead; x += row_mm) {
      if (!ExtentAt(outline, tip.v + x, &lo, &hi)) continue;
      sxx += x * x;
      sxy += x * (0.5 * (lo + hi) - tip.u);
    }
    if (sxx > 0) slope = std::clamp(sxy / sxx, -o.axis_slope, o.axis_slope);
  }
  const double reach = o.band_blurs * su + o.band_mm;
  const double width_at_tip = [&] {
    double lo = 0, hi = 0;
    return ExtentAt(outline, tip.v + row_mm, &lo, &hi) ? hi - lo : 0.0;
  }();
  const double margin = o.clearance_blurs * std::hypot(blur.max_px, kResamplingBlurPx) + o.clearance_px;
  // The rows, their band's pixels and the background's either side.
  const double gap = o.background_gap_blurs * su;
  std::vector<Row> rows;
  const int r_a = static_cast<int>(std::ceil(p.Row(tip.v - behind + v_ref)));
  const int r_b = static_cast<int>(std::floor(p.Row(tip.v + ahead + v_ref)));
  for (int r = r_a; r <= r_b; ++r) {
    if (r < 0 || r >= p.r.rows) continue;
    const double v = p.V(r) - v_ref;
    double axis = tip.u + slope * (v - tip.v), half_width = 0.0;
    double lo = 0, hi = 0;
    if (v > tip.v && ExtentAt(outline, v, &lo, &hi)) {
      axis = 0.5 * (lo + hi);
      half_width = 0.5 * (hi - lo);
    } else if (v <= tip.v) {
      // Ink going on behind narrows on: no wider than the footprint just
      // ahead of its tip (a narrow band: the ink's unevenness beside it
      // is not summed).
      half_width = 0.5 * width_at_tip;
    }
    const double band = half_width + reach;
    const double outer = band + gap + o.background_mm;
    const int c_a = static_cast<int>(std::floor(p.Col(axis - outer + u_origin)));
    const int c_b = static_cast<int>(std::ceil(p.Col(axis + outer + u_origin)));
    if (c_a < 0 || c_b >= p.r.cols) continue;
    Row row;
    row.v = v;
    row.axis_u = axis;
    bool usable = true;
    for (int c = c_a; c <= c_b && usable; ++c) {
      const double u = p.U(c) - u_origin;
      const double off = std::abs(u - axis);
      const bool clear = stroke_body.body_distance.at<float>(r, c) > margin;
      const double value = p.r.at<float>(r, c);
      if (off <= band) {
        usable = clear;
        row.band.emplace_back(u, v, value);
      } else if (off > band + gap && off <= outer && clear) {
        (u < axis ? row.left : row.right).emplace_back(u, value);
      }
    }
    if (!usable || row.band.empty() || static_cast<int>(row.left.size()) < kMinSidePixels ||
        static_cast<int>(row.right.size()) < kMinSidePixels) {
      continue;
    }
    // Each side's level (median: a fibre or a speck does not move it) at
    // its pixels' mean u.
    for (const bool left : {true, false}) {
      std::vector<cv::Point2d>& side = left ? row.left : row.right;
      std::vector<double> values;
      double mean_u = 0.0;
      for (const cv::Point2d& q : side) {
        values.push_back(q.y);
        mean_u += q.x / static_cast<double>(side.size());
      }
      (left ? row.left_level : row.right_level) = UpperMedian(std::move(values));
      (left ? row.left_u : row.right_u) = mean_u;
    }
    rows.push_back(std::move(row));
  }
  if (static_cast<int>(rows.size()) < o.min_rows) {
    out.failure = "too few rows about the tip clear of the body's edges";
    return out;
  }
  // The sides' levels smoothed along the axis (the ink's unevenness varies
  // over longer distances than a row's noise).
  {
    std::vector<double> left(rows.size()), right(rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      double sl = 0, sr = 0;
      int n = 0;
      for (const Row& other : rows) {
        if (std::abs(other.v - rows[i].v) > o.background_smoothing_mm) continue;
        sl += other.left_level;
        sr += other.right_level;
        ++n;
      }
      left[i] = sl / n;
      right[i] = sr / n;
    }
    for (std::size_t i = 0; i < rows.size(); ++i) {
      rows[i].left_level = left[i];
      rows[i].right_level = right[i];
    }
  }
  // Each row's equivalent width, mm, and its weight (the inverse of the
  // variance the pixels' noise gives it).
  const double noise = std::isfinite(levels.pixel_noise) && levels.pixel_noise > 0 ? levels.pixel_noise : levels.noise;
  if (!(noise > 0)) {
    out.failure = "no pixel noise to weigh the tip's rows by";
    return out;
  }
  std::vector<double> row_v, width, weight;
  for (const Row& row : rows) {
    const auto background_at = [&](double u) {
      return row.left_level + (row.right_level - row.left_level) * (u - row.left_u) / (row.right_u - row.left_u);
    };
    const double contrast = background_at(row.axis_u) - levels.dwell;
    if (!(contrast >= kMinContrastFraction * step)) continue;
    double sum = 0.0;
    for (const cv::Point3d& q : row.band) sum += background_at(q.x) - q.z;
    row_v.push_back(row.v - tip.v);
    width.push_back(sum / (contrast * p.s));
    const double sd = noise * std::sqrt(static_cast<double>(row.band.size())) / (contrast * p.s);
    weight.push_back(1.0 / (sd * sd));
  }
  const std::size_t nk = row_v.size();
  if (static_cast<int>(nk) < o.min_rows) {
    out.failure = "too few rows about the tip against lighter ink";
    return out;
  }
  // The fine grid along the axis (x from the tip, mm) and each row's blur
  // weights on it; suffix sums of the weights times 1, x, x^2, so that
  // every apex's blurred basis is three sums.
  const double h = o.apex_step_px / p.s;
  const double x_lo = row_v.front() - kGaussianSupport * sv, x_hi = row_v.back() + kGaussianSupport * sv;
  const std::size_t nj = static_cast<std::size_t>(std::floor((x_hi - x_lo) / h)) + 1;
  std::vector<double> xs(nj);
  for (std::size_t j = 0; j < nj; ++j) xs[j] = x_lo + h * static_cast<double>(j);
  std::vector<std::vector<double>> s0(nk, std::vector<double>(nj + 1, 0.0)), s1 = s0, s2 = s0;
  for (std::size_t k = 0; k < nk; ++k) {
    for (std::size_t j = nj; j-- > 0;) {
      const double z = (row_v[k] - xs[j]) / sv;
      const double g = std::abs(z) <= kGaussianSupport ? PhiDensity(z) * h / sv : 0.0;
      s0[k][j] = s0[k][j + 1] + g;
      s1[k][j] = s1[k][j + 1] + g * xs[j];
      s2[k][j] = s2[k][j + 1] + g * xs[j] * xs[j];
    }
  }
  // The width profile with its apex at xs[a]: sharp (w = c1 x + c2 x^2) or
  // cut (w = c0 + c1 x + c2 x^2), plus a constant; the width at least 0
  // over the rows (at the apex, half-way and at the last row).
  const double x_last = row_v.back();
  const auto fit = [&](std::size_t a, bool cut) {
    ProfileFit f;
    cv::Matx44d normal = cv::Matx44d::zeros();
    cv::Vec4d rhs(0, 0, 0, 0);
    std::vector<cv::Vec4d> basis(nk);
    const double x0 = xs[a];
    for (std::size_t k = 0; k < nk; ++k) {
      const double b0 = s0[k][a], b1 = s1[k][a] - x0 * s0[k][a];
      const double b2 = s2[k][a] - 2.0 * x0 * s1[k][a] + x0 * x0 * s0[k][a];
      basis[k] = cut ? cv::Vec4d(1.0, b0, b1, b2) : cv::Vec4d(1.0, b1, b2, 0.0);
      normal += weight[k] * basis[k] * basis[k].t();
      rhs += weight[k] * width[k] * basis[k];
    }
    if (!cut) normal(3, 3) = 1.0;  // the unused parameter held at 0
    if (!(std::abs(cv::determinant(normal)) > kMinDeterminant)) return f;
    cv::Vec4d c;
    if (!cv::solve(normal, rhs, c, cv::DECOMP_LU)) return f;
    const double c0 = cut ? c[1] : 0.0, c1 = cut ? c[2] : c[1], c2 = cut ? c[3] : c[2];
    const double span = std::max(0.0, x_last - x0);
    for (const double x : {0.0, 0.5 * span, span}) {
      if (!(c0 + c1 * x + c2 * x * x >= 0.0)) return f;
    }
    if (cut ? !(c0 > 0.0) : !(c1 > 0.0)) return f;
    double sse = 0.0;
    for (std::size_t k = 0; k < nk; ++k) {
      const double r = width[k] - c.dot(basis[k]);
      sse += weight[k] * r * r;
    }
    f.ok = true;
    f.sse = sse;
    return f;
  };
  // Apexes from the rows' back to apex_ahead_mm ahead of the tip.
  std::size_t a_first = 0, a_last = 0;
  while (a_first < nj && xs[a_first] < row_v.front()) ++a_first;
  while (a_last + 1 < nj && xs[a_last + 1] <= std::min(o.apex_ahead_mm, x_last)) ++a_last;
  if (a_first >= a_last) {
    out.failure = "no apex to try about the tip";
    return out;
  }
  std::vector<double> sse_sharp(nj, kNaN), sse_cut(nj, kNaN);
  std::size_t best_sharp = nj, best_cut = nj;
  for (std::size_t a = a_first; a <= a_last; ++a) {
    const ProfileFit sharp = fit(a, false), cut = fit(a, true);
    if (sharp.ok) {
      sse_sharp[a] = sharp.sse;
      if (best_sharp == nj || sharp.sse < sse_sharp[best_sharp]) best_sharp = a;
    }
    if (cut.ok) {
      sse_cut[a] = cut.sse;
      if (best_cut == nj || cut.sse < sse_cut[best_cut]) best_cut = a;
    }
  }
  if (best_sharp == nj && best_cut == nj) {
    out.failure = "no width profile fits the tip's rows";
    return out;
  }
  // Residuals alike over about the blur's length along the axis
  // (sqrt(2 pi) sigma), not row by row.
  const double correlated = std::max(1.0, std::sqrt(2.0 * std::numbers::pi) * blur.v_px);
  const auto variance_of = [&](double sse, int parameters) {
    return sse / std::max(1.0, static_cast<double>(nk) - parameters - 1.0);
  };
  bool take_cut = best_sharp == nj;
  if (!take_cut && best_cut < nj && best_cut > best_sharp) {
    take_cut = sse_sharp[best_sharp] - sse_cut[best_cut] >
               o.cut_variances * correlated * variance_of(sse_cut[best_cut], kCutParameters);
  }
  const std::vector<double>& sse = take_cut ? sse_cut : sse_sharp;
  const std::size_t best = take_cut ? best_cut : best_sharp;
  const double variance = variance_of(sse[best], take_cut ? kCutParameters : kSharpParameters);
  {
    const double within = sse[best] + correlated * variance;
    std::size_t lo = best, hi = best;
    while (lo > a_first && std::isfinite(sse[lo - 1]) && !(sse[lo - 1] > within)) --lo;
    while (hi < a_last && std::isfinite(sse[hi + 1]) && !(sse[hi + 1] > within)) ++hi;
    out.apex_se_mm = 0.5 * (xs[hi] - xs[lo]) + 0.5 * h;
  }
  out.measured = true;
  out.cut = take_cut;
  out.apex_v_mm = tip.v + xs[best];
  out.beyond_tip_mm = -xs[best];
  out.misfit = std::sqrt(variance);
  out.rows = static_cast<int>(nk);
  for (std::size_t k = 0; k < nk; ++k) {
    out.row_v_mm.push_back(tip.v + row_v[k]);
    out.row_width_mm.push_back(width[k]);
  }
  return out;
}

void CheckTipInk(const TipInk& ink, const TipInkOptions& o, FlagCollector* flags) {
  if (!ink.measured) return;
  if (ink.beyond_tip_mm > o.max_beyond_tip_mm && ink.beyond_tip_mm > o.beyond_tip_ses * ink.apex_se_mm) {
    flags->Raise(kFlagIrregularOutline, "the ink goes on " + Figure(ink.beyond_tip_mm) +
                                            " mm behind the tip (its width along the axis fades out there, "
                                            "standard error " + Figure(ink.apex_se_mm) + " mm)");
  }
}

}  // namespace brushlab::extraction
