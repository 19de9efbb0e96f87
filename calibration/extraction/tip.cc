#include "calibration/extraction/tip.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/footprint_refinement.h"
#include "calibration/extraction/split_tip_fit.h"
#include "calibration/extraction/tip_fit.h"
#include "calibration/extraction/tip_prongs.h"

namespace brushlab::extraction {
namespace {

// Fewest outline points a side's quadratic is fitted to, and the normal
// equations' determinant below which it is singular.
constexpr int kMinSidePoints = 6;
// A side's quadratic's parameters.
constexpr int kSideParameters = 3;
constexpr double kMinDeterminant = 1e-18;
// The sides' start walks forward in these steps, mm.
constexpr double kSideWalkStepMm = 0.01;
// A Gaussian's support, sigmas: beyond it its weight is negligible.
constexpr double kGaussianSupport = 4.0;
// The resampling's own blur, px, combined with the photo's.
constexpr double kResamplingBlurPx = 1.0;
// Parameters of the cut's fit (the two levels and the cut): the
// residuals' degrees of freedom.
constexpr double kCutParameters = 3.0;
// The parabola's vertex is taken within one row of its minimum.
constexpr double kMaxVertexShiftRows = 1.0;
// Lowest start for the sides' crossing search, frame mm: below any patch.
constexpr double kFarBelow = -1e9;
// Other strokes' ink and the reference line are kept out of the
// refinement's pixels by this margin around them, mm (about the blur of a
// soft photo, where their edges fade out).
constexpr double kOtherInkMarginMm = 0.3;
// Fewest points an outline (refined or not) has: below it the refinement's
// result is not taken.
constexpr std::size_t kMinOutlinePoints = 16;
// The sides' slopes' difference below which they are taken as parallel
// (tan 1 deg each side): where they meet is then undetermined.
constexpr double kMinCrossingSlope = 0.035;
// A bound is taken as this many standard errors (as
// TipOptions::max_apex_se_mm is: a vertex's tolerance over three).
constexpr double kSigmasPerBound = 3.0;
// A split tip's rear prong's pixels end this many blur sigmas below the
// notch's top: nearer, the other prong's ink blurred across the notch's
// top darkens pixels the prong's wedge has no side for.
constexpr double kProngTopClearanceBlurs = 2.0;
// The whole split tip's pixels reach this many blur sigmas beyond the
// notch's top: there the two prongs' union is one region, whose outer
// sides the notch's top is seen against (further on they may bend away
// from the quadratics the model has).
constexpr double kSplitTopReachBlurs = 3.0;
// The whole split tip's prongs are fitted from a nearly sharp end's
// exponent (inside the bound of a wedge's, 1, where a step may go either
// way) and a rounded end's, and the fit that explains the pixels best is
// taken: the exponent's cost need not have one minimum.
constexpr double kProngStartExponents[] = {0.9, 0.5};

}  // namespace

namespace {

// The tip window's bottom: below the tip by the blur's reach and a margin.
double WindowBottom(const TipOptions& o, double tip_v, double sigma_mm) {
  return tip_v - o.window_below_blurs * sigma_mm - o.window_below_mm;
}

// How far the tip window reaches beyond the sides, mm.
double WindowWidening(const TipOptions& o, double blur_u_mm) { return o.window_side_blurs * blur_u_mm + o.window_side_mm; }

// Calls visit(row, column) for the patch pixels of the box [u_lo, u_hi] x
// [v_lo, v_hi] (mm from the dwell position's origin) that lie further from
// the body than the tip's clearance (its ink blurred beyond its edge) and,
// where `exclude` is not empty, where it is zero: the pixels the tip's
// models are fitted to.
template <typename Visit>
void ForWindowPixels(const Patch& p, const StrokeBody& body, const Blur& blur, const DwellPosition& dwell,
                     const TipOptions& o, double u_lo, double u_hi, double v_lo, double v_hi, const cv::Mat& exclude,
                     const Visit& visit) {
  const double margin = o.clearance_blurs * std::hypot(blur.max_px, kResamplingBlurPx) + o.clearance_px;
  const int c_a = std::max(0, static_cast<int>(std::floor(p.Col(u_lo + dwell.u_origin_mm))));
  const int c_b = std::min(p.r.cols - 1, static_cast<int>(std::ceil(p.Col(u_hi + dwell.u_origin_mm))));
  const int r_a = std::max(0, static_cast<int>(std::floor(p.Row(v_lo + dwell.v_mm))));
  const int r_b = std::min(p.r.rows - 1, static_cast<int>(std::ceil(p.Row(v_hi + dwell.v_mm))));
  for (int r = r_a; r <= r_b; ++r) {
    for (int c = c_a; c <= c_b; ++c) {
      if (!(body.body_distance.at<float>(r, c) > margin)) continue;
      if (!exclude.empty() && exclude.at<std::uint8_t>(r, c)) continue;
      visit(r, c);
    }
  }
}

}  // namespace

double SidesCrossingSe(const TipSide& left, const TipSide& right, const cv::Matx33d normal[2],
                       const double residual_var[2], double edge_se_mm, double points_per_independent, double v) {
  const double x = v - left.tip_v;
  const cv::Vec3d g(1.0, x, x * x);
  double var = 0.0;
  for (int i = 0; i < 2; ++i) {
    if (!(cv::determinant(normal[i]) > kMinDeterminant)) return kNaN;
    const double point_var = std::max(edge_se_mm * edge_se_mm, residual_var[i]) * points_per_independent;
    const cv::Vec3d w = normal[i].solve(g, cv::DECOMP_CHOLESKY);
    var += point_var * g.dot(w);
  }
  const double slopes = std::abs((right.c[1] + 2.0 * right.c[2] * x) - (left.c[1] + 2.0 * left.c[2] * x));
  return std::sqrt(var) / std::max(slopes, kMinCrossingSlope);
}

RefinedOutline RefineOutline(const Patch& p, const StrokeBody& stroke_body, const BodySides& sides, const Blur& blur,
                             const DwellPosition& dwell, std::vector<Point2> outline, const RefinementOptions& options,
                             const RefinementVerdictOptions& verdict_options) {
  RefinedOutline out;
  RefinementProblem problem;
  problem.reflectance = p.r;
  cv::Mat other = stroke_body.ink & ~stroke_body.body;
  const int grow = std::max(1, static_cast<int>(std::lround(kOtherInkMarginMm * p.s)));
  cv::dilate(other, other, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
  problem.usable = ~other;
  problem.px_per_mm = p.s;
  for (const Point2& q : outline) problem.outline.emplace_back(p.Col(q.u + dwell.u_origin_mm), p.Row(q.v + dwell.v_mm));
  problem.tip = static_cast<std::size_t>(Rearmost(outline) - outline.begin());
  problem.left = {sides.left.at0, sides.left.slope};
  problem.right = {sides.right.at0, sides.right.slope};
  problem.blur_col_px = blur.u_px;
  problem.blur_row_px = blur.v_px;
  problem.photo_px_per_patch_px = 1.0 / std::sqrt(p.BlurScale(1.0, 0.0) * p.BlurScale(0.0, 1.0));
  const RefinementResult refined = RefineFootprintOutline(problem, options);
  // About one point per patch pixel of outline, as the traced one.
  std::vector<Point2> outline_mm;
  for (std::size_t i = 0; refined.ok && i < refined.outline.size(); i += 2) {
    outline_mm.push_back({p.U(refined.outline[i].x) - dwell.u_origin_mm, p.V(refined.outline[i].y) - dwell.v_mm});
  }
  out.ok = outline_mm.size() >= kMinOutlinePoints;
  if (out.ok) out.verdict = JudgeRefinement(refined, p.s, verdict_options);
  out.outline = out.ok ? std::move(outline_mm) : std::move(outline);
  return out;
}

std::vector<Point2> ModelTip(const Patch& p, const StrokeBody& stroke_body, const Blur& blur, const Levels& levels,
                             const DwellPosition& dwell, std::vector<Point2> smoothed, const ExtractionOptions& options,
                             FlagCollector* flags, TipEstimate* estimate) {
  TipEstimate unused;
  if (estimate == nullptr) estimate = &unused;
  *estimate = TipEstimate();
  const TipOptions& o = options.tip;
  const std::size_t min_points = static_cast<std::size_t>(options.outline.min_points);
  const double blur_u = blur.u_px, blur_v = blur.v_px;
  const double u_origin = dwell.u_origin_mm, v_ref = dwell.v_mm;
  const double su = blur_u / p.s, sv = blur_v / p.s;  // mm
  const double sigma_mm = std::max(su, sv);
  const Point2 tip = *Rearmost(smoothed);
  const double v_top = Foremost(smoothed)->v;
  TipSide left, right;
  left.tip_v = right.tip_v = tip.v;
  // Each side's normal matrix and residual variance, kept for the
  // uncertainty of extrapolating it to where the sides meet.
  cv::Matx33d side_normal[2] = {cv::Matx33d::zeros(), cv::Matx33d::zeros()};
  double side_residual_var[2] = {0.0, 0.0};
  // The sides from where the wedge is wide enough that each side's edge
  // is clear of the other's blur: nearer the apex both are drawn in.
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
      if (n[i] < kMinSidePoints || !(cv::determinant(a[i]) > kMinDeterminant)) return false;
    }
    const cv::Vec3d cl = a[0].solve(b[0], cv::DECOMP_CHOLESKY);
    const cv::Vec3d cr = a[1].solve(b[1], cv::DECOMP_CHOLESKY);
    for (int i = 0; i < 3; ++i) {
      left.c[i] = cl[i];
      right.c[i] = cr[i];
    }
    double ss[2] = {0.0, 0.0};
    for (const Point2& q : smoothed) {
      if (q.v < lo || q.v > hi) continue;
      const int side = q.u < tip.u ? 0 : 1;
      const double e = q.u - (side == 0 ? left : right).At(q.v);
      ss[side] += e * e;
    }
    for (int i = 0; i < 2; ++i) {
      side_normal[i] = a[i];
      side_residual_var[i] = ss[i] / std::max(1, n[i] - kSideParameters);
    }
    return true;
  };
  double from = tip.v + o.rounding_blurs * sigma_mm;
  const double span = std::max(o.sides_span_mm, o.sides_span_fraction * (v_top - tip.v));
  bool ok = fit_sides(from, from + span);
  if (ok) {
    double v = from;
    while (v < from + o.sides_max_shift_fraction * span && right.At(v) - left.At(v) < o.sides_min_width_blurs * su) {
      v += kSideWalkStepMm;
    }
    if (v > from) {
      from = v;
      ok = fit_sides(from, from + span);
    }
  }
  // The sides still far apart at the outline's tip while that tip lies
  // towards one of them: the back is flat across the wedge (lighter ink
  // there, mottled or feathered, or a flat-ended brush), its rearmost
  // point anywhere along it. The tip is then no point the pixels place:
  // vertex 1, and the 1/4, 1/2, 3/4 lines with it, may be far off. A
  // blunt but round end keeps its extreme point near the middle.
  if (ok) {
    const double width = right.At(tip.v) - left.At(tip.v);
    const double aside = tip.u - 0.5 * (right.At(tip.v) + left.At(tip.v));
    const bool flat = width > o.flat_back_min_width_blurs * sigma_mm && std::abs(aside) > o.flat_back_min_aside * width;
    estimate->point = !flat;
    if (flat) {
      flags->Raise(kFlagIrregularOutline, "the back is flat across the wedge (" + Figure(width) +
                                              " mm wide at the tip, the tip " + Figure(aside) +
                                              " mm aside of its middle): the tip is no point");
    }
  }
  // Rows of the region, finely (h mm apart), from well below the tip up
  // to beyond the window; pixels of the window well inside the body.
  const double h = o.row_step_px / p.s;
  const double v_lo = tip.v - o.rows_below_blurs * sigma_mm - o.rows_below_mm;
  const double v_win_lo = WindowBottom(o, tip.v, sigma_mm), v_win_hi = from + o.window_above_mm;
  const double v_hi = v_win_hi + kGaussianSupport * sv;
  std::vector<double> rows_v;
  for (double v = v_lo; v <= v_hi; v += h) rows_v.push_back(v);
  // Where the sides cross below the tip, the region ends.
  double v_cross = kFarBelow;
  for (double v : rows_v) {
    if (v < tip.v && left.At(v) >= right.At(v)) v_cross = std::max(v_cross, v);
  }
  // The window's pixels (row, column) from its bottom up to v_top, between
  // the sides widened by the blur, clear of the body: the cut's pixels and
  // the tip fit's.
  const auto for_window_pixels = [&](double v_top, const auto& visit) {
    double u_lo = 1e9, u_hi = -1e9;
    for (double v = std::max(v_win_lo, v_cross); v <= v_top; v += h) {
      u_lo = std::min(u_lo, left.At(v));
      u_hi = std::max(u_hi, right.At(v));
    }
    const double widen = WindowWidening(o, su);
    ForWindowPixels(p, stroke_body, blur, dwell, o, u_lo - widen, u_hi + widen, v_win_lo, v_top, cv::Mat(), visit);
  };
  struct Pixel {
    double value;
    std::vector<float> weights;  // per fine row
  };
  std::vector<Pixel> pixels;
  if (ok) {
    for_window_pixels(v_win_hi, [&](int r, int c) {
      const double u = p.U(c) - u_origin, v = p.V(r) - v_ref;
      Pixel px{p.r.at<float>(r, c), std::vector<float>(rows_v.size(), 0.0f)};
      for (std::size_t k = 0; k < rows_v.size(); ++k) {
        const double dv = (v - rows_v[k]) / sv;
        if (std::abs(dv) > kGaussianSupport || rows_v[k] < v_cross) continue;
        const double l = left.At(rows_v[k]), rr = right.At(rows_v[k]);
        if (!(rr > l)) continue;
        const double across = Phi((rr - u) / su) - Phi((l - u) / su);
        px.weights[k] = static_cast<float>(across * PhiDensity(dv) * h / sv);
      }
      pixels.push_back(std::move(px));
    });
  }
  if (!(ok && pixels.size() >= static_cast<std::size_t>(o.min_pixels))) return smoothed;
  // The region's blurred indicator for each cut: sums from the top.
  const std::size_t nk = rows_v.size();
  std::vector<double> sse(nk, kNaN);
  std::vector<double> cover(pixels.size(), 0.0);
  std::size_t k_first = 0;
  while (k_first < nk && rows_v[k_first] < v_cross) ++k_first;
  std::size_t k_last = k_first;
  while (k_last + 1 < nk && rows_v[k_last + 1] <= tip.v + o.cut_ahead_blurs * sigma_mm) ++k_last;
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
  // where the sides meet. "Cannot tell": the squared error within
  // o.apex_variances residual variances (2 sigma for one parameter) per
  // independent pixel: the residuals (pixel noise through the blur, the
  // ink's unevenness) are alike over about the blur's area (that of its
  // Gaussian, 2 pi sigma_u sigma_v), not pixel by pixel.
  const double correlated = std::max(1.0, 2.0 * std::numbers::pi * blur_u * blur_v);
  const double variance =
      best < nk ? sse[best] / std::max<double>(1.0, static_cast<double>(pixels.size()) - kCutParameters) : kNaN;
  if (best < nk && best > k_first && std::isfinite(sse[k_first])) {
    if (sse[k_first] - sse[best] < o.apex_variances * correlated * variance) best = k_first;
  }
  // At the first row the sides meet: the wedge's apex.
  if (!(best < nk && best >= k_first && best < k_last)) {
    estimate->failure = "no cut of the wedge fits the tip's pixels";
    return smoothed;
  }
  // The apex's profile: the cuts that fit within one variance per blur area
  // of the chosen one (one sigma for one parameter). It holds the cut's
  // uncertainty given the sides, not that of the sides' extrapolation to
  // where they meet (the fit to the pixels, below, holds both).
  {
    const double within = sse[best] + correlated * variance;
    std::size_t lo = best, hi = best;
    while (lo > k_first && !(sse[lo - 1] > within)) --lo;
    while (hi < k_last && !(sse[hi + 1] > within)) ++hi;
    estimate->se_mm = 0.5 * (rows_v[hi] - rows_v[lo]) + 0.5 * h;
  }
  // Parabola through the minimum and its neighbours.
  double shift = 0;
  if (best > k_first) {
    const double a = sse[best - 1], b = sse[best], c = sse[best + 1];
    if (std::isfinite(a) && std::isfinite(c) && a + c - 2 * b > 0) shift = 0.5 * (a - c) / (a + c - 2 * b);
  }
  double v_apex = rows_v[best] + std::clamp(shift, -kMaxVertexShiftRows, kMaxVertexShiftRows) * h;
  // Where the pixels did not place the tip along the axis, the sides
  // fitted to the outline did (TipEstimate::unseen): how well they place
  // where they meet is what its standard error holds. The outline has
  // about one point per patch pixel, and its edges move together over
  // about the blur's length along v (sqrt(2 pi) sigma).
  if (o.unseen_tips) {
    const double points_per_independent = std::max(1.0, std::sqrt(2.0 * std::numbers::pi) * blur_v);
    const auto crossing_se = [&](double v) {
      return SidesCrossingSe(left, right, side_normal, side_residual_var, levels.edge_se_mm, points_per_independent, v);
    };
    const bool sides_cross = v_cross > kFarBelow;
    // Met by the row behind the outline's tip (the cuts' resolution): the
    // apex where they meet, the outline's tip.
    if (!(right.At(tip.v - h) > left.At(tip.v - h))) {
      estimate->unseen = "the sides fitted to the outline meet at or ahead of its tip";
      estimate->unseen_se_mm = crossing_se(v_apex);
    } else if (sides_cross && best > k_first && right.At(v_apex) - left.At(v_apex) < o.sides_min_width_blurs * su) {
      // The tip lies between the cut (where the ink ends) and where the
      // sides meet (where the wedge does), that point itself known to
      // their extrapolation: halfway, within half the interval, and moving
      // half as much as that point. Half the interval is taken as the
      // bound three standard errors reach (as TipOptions::max_apex_se_mm
      // is: three of them within a vertex's tolerance).
      const double v_meet = rows_v[k_first], interval = v_apex - v_meet;
      estimate->unseen = "a cut " + Figure(interval) + " mm ahead of where the sides meet, the wedge there " +
                         Figure(right.At(v_apex) - left.At(v_apex)) + " mm wide (a lighter narrow end?)";
      estimate->unseen_se_mm = std::hypot(0.5 * crossing_se(v_meet), 0.5 * interval / kSigmasPerBound);
      estimate->narrow_cut = true;
      v_apex = 0.5 * (v_meet + v_apex);
    }
    if (!estimate->unseen.empty()) estimate->se_mm = std::max(estimate->se_mm, estimate->unseen_se_mm);
  }
  const double u_apex = 0.5 * (left.At(v_apex) + right.At(v_apex));
  // The blur only ever rounds a tip inwards: a cut ahead of the outline's
  // own tip is the model's mistake.
  if (v_apex > tip.v + o.cut_ahead_flag_mm) {
    flags->Raise(kFlagIrregularOutline, "the tip model cuts " + Figure(v_apex - tip.v) + " mm ahead of the outline's tip");
  }
  // And it rounds a tip back along the wedge's axis, not sideways (the
  // axis tilted a little at most): sides that meet well aside of the
  // outline's own tip (extrapolated from a short footprint's curved sides)
  // do not give its apex, and the outline's tip stays.
  const auto along_axis = [&](const Point2& apex) {
    return std::abs(apex.u - tip.u) <= o.axis_blurs * su + o.axis_slope * std::abs(tip.v - apex.v) + o.axis_mm;
  };
  if (!along_axis({u_apex, v_apex})) {
    estimate->se_mm = kNaN;
    estimate->unseen.clear();
    estimate->failure = "the sides meet aside of the outline's tip";
    return smoothed;
  }
  Point2 apex{u_apex, v_apex};
  TipSide near_left = left, near_right = right;
  if (o.fit_to_pixels) {
    // The sides and the cut fitted to the tip's pixels, from the window's
    // bottom to a part of the sides' span beyond their start.
    TipFitProblem problem;
    problem.v0 = tip.v;
    for (int i = 0; i < 3; ++i) {
      problem.left[i] = left.c[i];
      problem.right[i] = right.c[i];
    }
    problem.v_cut = kFarBelow;
    problem.blur_u_mm = su;
    problem.blur_v_mm = sv;
    problem.noise = levels.pixel_noise;
    problem.correlated = correlated;
    {
      const double v_fit_hi = from + std::max(o.window_above_mm, o.fit_window_span_fraction * span);
      for_window_pixels(v_fit_hi, [&](int r, int c) {
        problem.pixels.push_back({p.U(c) - u_origin, p.V(r) - v_ref, p.r.at<float>(r, c)});
      });
    }
    // A sharp wedge first; a blunt end (the cut) where the cut model found
    // one and the pixels tell it from the wedge, as for the cut above.
    TipFit fit = FitTip(problem, o.fit);
    if (best > k_first) {
      problem.v_cut = v_apex;
      TipFit cut = FitTip(problem, o.fit);
      if (cut.ok && (!fit.ok || fit.sse - cut.sse > o.apex_variances * correlated * cut.variance)) fit = std::move(cut);
    }
    estimate->se_mm = kNaN;
    if (!fit.ok) {
      estimate->failure = fit.failure;
    } else if (!(fit.apex.v >= v_lo && fit.apex.v < from) || !along_axis(fit.apex)) {
      estimate->failure = "the fitted apex lies outside the tip's window or aside of its axis";
    } else {
      apex = fit.apex;
      for (int i = 0; i < 3; ++i) {
        near_left.c[i] = fit.left[i];
        near_right.c[i] = fit.right[i];
      }
      estimate->fitted = true;
      estimate->se_mm = fit.apex_se_mm;
      estimate->misfit = fit.misfit;
      estimate->unseen.clear();  // the fit's covariance holds the sides'
      estimate->unseen_se_mm = kNaN;
    }
  }
  // The rounded points give way to the tip and the sides that meet there,
  // about one point per patch pixel. The outline is walked from a point
  // beyond the sides' start, so that the rounded points are one run.
  const std::size_t n = smoothed.size();
  std::size_t first = 0;
  while (first < n && smoothed[first].v < from) ++first;
  if (first == n) return smoothed;
  std::vector<Point2> sharp;
  bool placed = false;
  for (std::size_t j = 0; j < n; ++j) {
    const Point2& q = smoothed[(first + j) % n];
    if (q.v >= from) {
      sharp.push_back(q);
      continue;
    }
    if (placed) continue;
    placed = true;
    // The side the outline comes down: the one nearer the last point kept.
    const Point2& last = sharp.back();
    const bool left_first = std::abs(last.u - near_left.At(last.v)) < std::abs(last.u - near_right.At(last.v));
    const TipSide& down = left_first ? near_left : near_right;
    const TipSide& up = left_first ? near_right : near_left;
    // The sides the outline's points gave are what the rounded points
    // are not: where the pixels did not fit them, the apex alone.
    const double step = 1.0 / p.s;
    if (estimate->fitted) {
      for (double v = from - step; v > apex.v; v -= step) sharp.push_back({down.At(v), v});
    }
    sharp.push_back(apex);
    if (estimate->fitted) {
      for (double v = apex.v + step; v < from; v += step) sharp.push_back({up.At(v), v});
    }
  }
  if (placed && sharp.size() >= min_points) {
    smoothed = std::move(sharp);
  } else {
    *estimate = TipEstimate();
    estimate->failure = "too few outline points beside the tip";
  }
  return smoothed;
}

namespace {

// Patch pixels that are not the rear prong's (CV_8U, non-zero): the region
// the other prong's points and the chord across the notch's top bound,
// grown by the tip window's clearance (its ink blurred beyond its edge).
cv::Mat OtherProngMask(const Patch& p, const Blur& blur, const DwellPosition& dwell, const ProngCut& cut,
                       const TipOptions& o) {
  std::vector<cv::Point> polygon;
  polygon.reserve(cut.other.size() + 2);
  const auto add = [&](const Point2& q) {
    polygon.emplace_back(static_cast<int>(std::lround(p.Col(q.u + dwell.u_origin_mm))),
                         static_cast<int>(std::lround(p.Row(q.v + dwell.v_mm))));
  };
  add(cut.rear.back());
  for (const Point2& q : cut.other) add(q);
  add(cut.rear.front());
  cv::Mat mask = cv::Mat::zeros(p.r.size(), CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
  const int grow = std::max(1, static_cast<int>(std::ceil(o.clearance_blurs * blur.max_px)));
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
  return mask;
}

// `cut.rear` (the rear prong's end at index `rear`) with its rounded end
// given way to `apex` and the sides `inner` and `outer` (u as functions of
// v, frame mm), about one point per patch pixel, up to where the sides'
// traced points were taken from (`v_side_hi`), rejoined with the other
// prong (empty where that fails).
template <typename Inner, typename Outer>
std::vector<Point2> SharpenRearEnd(const Patch& p, const TipOptions& o, double sigma_mm, const TipProngs& prongs,
                                   const ProngCut& cut, std::size_t rear, const Inner& inner, const Outer& outer,
                                   const Point2& apex, double v_side_hi) {
  const std::vector<Point2>& run = cut.rear;
  const std::size_t n = run.size();
  const Point2 tip = prongs.rear;
  const double v_round = std::min(tip.v + o.rounding_blurs * sigma_mm, v_side_hi);
  std::size_t k_minus = 0, k_plus = 0;
  while (k_minus + 1 < n / 2 && run[(rear + n - k_minus - 1) % n].v < v_round) ++k_minus;
  while (k_plus + 1 < n / 2 && run[(rear + k_plus + 1) % n].v < v_round) ++k_plus;
  const auto minus_side = [&](double v) { return prongs.way < 0 ? inner(v) : outer(v); };
  const auto plus_side = [&](double v) { return prongs.way < 0 ? outer(v) : inner(v); };
  std::vector<Point2> sharp;
  const std::size_t kept = n - (k_minus + k_plus + 1);
  for (std::size_t k = 0; k < kept; ++k) sharp.push_back(run[(rear + k_plus + 1 + k) % n]);
  const double step = 1.0 / p.s;
  for (double v = sharp.back().v - step; v > apex.v; v -= step) sharp.push_back({minus_side(v), v});
  sharp.push_back(apex);
  const double v_back = sharp.front().v;
  for (double v = apex.v + step; v < v_back; v += step) sharp.push_back({plus_side(v), v});
  return RejoinOtherProng(sharp, cut);
}

}  // namespace

std::vector<Point2> ModelRearProng(const Patch& p, const StrokeBody& stroke_body, const Blur& blur, const Levels& levels,
                                   const DwellPosition& dwell, const TipProngs& prongs, const ProngCut& cut,
                                   const ExtractionOptions& options, TipEstimate* estimate) {
  *estimate = TipEstimate();
  const TipOptions& o = options.tip;
  const double su = blur.u_px / p.s, sv = blur.v_px / p.s, sigma_mm = std::max(su, sv);
  const double u_origin = dwell.u_origin_mm, v_ref = dwell.v_mm;
  const std::vector<Point2>& run = cut.rear;
  const Point2 tip = prongs.rear;
  const auto rear_at = std::find_if(run.begin(), run.end(), [&](const Point2& q) { return q.u == tip.u && q.v == tip.v; });
  if (!cut.ok || rear_at == run.end()) {
    estimate->failure = "the rear prong's end is not on its outline";
    return {};
  }
  const std::size_t n = run.size(), rear = static_cast<std::size_t>(rear_at - run.begin());
  // The sides to start from: a line u(v) through the traced points on
  // either side of the rear end, up to a blur below the notch's top (the
  // inner side the way round to the other prong, TipProngs::way; `run`
  // keeps the outline's order).
  const double v_side_hi = cut.notch_top_v - sigma_mm;
  double side_line[2][2];  // [inner, outer][offset at tip.v, slope]
  for (int s_i = 0; s_i < 2; ++s_i) {
    const int way = s_i == 0 ? prongs.way : -prongs.way;
    double s1 = 0, sx = 0, sxx = 0, sy = 0, sxy = 0;
    for (std::size_t k = 1; k < n; ++k) {
      const Point2& q = run[(way > 0 ? rear + k : rear + n - k) % n];
      if (q.v > v_side_hi) break;
      const double x = q.v - tip.v;
      s1 += 1;
      sx += x;
      sxx += x * x;
      sy += q.u;
      sxy += x * q.u;
    }
    if (!Solve2(s1, sx, sxx, sy, sxy, &side_line[s_i][0], &side_line[s_i][1])) {
      estimate->failure = "too few outline points on the rear prong's sides";
      return {};
    }
  }
  const double x_hi = v_side_hi - tip.v;
  const int inner_is_left = side_line[0][0] + side_line[0][1] * x_hi < side_line[1][0] + side_line[1][1] * x_hi ? 1 : 0;
  const double* left_line = side_line[inner_is_left ? 0 : 1];
  const double* right_line = side_line[inner_is_left ? 1 : 0];
  // The pixels: from below the tip to two blurs below the notch's top
  // (beyond, the other prong's ink the wedge has no side for), between
  // the sides widened as the tip's window is, clear of the body and of
  // the other prong.
  const double v_lo = WindowBottom(o, tip.v, sigma_mm);
  const double v_hi = cut.notch_top_v - kProngTopClearanceBlurs * sigma_mm;
  if (!(v_hi > tip.v)) {
    estimate->failure = "the notch too shallow for the rear prong's pixels";
    return {};
  }
  const double widen = WindowWidening(o, su);
  const double u_lo = std::min(left_line[0] + left_line[1] * (v_lo - tip.v), left_line[0] + left_line[1] * x_hi) - widen;
  const double u_hi = std::max(right_line[0] + right_line[1] * (v_lo - tip.v), right_line[0] + right_line[1] * x_hi) + widen;
  const cv::Mat other_prong = OtherProngMask(p, blur, dwell, cut, o);
  TipFitProblem problem;
  problem.v0 = tip.v;
  problem.left[0] = left_line[0];
  problem.left[1] = left_line[1];
  problem.right[0] = right_line[0];
  problem.right[1] = right_line[1];
  problem.v_cut = kFarBelow;
  problem.blur_u_mm = su;
  problem.blur_v_mm = sv;
  problem.noise = levels.pixel_noise;
  problem.correlated = std::max(1.0, 2.0 * std::numbers::pi * blur.u_px * blur.v_px);
  ForWindowPixels(p, stroke_body, blur, dwell, o, u_lo, u_hi, v_lo, v_hi, other_prong, [&](int r, int c) {
    problem.pixels.push_back({p.U(c) - u_origin, p.V(r) - v_ref, p.r.at<float>(r, c)});
  });
  // A sharp wedge first; a blunt end (cut at the traced end) where the
  // pixels tell it from the wedge, as for the tip's own model.
  TipFit fit = FitTip(problem, o.fit);
  problem.v_cut = tip.v;
  TipFit cut_fit = FitTip(problem, o.fit);
  if (cut_fit.ok && (!fit.ok || fit.sse - cut_fit.sse > o.apex_variances * problem.correlated * cut_fit.variance)) {
    fit = std::move(cut_fit);
  }
  if (!fit.ok) {
    estimate->failure = "the rear prong's pixels: " + fit.failure;
    return {};
  }
  // The blur rounds the end by a few sigmas at most: an apex further from
  // the traced end is no end of this prong.
  const double moved = std::hypot(fit.apex.u - tip.u, fit.apex.v - tip.v);
  if (!(moved <= o.rows_below_blurs * sigma_mm + o.rows_below_mm)) {
    estimate->failure = "the rear prong's fitted apex lies " + Figure(moved) + " mm from its traced end";
    return {};
  }
  estimate->fitted = true;
  estimate->point = true;
  estimate->se_mm = std::hypot(fit.apex_se_mm, fit.apex_u_se_mm);
  estimate->misfit = fit.misfit;
  const double* inner = inner_is_left ? fit.left : fit.right;
  const double* outer = inner_is_left ? fit.right : fit.left;
  const auto quadratic = [&](const double* c) {
    return [c, &tip](double v) {
      const double x = v - tip.v;
      return c[0] + c[1] * x + c[2] * x * x;
    };
  };
  std::vector<Point2> rejoined =
      SharpenRearEnd(p, o, sigma_mm, prongs, cut, rear, quadratic(inner), quadratic(outer), fit.apex, v_side_hi);
  if (rejoined.empty()) {
    *estimate = TipEstimate();
    estimate->failure = "the notch's top given way to the rear prong's end";
  }
  return rejoined;
}

std::vector<Point2> ModelSplitTip(const Patch& p, const StrokeBody& stroke_body, const Blur& blur, const Levels& levels,
                                  const DwellPosition& dwell, const std::vector<Point2>& outline, const TipProngs& prongs,
                                  const ProngCut& cut, const ExtractionOptions& options, TipEstimate* estimate) {
  *estimate = TipEstimate();
  const TipOptions& o = options.tip;
  const double su = blur.u_px / p.s, sv = blur.v_px / p.s, sigma_mm = std::max(su, sv);
  const std::vector<Point2>& run = cut.rear;
  const Point2 tip = prongs.rear;
  const auto rear_at = std::find_if(run.begin(), run.end(), [&](const Point2& q) { return q.u == tip.u && q.v == tip.v; });
  const std::size_t n = outline.size();
  if (!cut.ok || rear_at == run.end() || prongs.rear_index >= n || prongs.other_index >= n || prongs.notch_index >= n) {
    estimate->failure = "the split tip's prongs are not on its outline";
    return {};
  }
  // The prongs to start from: each ending at its traced end, its side of
  // the notch the line to the notch's top, its width reaching the
  // outline's point where it comes level with the notch's top walking away
  // from the notch.
  const Point2 top = outline[prongs.notch_index];
  const auto level_with_top = [&](std::size_t from, int way) {
    for (std::size_t k = 1; k < n; ++k) {
      const Point2& q = outline[(way > 0 ? from + k : from + n - k) % n];
      if (q.v >= top.v) return q;
    }
    return outline[from];
  };
  const Point2 other = prongs.other;
  const Point2 rear_outer = level_with_top(prongs.rear_index, -prongs.way);
  const Point2 other_outer = level_with_top(prongs.other_index, prongs.way);
  if (!(top.v > other.v && top.v > tip.v && rear_outer.v > tip.v && other_outer.v > other.v)) {
    estimate->failure = "the split tip's traced sides do not rise from its prongs' ends";
    return {};
  }
  const bool rear_is_left = tip.u < other.u;
  const auto start_prong = [&](const Point2& end, const Point2& outer, double exponent) {
    SplitTipProng prong;
    prong.end = end;
    prong.slope = (top.u - end.u) / (top.v - end.v);
    prong.exponent = exponent;
    prong.width = std::abs(outer.u - prong.NotchAt(outer.v)) / std::pow(outer.v - end.v, exponent);
    return prong;
  };
  SplitTipFitProblem problem;
  problem.v0 = tip.v;
  problem.rear_is_left = rear_is_left;
  problem.blur_u_mm = su;
  problem.blur_v_mm = sv;
  problem.noise = levels.pixel_noise;
  problem.correlated = std::max(1.0, 2.0 * std::numbers::pi * blur.u_px * blur.v_px);
  const int rear = rear_is_left ? kLeftProng : kRightProng;
  // The pixels: from below the rear end to beyond the notch's top (where
  // the prongs' union is one region between the outer sides), between the
  // outer sides widened as the tip's window is, clear of the body.
  const double v_lo = WindowBottom(o, tip.v, sigma_mm);
  const double v_hi = top.v + kSplitTopReachBlurs * sigma_mm;
  const double widen = WindowWidening(o, su);
  {
    const SplitTipProng rear_prong = start_prong(tip, rear_outer, 1.0), other_prong = start_prong(other, other_outer, 1.0);
    const SplitTipProng& left = rear_is_left ? rear_prong : other_prong;
    const SplitTipProng& right = rear_is_left ? other_prong : rear_prong;
    const double u_lo = std::min(left.end.u, left.OuterAt(v_hi, -1.0)) - widen;
    const double u_hi = std::max(right.end.u, right.OuterAt(v_hi, 1.0)) + widen;
    ForWindowPixels(p, stroke_body, blur, dwell, o, u_lo, u_hi, v_lo, v_hi, cv::Mat(), [&](int r, int c) {
      problem.pixels.push_back({p.U(c) - dwell.u_origin_mm, p.V(r) - dwell.v_mm, p.r.at<float>(r, c)});
    });
  }
  // From each start, the fit that explains the pixels best.
  SplitTipFit fit;
  for (const double exponent : kProngStartExponents) {
    problem.prongs[rear] = start_prong(tip, rear_outer, exponent);
    problem.prongs[1 - rear] = start_prong(other, other_outer, exponent);
    SplitTipFit tried = FitSplitTip(problem, o.fit);
    if (tried.ok && (!fit.ok || tried.sse < fit.sse)) fit = std::move(tried);
    if (!fit.ok && fit.failure.empty()) fit.failure = tried.failure;
  }
  if (!fit.ok) {
    estimate->failure = "the split tip's pixels: " + fit.failure;
    return {};
  }
  // The blur rounds the end by a few sigmas at most: an end further from
  // the traced one is no end of this prong.
  const double moved = std::hypot(fit.rear_apex.u - tip.u, fit.rear_apex.v - tip.v);
  if (!(moved <= o.rows_below_blurs * sigma_mm + o.rows_below_mm)) {
    estimate->failure = "the split tip's fitted rear end lies " + Figure(moved) + " mm from its traced end";
    return {};
  }
  estimate->fitted = true;
  estimate->point = true;
  estimate->se_mm = std::hypot(fit.apex_se_mm, fit.apex_u_se_mm);
  estimate->misfit = fit.misfit;
  const SplitTipProng& prong = fit.prongs[rear];
  const double outward = rear_is_left ? -1.0 : 1.0;
  std::vector<Point2> rejoined = SharpenRearEnd(
      p, o, sigma_mm, prongs, cut, static_cast<std::size_t>(rear_at - run.begin()),
      [&](double v) { return prong.NotchAt(v); }, [&](double v) { return prong.OuterAt(v, outward); }, fit.rear_apex,
      top.v - sigma_mm);
  if (rejoined.empty()) {
    *estimate = TipEstimate();
    estimate->failure = "the notch's top given way to the rear prong's end";
  }
  return rejoined;
}

Point2 FitBottom(const std::vector<Point2>& smoothed, const Patch& p, const Blur& blur, const TipOptions& o) {
  const auto lowest = Rearmost(smoothed);
  const auto highest = Foremost(smoothed);
  Point2 bottom = *highest;
  const double depth = std::max(o.bottom_depth_mm, blur.v_px / p.s);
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
  if (n_front >= o.bottom_min_points && cv::determinant(a) > kMinDeterminant) {
    const cv::Vec3d c = a.solve(b, cv::DECOMP_CHOLESKY);
    if (c[2] < 0) {
      const double x = -c[1] / (2 * c[2]);
      if (std::abs(x) < o.bottom_max_shift_fraction * std::max(o.bottom_min_length_mm, (*highest).v - (*lowest).v)) {
        bottom = {highest->u + x, c[0] + c[1] * x + c[2] * x * x};
      }
    }
  }
  return bottom;
}

FootprintShape ShapeFootprint(const Patch& p, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                              const Levels& levels, const DwellPosition& dwell, const std::vector<Point2>& outline,
                              const ExtractionOptions& options, FlagCollector* flags) {
  FootprintShape out;
  // A split tip: vertex 1 is the rear prong's end, and where the two
  // prongs' ends are not told apart along the axis it may be either,
  // however the tip's model below places it (checked with the footprint,
  // checks.h: no model of the pixels answers which prong it is).
  const TipProngOptions& prong_options = options.tip.prongs;
  const double blur_sigma_mm = blur.max_px / p.s;
  const TipProngs prongs =
      FindTipProngs(outline, ProngNotchTolerance(levels.edge_se_mm, blur_sigma_mm, prong_options),
                    prong_options.back_fraction);
  out.prongs = prongs;
  out.prong_lead_tolerance_mm = ProngLeadTolerance(levels.edge_se_mm, blur_sigma_mm, prong_options);
  out.prongs_ambiguous = ProngsAmbiguous(prongs, out.prong_lead_tolerance_mm, prong_options);
  TipEstimate tip;
  // Where the prongs' ends are told apart, vertex 1 is the rear prong's
  // end: its own wedge's apex, taken where that wedge explains the prong's
  // pixels (its misfit as the refinement's verdict asks of a tip) and
  // places the end within TipOptions::max_apex_se_mm. Else the tip model
  // of the whole back, as for any tip (and its flags).
  // Prongs closer together than TipProngOptions::ambiguous_apart_mm are one
  // tip for the vertices (either end will do): the whole back's model.
  const bool prongs_apart = prongs.split && !out.prongs_ambiguous && prongs.apart_mm > prong_options.ambiguous_apart_mm;
  const ProngCut cut = prongs_apart ? CutOffOtherProng(outline, prongs) : ProngCut();
  TipEstimate prong_tip;
  if (cut.ok) {
    std::vector<Point2> modelled = ModelRearProng(p, body, blur, levels, dwell, prongs, cut, options, &prong_tip);
    if (!modelled.empty() && prong_tip.se_mm <= options.tip.max_apex_se_mm &&
        prong_tip.misfit <= options.verdict.max_misfit) {
      out.outline = std::move(modelled);
      out.rear_prong_modelled = true;
      tip = prong_tip;
    } else {
      // The notch too shallow for the rear prong's wedge alone (the other
      // prong's ink blurred across it): the whole split tip's model.
      modelled = ModelSplitTip(p, body, blur, levels, dwell, outline, prongs, cut, options, &prong_tip);
      if (!modelled.empty() && prong_tip.se_mm <= options.tip.max_apex_se_mm &&
          prong_tip.misfit <= options.tip.split_tip_max_misfit) {
        out.outline = std::move(modelled);
        out.rear_prong_modelled = out.split_tip_modelled = true;
        tip = prong_tip;
      }
    }
  }
  if (!out.rear_prong_modelled) out.outline = ModelTip(p, body, blur, levels, dwell, outline, options, flags, &tip);
  // Prongs told apart, further apart than a vertex's tolerance, whose
  // rear end neither prong model placed: the whole back's tip is no model
  // of a split tip (it may lie in the notch, or at the other prong's end).
  if (cut.ok && !out.rear_prong_modelled) {
    flags->Raise(kFlagIrregularOutline, "a split tip whose prongs' ends lie " + Figure(prongs.apart_mm) +
                                            " mm apart, its rear end placed by no model of its prongs (" +
                                            (prong_tip.failure.empty() ? "the whole split tip's model places it to " + Figure(prong_tip.se_mm) +
                                                                                 " mm, misfit " + Figure(prong_tip.misfit)
                                                                           : prong_tip.failure) +
                                            "): vertex 1 the whole back's tip");
  }
  out.tip_se_mm = tip.se_mm;
  out.tip_misfit = tip.misfit;
  out.tip_is_point = tip.point;
  // What is given unflagged must be trustworthy: a tip its own pixels
  // place only loosely, or do not explain, is flagged, however the rest
  // of the outline looks.
  // A tip no model placed is the outline's rearmost point, unchecked: on a
  // split tip whose prongs the outline did not part (a faint or flared
  // prong, the notch bridged) it may be the wrong prong's end.
  if (!(tip.se_mm >= 0.0)) {
    flags->Raise(kFlagIrregularOutline, "no model placed the tip (" +
                                            (tip.failure.empty() ? std::string("its sides not fitted") : tip.failure) +
                                            "): vertex 1 the outline's rearmost point");
  }
  if (tip.fitted && tip.se_mm > options.tip.max_apex_se_mm) {
    flags->Raise(kFlagIrregularOutline, "the tip's pixels place it to " + Figure(tip.se_mm) + " mm (standard error)");
  }
  // A tip its pixels did not place, the outline's sides only loosely: no
  // model of uniform ink answers it (the refinement's tip, moving along
  // its bisector, sees a lighter end as the cut does).
  out.tip_unseen = !tip.unseen.empty() && !(tip.unseen_se_mm <= options.tip.max_apex_se_mm);
  if (out.tip_unseen) {
    out.tip_unseen_narrow = tip.narrow_cut;
    out.tip_doubt = "the tip's pixels do not place it (" + tip.unseen + "): the sides place it to " +
                    Figure(tip.unseen_se_mm) + " mm (standard error)";
    if (!tip.narrow_cut) flags->Raise(kFlagIrregularOutline, out.tip_doubt);
  }
  if (options.refine) {
    RefinedOutline refined =
        RefineOutline(p, body, sides, blur, dwell, std::move(out.outline), options.refinement, options.verdict);
    out.outline = std::move(refined.outline);
    out.refined = refined.ok;
    out.verdict = refined.verdict;
    if (refined.ok) out.tip_se_mm = refined.verdict.tip_normal_se_mm;
  }
  const Point2 bottom = FitBottom(out.outline, p, blur, options.tip);
  const std::optional<FootprintVertices> vertices = ConstructVertices(out.outline, *Rearmost(out.outline), bottom);
  if (!vertices) {
    flags->Missing(kFlagIrregularOutline, "the 8-vertex construction failed on the outline");
    return out;
  }
  out.vertices = *vertices;
  if (options.tip.ink.enabled) {
    out.tip_ink = MeasureTipInk(p, body, blur, levels, dwell, out.outline, out.vertices[0], options.tip.ink);
    CheckTipInk(out.tip_ink, options.tip.ink, flags);
  }
  return out;
}

}  // namespace brushlab::extraction
