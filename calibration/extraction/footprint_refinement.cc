#include "calibration/extraction/footprint_refinement.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "calibration/extraction/polygon_coverage.h"
#include "datasets/error.h"
#include "datasets/statistics.h"

namespace brushlab {
namespace {

// Outline samples per patch pixel of its length (the shape derivative's
// quadrature, and the rendered polygon).
constexpr double kSamplesPerPx = 2.0;
// Finest resolution at which the initial outline's normals are taken, mm
// (over a shorter stretch, the pixel noise of the outline turns them).
constexpr double kNormalSpanMm = 0.12;
// Step of the finite difference of the blur's log scale.
constexpr double kBlurStep = 0.05;
// Largest displacement change per iteration, patch px (the model is
// linearised over about a blur's width).
constexpr double kMaxStepPx = 1.5;
// Most Jacobian entries of one pixel from the outline's knots and the body's
// sides (a pixel sees the knots within a few blur sigmas).
constexpr int kMaxSparse = 40;
// A photo pixel's noise is shared with its neighbours by demosaicing and
// JPEG: about this many photo pixels move together.
constexpr double kNoiseCorrelationPhotoPx = 2.0;
// A pixel is wholly on paper (or wholly in ink) where the blurred coverage
// of the stroke's ink is under this (over 1 - this): its residual is that
// ink's noise alone, no edge's. A scale needs at least this many of them.
constexpr float kPureCoverage = 0.02f;
constexpr std::size_t kMinNoisePixels = 30;
// Knots are this finely spaced within this arc length of the tip, mm, and
// no finer than this many blur sigmas.
constexpr double kTipKnotSpacingMm = 0.08;
constexpr double kTipKnotSpacingSigmas = 0.6;
constexpr double kTipKnotZoneMm = 0.5;
// How much looser the smoothness prior is in that zone.
constexpr double kTipSmoothnessRelief = 4.0;
// The tip's extension along its axis moves the outline within this arc
// length of the tip, fading linearly, mm, and at least this many blur
// sigmas (the stretch the blur rounds, and the wedge's sides beyond).
constexpr double kTipBlendMm = 0.75;
constexpr double kTipBlendSigmas = 6.0;
// A pixel is well inside an ink (for its local level) where the blurred
// model gives that ink this share of it.
constexpr float kPlateauShare = 0.97f;
// And this far from the footprint's outline, mm or blur sigmas.
constexpr double kPlateauMarginMm = 0.25;
constexpr double kPlateauMarginSigmas = 3.0;
// Weight of an ink's median in its local level, in pixels' worth (where the
// ink's own pixels are few nearby).
constexpr double kFieldPrior = 0.05;
// Passes of local levels (from the pixels well inside each ink, then from
// the band's residuals), each followed by the fit.
constexpr int kLevelPasses = 3;
// Prior standard deviations of the blur's and the halo length's log scales.
constexpr double kBlurLogSd = 0.7;
constexpr double kHaloLogSd = 1.5;
// The halo's length scale stays within these, mm (shorter, it would stand
// in for the edge's own profile).
constexpr double kMinHaloMm = 0.06, kMaxHaloMm = 1.0;

double Phi(double z) { return 0.5 * std::erfc(-z * 0.70710678118654752); }

// A separable kernel: the Gaussian integrated over each pixel (a smooth
// function of sigma even below a pixel).
cv::Mat PixelGaussian(double sigma) {
  const int radius = std::max(1, static_cast<int>(std::ceil(4.0 * sigma + 0.5)));
  cv::Mat k(2 * radius + 1, 1, CV_32F);
  double sum = 0.0;
  for (int i = -radius; i <= radius; ++i) {
    const double w = Phi((i + 0.5) / sigma) - Phi((i - 0.5) / sigma);
    k.at<float>(i + radius) = static_cast<float>(w);
    sum += w;
  }
  k /= sum;
  return k;
}

void Blur(const cv::Mat& in, double sigma_col, double sigma_row, cv::Mat* out) {
  cv::sepFilter2D(in, *out, CV_32F, PixelGaussian(sigma_col), PixelGaussian(sigma_row),
                  cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
}

// ------------------------------------------------------------ the outline --

// The initial outline resampled evenly from its tip, its outward normals and
// the knots its displacement is interpolated between.
struct OutlineGeometry {
  std::vector<cv::Point2d> points;   // window px, points[0] = the tip
  std::vector<cv::Point2d> normals;  // outward, unit
  std::vector<int> knot;             // per point: the knot before it
  std::vector<double> weight;        // per point: the weight of the knot after it
  // The tip's axis (outward) and, per point, how much of the tip's
  // extension along it the point follows.
  cv::Point2d axis;
  std::vector<double> tip_weight;
  // Knots' arc positions from the tip, px, ascending (knot 0 at the tip).
  std::vector<double> knot_at;
  int knots = 0;
  double length_px = 0.0;
};

bool PrepareOutline(const std::vector<cv::Point2d>& outline, std::size_t tip, double px_per_mm,
                    double knot_spacing_px, double tip_spacing_px, int max_knots, double tip_blend_px,
                    OutlineGeometry* g, std::string* why) {
  const std::size_t n = outline.size();
  if (n < 8 || tip >= n) {
    *why = "an outline of fewer than 8 points";
    return false;
  }
  // From the tip round.
  std::vector<cv::Point2d> ring(n);
  for (std::size_t i = 0; i < n; ++i) ring[i] = outline[(tip + i) % n];
  std::vector<double> at(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) at[i + 1] = at[i] + cv::norm(ring[(i + 1) % n] - ring[i]);
  const double length = at[n];
  if (!(length > 8.0)) {
    *why = "an outline shorter than 8 px";
    return false;
  }
  const int m = std::max(64, static_cast<int>(std::lround(length * kSamplesPerPx)));
  g->points.resize(static_cast<std::size_t>(m));
  std::size_t seg = 0;
  for (int i = 0; i < m; ++i) {
    const double s = length * i / m;
    while (seg + 1 < n && at[seg + 1] < s) ++seg;
    const double span = at[seg + 1] - at[seg];
    const double t = span > 0 ? (s - at[seg]) / span : 0.0;
    g->points[static_cast<std::size_t>(i)] = ring[seg] + (ring[(seg + 1) % n] - ring[seg]) * t;
  }
  g->length_px = length;
  // Orientation: the right-hand normal is outward for a positive area.
  double area = 0.0;
  for (int i = 0; i < m; ++i) {
    const cv::Point2d& a = g->points[static_cast<std::size_t>(i)];
    const cv::Point2d& b = g->points[static_cast<std::size_t>((i + 1) % m)];
    area += a.x * b.y - b.x * a.y;
  }
  const double sign = area > 0 ? 1.0 : -1.0;
  const int k = std::max(1, static_cast<int>(std::lround(kNormalSpanMm * px_per_mm * kSamplesPerPx)));
  g->normals.resize(static_cast<std::size_t>(m));
  const auto p = [&](int i) { return g->points[static_cast<std::size_t>(((i % m) + m) % m)]; };
  for (int i = 1; i < m; ++i) {
    // Not across the tip: its corner would turn the sides' normals.
    const int a = std::max(0, i - k), b = std::min(m, i + k);
    const cv::Point2d t = p(b) - p(a);
    const double norm = cv::norm(t);
    g->normals[static_cast<std::size_t>(i)] =
        norm > 1e-12 ? cv::Point2d(t.y, -t.x) * (sign / norm) : cv::Point2d(0, 0);
  }
  {
    cv::Point2d e1 = p(k) - p(0), e2 = p(m - k) - p(0);
    e1 *= 1.0 / std::max(1e-12, cv::norm(e1));
    e2 *= 1.0 / std::max(1e-12, cv::norm(e2));
    cv::Point2d bisector = -(e1 + e2);
    const double norm = cv::norm(bisector);
    if (norm > 1e-6) {
      g->normals[0] = bisector * (1.0 / norm);
    } else {
      const cv::Point2d t = p(1) - p(m - 1);
      g->normals[0] = cv::Point2d(t.y, -t.x) * (sign / std::max(1e-12, cv::norm(t)));
    }
  }
  g->axis = g->normals[0];
  g->tip_weight.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    const double from_tip = length * std::min(i, m - i) / m;
    g->tip_weight[static_cast<std::size_t>(i)] = std::max(0.0, 1.0 - from_tip / tip_blend_px);
  }
  // Knots: finely spaced near the tip (its corner and the blur's rounding
  // need the detail), evenly elsewhere.
  {
    const double spacing = std::max(knot_spacing_px, length / max_knots);
    const double fine = std::min(tip_spacing_px, spacing);
    const double zone = std::min(0.25 * length, std::max(kTipKnotZoneMm * px_per_mm, 2.0 * fine));
    std::vector<double>& at = g->knot_at;
    at.clear();
    const int n_fine = std::max(1, static_cast<int>(std::lround(zone / fine)));
    for (int i = 0; i < n_fine; ++i) at.push_back(zone * i / n_fine);
    const int n_mid = std::max(2, static_cast<int>(std::lround((length - 2.0 * zone) / spacing)));
    for (int i = 0; i < n_mid; ++i) at.push_back(zone + (length - 2.0 * zone) * i / n_mid);
    for (int i = 0; i < n_fine; ++i) at.push_back(length - zone + zone * i / n_fine);
    g->knots = static_cast<int>(at.size());
  }
  g->knot.resize(static_cast<std::size_t>(m));
  g->weight.resize(static_cast<std::size_t>(m));
  int kk = 0;
  for (int i = 0; i < m; ++i) {
    const double a = length * i / m;
    while (kk + 1 < g->knots && g->knot_at[static_cast<std::size_t>(kk + 1)] <= a) ++kk;
    const double next = kk + 1 < g->knots ? g->knot_at[static_cast<std::size_t>(kk + 1)] : length;
    g->knot[static_cast<std::size_t>(i)] = kk;
    g->weight[static_cast<std::size_t>(i)] = (a - g->knot_at[static_cast<std::size_t>(kk)]) /
                                             (next - g->knot_at[static_cast<std::size_t>(kk)]);
  }
  return true;
}

// ------------------------------------------------------------ the window --

// The part of the patch the model is rendered in, and the band of pixels it
// is fitted to.
struct FitWindow {
  int col0 = 0, row0 = 0, cols = 0, rows = 0;
  std::vector<cv::Point> pixels;  // window coordinates
  std::vector<float> observed;
  std::vector<float> u_mm, v_mm;  // from the window's centre (the level fields)
  cv::Mat band_index;             // CV_32S, -1 outside the band
};

bool MakeWindow(const RefinementProblem& problem, const std::vector<cv::Point2d>& outline,
                double band_px, double margin_px, FitWindow* w, std::string* why) {
  double x_lo = 1e18, x_hi = -1e18, y_lo = 1e18, y_hi = -1e18;
  for (const cv::Point2d& q : outline) {
    x_lo = std::min(x_lo, q.x);
    x_hi = std::max(x_hi, q.x);
    y_lo = std::min(y_lo, q.y);
    y_hi = std::max(y_hi, q.y);
  }
  const cv::Mat& r = problem.reflectance;
  w->col0 = std::max(0, static_cast<int>(std::floor(x_lo - margin_px)));
  w->row0 = std::max(0, static_cast<int>(std::floor(y_lo - margin_px)));
  const int col1 = std::min(r.cols, static_cast<int>(std::ceil(x_hi + margin_px)) + 1);
  const int row1 = std::min(r.rows, static_cast<int>(std::ceil(y_hi + margin_px)) + 1);
  w->cols = col1 - w->col0;
  w->rows = row1 - w->row0;
  if (w->cols < 8 || w->rows < 8) {
    *why = "the footprint lies outside its patch";
    return false;
  }
  // Distance of each pixel from the outline (drawn as a polyline).
  cv::Mat line(w->rows, w->cols, CV_8U, cv::Scalar(255));
  std::vector<cv::Point> drawn;
  constexpr int kShift = 4;
  for (const cv::Point2d& q : outline) {
    drawn.emplace_back(static_cast<int>(std::lround((q.x - w->col0) * (1 << kShift))),
                       static_cast<int>(std::lround((q.y - w->row0) * (1 << kShift))));
  }
  cv::polylines(line, std::vector<std::vector<cv::Point>>{drawn}, true, cv::Scalar(0), 1, cv::LINE_8,
                kShift);
  cv::Mat distance;
  cv::distanceTransform(line, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  w->band_index = cv::Mat(w->rows, w->cols, CV_32S, cv::Scalar(-1));
  const double cx = 0.5 * (w->cols - 1), cy = 0.5 * (w->rows - 1);
  for (int y = 0; y < w->rows; ++y) {
    const float* d = distance.ptr<float>(y);
    const float* in = r.ptr<float>(y + w->row0) + w->col0;
    const std::uint8_t* usable =
        problem.usable.empty() ? nullptr : problem.usable.ptr<std::uint8_t>(y + w->row0) + w->col0;
    int* index = w->band_index.ptr<int>(y);
    for (int x = 0; x < w->cols; ++x) {
      if (d[x] > band_px || !std::isfinite(in[x]) || (usable && !usable[x])) continue;
      index[x] = static_cast<int>(w->pixels.size());
      w->pixels.emplace_back(x, y);
      w->observed.push_back(in[x]);
      w->u_mm.push_back(static_cast<float>((x - cx) / problem.px_per_mm));
      w->v_mm.push_back(static_cast<float>((y - cy) / problem.px_per_mm));
    }
  }
  if (w->pixels.size() < 100) {
    *why = "too few usable pixels around the outline";
    return false;
  }
  return true;
}

// ------------------------------------------------------------- the model --

// Parameters: the knots' displacements (px), the tip's extension and the
// body sides' shifts (px), the blur's log scale, the halo length's log (mm),
// and the levels: offsets of the paper's, the body's and the footprint's
// from their local fields, and the halo's amplitude.
enum Level { kPaper = 0, kBody, kFoot, kHalo, kLevels };

// The inks' local levels over the window (CV_32F each), from the pixels
// well inside each (normalised convolution): the ink's slow unevenness and
// the paper's texture, so that they do not bend the edges.
struct LevelFields {
  cv::Mat paper, body, foot;
};

struct Parameters {
  std::vector<double> displacement;
  double tip_extension = 0.0;
  double left_shift = 0.0, right_shift = 0.0;
  double log_blur = 0.0;
  double log_halo_mm = 0.0;
  std::array<double, kLevels> level{};
};

// The model rendered over the window at some parameters.
struct Rendered {
  std::vector<cv::Point2d> outline;  // window px
  // Where the body's band ends on each side: the row of F's outermost point
  // on that side (a lopsided footprint's two sides peak at different rows,
  // and the sweep behind it runs straight back from each).
  double left_end_row = 0.0, right_end_row = 0.0;
  double left_end_col = 0.0, right_end_col = 0.0;
  // The band's end row at column x: the chord between the two ends (it
  // lies inside F).
  double EndRowAt(double x) const {
    if (!(right_end_col > left_end_col)) return std::max(left_end_row, right_end_row);
    const double f = std::clamp((x - left_end_col) / (right_end_col - left_end_col), 0.0, 1.0);
    return left_end_row + f * (right_end_row - left_end_row);
  }
  cv::Mat foot, ink;                 // blurred coverage of F and of I
  cv::Mat halo;                      // blurred halo field (empty without)
  cv::Mat halo_by_length;            // blurred d/lambda * halo field, for its derivative
  double sigma_col = 1.0, sigma_row = 1.0;
};

class FootprintModel {
 public:
  FootprintModel(const RefinementProblem& problem, const RefinementOptions& options,
                 const OutlineGeometry& geometry, const FitWindow& window)
      : problem_(problem), options_(options), geometry_(geometry), window_(window) {}

  void SetFields(LevelFields fields) { fields_ = std::move(fields); }

  BodySide Left(const Parameters& p) const { return Shifted(problem_.left, p.left_shift); }
  BodySide Right(const Parameters& p) const { return Shifted(problem_.right, p.right_shift); }

  bool InStrip(const Parameters& p, const Rendered& r, const cv::Point2d& q) const {
    if (!problem_.has_body || q.y > r.EndRowAt(q.x)) return false;
    return q.x >= Left(p).ColumnAt(q.y) && q.x <= Right(p).ColumnAt(q.y);
  }

  Rendered Render(const Parameters& p, bool derivatives) const {
    Rendered r;
    const std::size_t m = geometry_.points.size();
    r.outline.resize(m);
    for (std::size_t i = 0; i < m; ++i) {
      r.outline[i] = geometry_.points[i] + geometry_.normals[i] * Displacement(p, i) +
                     geometry_.axis * (p.tip_extension * geometry_.tip_weight[i]);
    }
    r.sigma_col = std::max(options_.min_blur_px, problem_.blur_col_px * std::exp(p.log_blur));
    r.sigma_row = std::max(options_.min_blur_px, problem_.blur_row_px * std::exp(p.log_blur));
    cv::Mat foot = cv::Mat::zeros(window_.rows, window_.cols, CV_32F);
    AddPolygonCoverage(r.outline, &foot);
    // Where the body's band ends on each side.
    {
      // Each side's outermost point (where F runs along the body's side,
      // wherever on that stretch: the band's end and F then bound the
      // same ink).
      r.left_end_col = 1e18;
      r.right_end_col = -1e18;
      for (const cv::Point2d& q : r.outline) {
        if (q.x < r.left_end_col) {
          r.left_end_col = q.x;
          r.left_end_row = q.y;
        }
        if (q.x > r.right_end_col) {
          r.right_end_col = q.x;
          r.right_end_row = q.y;
        }
      }
    }
    cv::Mat ink = foot.clone();
    if (problem_.has_body) {
      const BodySide left = Left(p), right = Right(p);
      const double top = -2.0;
      const std::vector<cv::Point2d> band = {{left.ColumnAt(top), top},
                                             {left.ColumnAt(r.left_end_row), r.left_end_row},
                                             {right.ColumnAt(r.right_end_row), r.right_end_row},
                                             {right.ColumnAt(top), top}};
      cv::Mat body = cv::Mat::zeros(window_.rows, window_.cols, CV_32F);
      AddPolygonCoverage(band, &body);
      cv::max(ink, body, ink);
    }
    Blur(foot, r.sigma_col, r.sigma_row, &r.foot);
    Blur(ink, r.sigma_col, r.sigma_row, &r.ink);
    if (options_.fit_halo) {
      // Distance of the paper from the ink, px, from the ink's half-covered
      // edge; the uncovered part of a pixel carries the halo.
      cv::Mat paper = ink < 0.5f;
      cv::Mat distance;
      cv::distanceTransform(paper, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
      const double length_px = std::exp(p.log_halo_mm) * problem_.px_per_mm;
      cv::Mat field(window_.rows, window_.cols, CV_32F), by_length(window_.rows, window_.cols, CV_32F);
      for (int y = 0; y < window_.rows; ++y) {
        const float* c = ink.ptr<float>(y);
        const float* d = distance.ptr<float>(y);
        float* f = field.ptr<float>(y);
        float* b = by_length.ptr<float>(y);
        for (int x = 0; x < window_.cols; ++x) {
          const double edge = c[x] >= 0.5f ? 0.0 : std::max(0.0, d[x] - 0.5);
          const double e = (1.0 - c[x]) * std::exp(-edge / length_px);
          f[x] = static_cast<float>(e);
          b[x] = static_cast<float>(e * edge / length_px);
        }
      }
      Blur(field, r.sigma_col, r.sigma_row, &r.halo);
      if (derivatives) Blur(by_length, r.sigma_col, r.sigma_row, &r.halo_by_length);
    }
    return r;
  }

  // The level columns of band pixel j: what each level offset multiplies.
  std::array<double, kLevels> Columns(const Rendered& r, std::size_t j) const {
    const cv::Point& q = window_.pixels[j];
    const double f = r.foot.at<float>(q.y, q.x), i = r.ink.at<float>(q.y, q.x);
    const double h = r.halo.empty() ? 0.0 : r.halo.at<float>(q.y, q.x);
    return {1.0 - i, i - f, f, -h};
  }

  double Predict(const Parameters& p, const Rendered& r, std::size_t j) const {
    const auto x = Columns(r, j);
    const cv::Point& q = window_.pixels[j];
    return Field(fields_.paper, q) * x[kPaper] + Field(fields_.body, q) * x[kBody] +
           Field(fields_.foot, q) * x[kFoot] + p.level[kPaper] * x[kPaper] + p.level[kBody] * x[kBody] +
           p.level[kFoot] * x[kFoot] + p.level[kHalo] * x[kHalo];
  }

  // Adds to each ink's level field the smooth offset that best explains the
  // band's residuals given each ink's share of each pixel (the fitted level
  // offsets folded in first).
  void UpdateFields(const Parameters& p, const Rendered& r, const std::vector<double>& residuals,
                    double scale_px) {
    const int factor = std::max(1, static_cast<int>(std::floor(scale_px / 3.0)));
    const cv::Size coarse(std::max(1, window_.cols / factor), std::max(1, window_.rows / factor));
    cv::Mat* field[3] = {&fields_.paper, &fields_.body, &fields_.foot};
    for (int k = 0; k < 3; ++k) {
      cv::Mat sr = cv::Mat::zeros(window_.rows, window_.cols, CV_32F);
      cv::Mat ss = cv::Mat::zeros(window_.rows, window_.cols, CV_32F);
      for (std::size_t j = 0; j < window_.pixels.size(); ++j) {
        const double share = Columns(r, j)[static_cast<std::size_t>(k)];
        sr.at<float>(window_.pixels[j]) = static_cast<float>(share * residuals[j]);
        ss.at<float>(window_.pixels[j]) = static_cast<float>(share * share);
      }
      cv::resize(sr, sr, coarse, 0, 0, cv::INTER_AREA);
      cv::resize(ss, ss, coarse, 0, 0, cv::INTER_AREA);
      const double sigma = std::max(0.5, scale_px / factor);
      cv::GaussianBlur(sr, sr, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
      cv::GaussianBlur(ss, ss, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
      cv::Mat offset = sr / (ss + kFieldPrior);
      cv::resize(offset, offset, cv::Size(window_.cols, window_.rows), 0, 0, cv::INTER_LINEAR);
      *field[k] += offset + static_cast<float>(p.level[static_cast<std::size_t>(k)]);
    }
  }

  double PaperLevelAt(const Parameters& p, const cv::Point2d& q) const {
    return Field(fields_.paper, Nearest(q)) + p.level[kPaper];
  }
  double BodyLevelAt(const Parameters& p, const cv::Point2d& q) const {
    return Field(fields_.body, Nearest(q)) + p.level[kBody];
  }
  double FootLevelAt(const Parameters& p, const cv::Point2d& q) const {
    return Field(fields_.foot, Nearest(q)) + p.level[kFoot];
  }

  double Displacement(const Parameters& p, std::size_t i) const {
    const int k = geometry_.knot[i];
    const double f = geometry_.weight[i];
    const int next = (k + 1) % geometry_.knots;
    return (1.0 - f) * p.displacement[static_cast<std::size_t>(k)] + f * p.displacement[static_cast<std::size_t>(next)];
  }

 private:
  static BodySide Shifted(BodySide side, double shift) {
    side.at0 += shift;
    return side;
  }
  static double Field(const cv::Mat& field, const cv::Point& q) { return field.at<float>(q.y, q.x); }
  cv::Point Nearest(const cv::Point2d& q) const {
    return {std::clamp(static_cast<int>(std::lround(q.x)), 0, window_.cols - 1),
            std::clamp(static_cast<int>(std::lround(q.y)), 0, window_.rows - 1)};
  }

  const RefinementProblem& problem_;
  const RefinementOptions& options_;
  const OutlineGeometry& geometry_;
  const FitWindow& window_;
  LevelFields fields_;
};

// The local levels at the geometry `r`: per ink, a normalised convolution
// (over `scale_px`) of the pixels well inside it, computed at a coarser
// resolution; where an ink has no such pixels near, its median.
LevelFields EstimateFields(const cv::Mat& observed, const cv::Mat& usable, const Rendered& r,
                           double scale_px, double margin_px) {
  const int rows = observed.rows, cols = observed.cols;
  // Clear of the footprint's outline by `margin_px` either way: where it
  // lies is what is being fitted (a body level taken from a footprint's
  // missed tip would let the tip grow into it).
  cv::Mat inside = r.foot > 0.5f, d_in, d_out;
  cv::distanceTransform(inside, d_in, cv::DIST_L2, cv::DIST_MASK_5);
  cv::distanceTransform(~inside, d_out, cv::DIST_L2, cv::DIST_MASK_5);
  cv::Mat w[3], v[3];
  for (int k = 0; k < 3; ++k) {
    w[k] = cv::Mat::zeros(rows, cols, CV_32F);
    v[k] = cv::Mat::zeros(rows, cols, CV_32F);
  }
  std::vector<float> values[3];
  for (int y = 0; y < rows; ++y) {
    const float* f = r.foot.ptr<float>(y);
    const float* i = r.ink.ptr<float>(y);
    const float* o = observed.ptr<float>(y);
    const std::uint8_t* u = usable.empty() ? nullptr : usable.ptr<std::uint8_t>(y);
    for (int x = 0; x < cols; ++x) {
      if ((u && !u[x]) || !std::isfinite(o[x])) continue;
      if (d_in.at<float>(y, x) + d_out.at<float>(y, x) < margin_px) continue;
      const float share[3] = {1.0f - i[x], i[x] - f[x], f[x]};
      for (int k = 0; k < 3; ++k) {
        if (share[k] < kPlateauShare) continue;
        w[k].at<float>(y, x) = 1.0f;
        v[k].at<float>(y, x) = o[x];
        values[k].push_back(o[x]);
      }
    }
  }
  const int factor = std::max(1, static_cast<int>(std::floor(scale_px / 3.0)));
  const cv::Size coarse(std::max(1, cols / factor), std::max(1, rows / factor));
  LevelFields out;
  cv::Mat* field[3] = {&out.paper, &out.body, &out.foot};
  for (int k = 0; k < 3; ++k) {
    double fallback = 1.0;
    if (!values[k].empty()) {
      fallback = UpperMedianInPlace(values[k]);
    } else if (k > 0) {
      fallback = k == 1 ? 0.5 : 0.3;
    }
    cv::Mat wc, vc;
    cv::resize(w[k], wc, coarse, 0, 0, cv::INTER_AREA);
    cv::resize(v[k], vc, coarse, 0, 0, cv::INTER_AREA);
    const double sigma = std::max(0.5, scale_px / factor);
    cv::GaussianBlur(wc, wc, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    cv::GaussianBlur(vc, vc, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    // A little of the median where the ink's own pixels are few.
    cv::Mat level = (vc + kFieldPrior * fallback) / (wc + kFieldPrior);
    cv::resize(level, *field[k], cv::Size(cols, rows), 0, 0, cv::INTER_LINEAR);
  }
  return out;
}

// ------------------------------------------------------- the linearisation --

// Per band pixel, the sparse part of its Jacobian row (knots, sides).
struct SparseRows {
  std::vector<int> count;
  std::vector<int> index;     // kMaxSparse per pixel
  std::vector<double> value;  // kMaxSparse per pixel
  explicit SparseRows(std::size_t pixels)
      : count(pixels, 0), index(pixels * kMaxSparse), value(pixels * kMaxSparse) {}
  void Add(std::size_t pixel, int param, double v) {
    int* idx = index.data() + pixel * kMaxSparse;
    double* val = value.data() + pixel * kMaxSparse;
    int& n = count[pixel];
    for (int e = n - 1; e >= std::max(0, n - 6); --e) {
      if (idx[e] == param) {
        val[e] += v;
        return;
      }
    }
    if (n < kMaxSparse) {
      idx[n] = param;
      val[n] = v;
      ++n;
    }
  }
};

// Splats the blur kernel at `q` (window px), times `weight`, onto the band
// pixels' Jacobian rows of parameters a (1 - f) and b (f).
void Splat(const FitWindow& w, const cv::Point2d& q, double sc, double sr, double weight, int a,
           int b, double f, SparseRows* rows) {
  const int rx = static_cast<int>(std::ceil(3.5 * sc)), ry = static_cast<int>(std::ceil(3.5 * sr));
  const int x0 = std::max(0, static_cast<int>(std::floor(q.x)) - rx + 1);
  const int x1 = std::min(w.cols - 1, static_cast<int>(std::floor(q.x)) + rx);
  const int y0 = std::max(0, static_cast<int>(std::floor(q.y)) - ry + 1);
  const int y1 = std::min(w.rows - 1, static_cast<int>(std::floor(q.y)) + ry);
  if (x0 > x1 || y0 > y1) return;
  std::array<double, 64> gx{}, gy{};
  if (x1 - x0 >= 64 || y1 - y0 >= 64) return;
  const double nx = 1.0 / (std::sqrt(2 * std::numbers::pi) * sc), ny = 1.0 / (std::sqrt(2 * std::numbers::pi) * sr);
  for (int x = x0; x <= x1; ++x) {
    const double d = (x - q.x) / sc;
    gx[static_cast<std::size_t>(x - x0)] = nx * std::exp(-0.5 * d * d);
  }
  for (int y = y0; y <= y1; ++y) {
    const double d = (y - q.y) / sr;
    gy[static_cast<std::size_t>(y - y0)] = ny * std::exp(-0.5 * d * d) * weight;
  }
  for (int y = y0; y <= y1; ++y) {
    const int* index = w.band_index.ptr<int>(y);
    const double wy = gy[static_cast<std::size_t>(y - y0)];
    for (int x = x0; x <= x1; ++x) {
      const int j = index[x];
      if (j < 0) continue;
      const double g = wy * gx[static_cast<std::size_t>(x - x0)];
      if (f < 1.0) rows->Add(static_cast<std::size_t>(j), a, (1.0 - f) * g);
      if (f > 0.0) rows->Add(static_cast<std::size_t>(j), b, f * g);
    }
  }
}

struct Layout {
  int knots = 0;
  int left = 0, right = 0, tip = 0, blur = 0, halo = 0, level0 = 0, size = 0;
  explicit Layout(int k) : knots(k) {
    left = k;
    right = k + 1;
    tip = k + 2;
    blur = k + 3;
    halo = k + 4;
    level0 = k + 5;
    size = level0 + kLevels;
  }
};

double HuberWeight(double r, double c) { return std::abs(r) <= c ? 1.0 : c / std::abs(r); }
double HuberCost(double r, double c) {
  const double a = std::abs(r);
  return a <= c ? 0.5 * r * r : c * a - 0.5 * c * c;
}

// One second difference of the displacement: sum of coefficient x knot.
struct Curvature {
  std::array<int, 3> knot{};
  std::array<double, 3> coefficient{};
};

struct Priors {
  // Second differences of the displacement (divided differences scaled to
  // the regular knot spacing), not centred at the tip (a corner).
  std::vector<Curvature> curvature;
  double smooth_sd_px = 1.0;
  double side_sd_px = 1.0;
  double halo_log0 = 0.0;
};

double PriorCost(const Parameters& p, const Priors& pr, double scale) {
  double cost = 0.0;
  const auto z2 = [&](double residual, double sd) { return 0.5 * std::pow(scale * residual / sd, 2); };
  for (const Curvature& c : pr.curvature) {
    double d2 = 0.0;
    for (int j = 0; j < 3; ++j) d2 += c.coefficient[static_cast<std::size_t>(j)] * p.displacement[static_cast<std::size_t>(c.knot[static_cast<std::size_t>(j)])];
    cost += z2(d2, pr.smooth_sd_px);
  }
  cost += z2(p.left_shift, pr.side_sd_px) + z2(p.right_shift, pr.side_sd_px);
  cost += z2(p.log_blur, kBlurLogSd) + z2(p.log_halo_mm - pr.halo_log0, kHaloLogSd);
  return cost;
}

double DataCost(const FootprintModel& model, const FitWindow& w, const Parameters& p, const Rendered& r,
                double scale, double huber, std::vector<double>* residuals) {
  double cost = 0.0;
  const double c = huber * scale;
  if (residuals) residuals->resize(w.pixels.size());
  for (std::size_t j = 0; j < w.pixels.size(); ++j) {
    const double e = w.observed[j] - model.Predict(p, r, j);
    if (residuals) (*residuals)[j] = e;
    cost += HuberCost(e, c);
  }
  return cost;
}

double RobustScale(const std::vector<double>& residuals) {
  std::vector<double> a(residuals.size());
  for (std::size_t i = 0; i < residuals.size(); ++i) a[i] = std::abs(residuals[i]);
  if (a.empty()) return 1.0;
  return std::max(1e-4, 1.4826 * UpperMedian(std::move(a)));
}

void Pin(int i, Eigen::MatrixXd* h, Eigen::VectorXd* grad);

// The normal equations at p: H = J^T W J + priors, g = J^T W r - prior
// gradient.
void Linearise(const FootprintModel& model, const OutlineGeometry& g, const FitWindow& w,
               const Layout& layout, const Parameters& p, const Rendered& r,
               const std::vector<double>& residuals, double scale, double huber, const Priors& pr,
               bool fit_halo, bool has_body, Eigen::MatrixXd* h, Eigen::VectorXd* grad) {
  const std::size_t np = w.pixels.size();
  SparseRows rows(np);
  // Outline: the blur kernel along the boundary, times the step across it.
  const double sc = std::sqrt(r.sigma_col * r.sigma_col + 1.0 / 6.0);
  const double sr = std::sqrt(r.sigma_row * r.sigma_row + 1.0 / 6.0);
  const std::size_t m = r.outline.size();
  for (std::size_t i = 0; i < m; ++i) {
    const cv::Point2d& a = r.outline[(i + m - 1) % m];
    const cv::Point2d& q = r.outline[i];
    const cv::Point2d& b = r.outline[(i + 1) % m];
    const cv::Point2d t = b - a;
    const double ds = 0.5 * cv::norm(t);
    if (!(ds > 0)) continue;
    const cv::Point2d nu = cv::Point2d(t.y, -t.x) * (1.0 / (2.0 * ds));
    // nu's orientation: the same as the initial normals' (both from the
    // points' order).
    const double normal_speed = std::abs(nu.dot(g.normals[i]));
    const double outside = model.InStrip(p, r, q) ? model.BodyLevelAt(p, q) : model.PaperLevelAt(p, q);
    const double weight = ds * normal_speed * (model.FootLevelAt(p, q) - outside);
    const int k = g.knot[i];
    Splat(w, q, sc, sr, weight, k, (k + 1) % g.knots, g.weight[i], &rows);
    if (g.tip_weight[i] > 0.0) {
      // Along the tip's axis: the outward normal's part along it.
      const cv::Point2d outward = nu.dot(g.normals[i]) >= 0 ? nu : -nu;
      const double tip_weight = ds * outward.dot(g.axis) * g.tip_weight[i] *
                                (model.FootLevelAt(p, q) - outside);
      Splat(w, q, sc, sr, tip_weight, layout.tip, layout.tip, 0.0, &rows);
    }
  }
  // Body sides: where they bound the ink (not inside F), the body/paper step.
  {
    const BodySide left = model.Left(p), right = model.Right(p);
    for (double y = 0.0; y <= std::max(r.left_end_row, r.right_end_row); y += 0.5) {
      for (int side = 0; side < 2; ++side) {
        if (y > (side == 0 ? r.left_end_row : r.right_end_row)) continue;
        const cv::Point2d q((side == 0 ? left : right).ColumnAt(y), y);
        const int xi = static_cast<int>(std::lround(q.x)), yi = static_cast<int>(std::lround(y));
        if (xi < 0 || xi >= w.cols || yi < 0 || yi >= w.rows) continue;
        // Only near the band and outside F.
        if (r.foot.at<float>(yi, xi) > 0.5f) continue;
        const double step = model.BodyLevelAt(p, q) - model.PaperLevelAt(p, q);
        // Moving the left side to larger columns narrows the body.
        const double weight = (side == 0 ? -0.5 : 0.5) * step;
        const int param = side == 0 ? layout.left : layout.right;
        Splat(w, q, sc, sr, weight, param, param, 0.0, &rows);
      }
    }
  }
  const int dense0 = layout.blur;
  const int nd = layout.size - dense0;
  h->setZero(layout.size, layout.size);
  grad->setZero(layout.size);
  std::vector<double> dense(static_cast<std::size_t>(nd));
  const double c = huber * scale;
  for (std::size_t j = 0; j < np; ++j) {
    const cv::Point& q = w.pixels[j];
    const auto x = model.Columns(r, j);
    // Blur: d model / d log scale = (sigma_c^2 d_cc + sigma_r^2 d_rr) of the
    // blurred images, by second differences.
    const auto laplace = [&](const cv::Mat& im) {
      const int xc = std::clamp(q.x, 1, w.cols - 2), yc = std::clamp(q.y, 1, w.rows - 2);
      const double dcc = im.at<float>(yc, xc - 1) - 2.0 * im.at<float>(yc, xc) + im.at<float>(yc, xc + 1);
      const double drr = im.at<float>(yc - 1, xc) - 2.0 * im.at<float>(yc, xc) + im.at<float>(yc + 1, xc);
      return r.sigma_col * r.sigma_col * dcc + r.sigma_row * r.sigma_row * drr;
    };
    const double lf = laplace(r.foot), li = laplace(r.ink);
    const double body = model.BodyLevelAt(p, cv::Point2d(q.x, q.y));
    const double foot = model.FootLevelAt(p, cv::Point2d(q.x, q.y));
    const double paper = model.PaperLevelAt(p, cv::Point2d(q.x, q.y));
    double d_blur = (body - paper) * li + (foot - body) * lf;
    if (fit_halo) d_blur -= p.level[kHalo] * laplace(r.halo);
    dense[0] = d_blur;
    dense[1] = fit_halo ? -p.level[kHalo] * r.halo_by_length.at<float>(q.y, q.x) : 0.0;
    for (int k = 0; k < kLevels; ++k) dense[static_cast<std::size_t>(2 + k)] = x[static_cast<std::size_t>(k)];
    const double e = residuals[j];
    const double wt = HuberWeight(e, c);
    const int ns = rows.count[j];
    const int* si = rows.index.data() + j * kMaxSparse;
    const double* sv = rows.value.data() + j * kMaxSparse;
    for (int a = 0; a < ns; ++a) {
      (*grad)(si[a]) += wt * sv[a] * e;
      for (int b = 0; b < ns; ++b) (*h)(si[a], si[b]) += wt * sv[a] * sv[b];
      for (int b = 0; b < nd; ++b) {
        const double v = wt * sv[a] * dense[static_cast<std::size_t>(b)];
        (*h)(si[a], dense0 + b) += v;
        (*h)(dense0 + b, si[a]) += v;
      }
    }
    for (int a = 0; a < nd; ++a) {
      (*grad)(dense0 + a) += wt * dense[static_cast<std::size_t>(a)] * e;
      for (int b = a; b < nd; ++b) {
        (*h)(dense0 + a, dense0 + b) += wt * dense[static_cast<std::size_t>(a)] * dense[static_cast<std::size_t>(b)];
      }
    }
  }
  for (int a = 0; a < nd; ++a) {
    for (int b = a + 1; b < nd; ++b) (*h)(dense0 + b, dense0 + a) = (*h)(dense0 + a, dense0 + b);
  }
  // Priors as pseudo-observations of weight (scale / sd)^2.
  const double ws = std::pow(scale / pr.smooth_sd_px, 2);
  for (const Curvature& c : pr.curvature) {
    double d2 = 0.0;
    for (int j = 0; j < 3; ++j) d2 += c.coefficient[static_cast<std::size_t>(j)] * p.displacement[static_cast<std::size_t>(c.knot[static_cast<std::size_t>(j)])];
    for (int a = 0; a < 3; ++a) {
      (*grad)(c.knot[static_cast<std::size_t>(a)]) -= ws * c.coefficient[static_cast<std::size_t>(a)] * d2;
      for (int b = 0; b < 3; ++b) {
        (*h)(c.knot[static_cast<std::size_t>(a)], c.knot[static_cast<std::size_t>(b)]) +=
            ws * c.coefficient[static_cast<std::size_t>(a)] * c.coefficient[static_cast<std::size_t>(b)];
      }
    }
  }
  const double wside = std::pow(scale / pr.side_sd_px, 2);
  (*h)(layout.left, layout.left) += wside;
  (*grad)(layout.left) -= wside * p.left_shift;
  (*h)(layout.right, layout.right) += wside;
  (*grad)(layout.right) -= wside * p.right_shift;
  const double wb = std::pow(scale / kBlurLogSd, 2);
  (*h)(layout.blur, layout.blur) += wb;
  (*grad)(layout.blur) -= wb * p.log_blur;
  const double wh = std::pow(scale / kHaloLogSd, 2);
  (*h)(layout.halo, layout.halo) += wh;
  (*grad)(layout.halo) -= wh * (p.log_halo_mm - pr.halo_log0);
  if (!fit_halo) {
    // Neither the halo's amplitude nor its length.
    Pin(layout.level0 + kHalo, h, grad);
    Pin(layout.halo, h, grad);
  }
  if (!has_body) {
    Pin(layout.left, h, grad);
    Pin(layout.right, h, grad);
    Pin(layout.level0 + kBody, h, grad);
  }
}

// Pins parameter i where the problem has nothing to say about it.
void Pin(int i, Eigen::MatrixXd* h, Eigen::VectorXd* grad) {
  h->row(i).setZero();
  h->col(i).setZero();
  (*h)(i, i) = 1.0;
  (*grad)(i) = 0.0;
}

Parameters Step(const Parameters& p, const Layout& layout, const Eigen::VectorXd& delta,
                double max_displacement_px) {
  Parameters q = p;
  for (int k = 0; k < layout.knots; ++k) {
    double& d = q.displacement[static_cast<std::size_t>(k)];
    d = std::clamp(d + std::clamp(delta(k), -kMaxStepPx, kMaxStepPx), -max_displacement_px,
                   max_displacement_px);
  }
  q.tip_extension = std::clamp(q.tip_extension + std::clamp(delta(layout.tip), -kMaxStepPx, kMaxStepPx),
                               -max_displacement_px, max_displacement_px);
  q.left_shift += std::clamp(delta(layout.left), -kMaxStepPx, kMaxStepPx);
  q.right_shift += std::clamp(delta(layout.right), -kMaxStepPx, kMaxStepPx);
  q.log_blur += std::clamp(delta(layout.blur), -0.3, 0.3);
  q.log_halo_mm = std::clamp(q.log_halo_mm + std::clamp(delta(layout.halo), -0.7, 0.7),
                             std::log(kMinHaloMm), std::log(kMaxHaloMm));
  for (int k = 0; k < kLevels; ++k) q.level[static_cast<std::size_t>(k)] += delta(layout.level0 + k);
  return q;
}

// The levels alone, by linear least squares at fixed geometry (the start).
bool SolveLevels(const FootprintModel& model, const FitWindow& w, const Rendered& r, bool fit_halo,
                 Parameters* p) {
  p->level = {};
  Eigen::Matrix<double, kLevels, kLevels> a = Eigen::Matrix<double, kLevels, kLevels>::Zero();
  Eigen::Matrix<double, kLevels, 1> b = Eigen::Matrix<double, kLevels, 1>::Zero();
  for (std::size_t j = 0; j < w.pixels.size(); ++j) {
    const auto x = model.Columns(r, j);
    Eigen::Matrix<double, kLevels, 1> f;
    for (int k = 0; k < kLevels; ++k) f(k) = x[static_cast<std::size_t>(k)];
    if (!fit_halo) f(kHalo) = 0.0;
    a += f * f.transpose();
    b += f * (w.observed[j] - model.Predict(*p, r, j));
  }
  a.diagonal().array() += 1e-9 * std::max(1.0, a.diagonal().maxCoeff());
  if (!fit_halo) a(kHalo, kHalo) = 1.0;
  const Eigen::Matrix<double, kLevels, 1> c = a.ldlt().solve(b);
  if (!c.allFinite()) return false;
  for (int k = 0; k < kLevels; ++k) p->level[static_cast<std::size_t>(k)] = c(k);
  if (!fit_halo) p->level[kHalo] = 0.0;
  return true;
}

}  // namespace

void RefinementOptions::Check() const {
  if (!(knot_spacing_mm > 0.0)) throw Error("RefinementOptions: knot_spacing_mm must be > 0");
  if (max_knots < 12) throw Error("RefinementOptions: max_knots must be >= 12");
  if (!(band_mm > 0.0) || !(band_blur_sigmas > 0.0)) {
    throw Error("RefinementOptions: band_mm and band_blur_sigmas must be > 0");
  }
  if (!(smoothness_mm > 0.0)) throw Error("RefinementOptions: smoothness_mm must be > 0");
  if (!(side_shift_sd_mm > 0.0)) throw Error("RefinementOptions: side_shift_sd_mm must be > 0");
  if (max_iterations < 1) throw Error("RefinementOptions: max_iterations must be >= 1");
  if (!(convergence_mm > 0.0)) throw Error("RefinementOptions: convergence_mm must be > 0");
  if (!(huber_sigmas > 0.0)) throw Error("RefinementOptions: huber_sigmas must be > 0");
  if (!(initial_halo_mm >= kMinHaloMm && initial_halo_mm <= kMaxHaloMm)) {
    throw Error("RefinementOptions: initial_halo_mm must be in [0.06, 1]");
  }
  if (!(min_blur_px > 0.0)) throw Error("RefinementOptions: min_blur_px must be > 0");
  if (!(level_scale_mm > 0.0)) throw Error("RefinementOptions: level_scale_mm must be > 0");
}

RefinementResult RefineFootprintOutline(const RefinementProblem& problem,
                                        const RefinementOptions& options) {
  options.Check();
  RefinementResult result;
  if (problem.reflectance.empty() || problem.reflectance.type() != CV_32F) {
    result.failure = "no reflectance patch";
    return result;
  }
  const double s = problem.px_per_mm;
  const double sigma = std::max({problem.blur_col_px, problem.blur_row_px, options.min_blur_px});
  const double band_px = std::max(options.band_mm * s, options.band_blur_sigmas * sigma);
  const double knot_spacing_px = std::max(options.knot_spacing_mm * s, 1.5 * sigma);
  // Shift the outline into the window afterwards: first the window from the
  // outline as given (patch px).
  FitWindow window;
  if (!MakeWindow(problem, problem.outline, band_px, band_px + 6.0 * sigma + 4.0, &window, &result.failure)) {
    return result;
  }
  std::vector<cv::Point2d> local(problem.outline.size());
  for (std::size_t i = 0; i < local.size(); ++i) {
    local[i] = problem.outline[i] - cv::Point2d(window.col0, window.row0);
  }
  RefinementProblem shifted = problem;
  shifted.left.at0 += shifted.left.slope * window.row0 - window.col0;
  shifted.right.at0 += shifted.right.slope * window.row0 - window.col0;
  OutlineGeometry geometry;
  const double tip_blend_px = std::max(kTipBlendMm * s, kTipBlendSigmas * sigma);
  const double tip_spacing_px = std::max(kTipKnotSpacingMm * s, kTipKnotSpacingSigmas * sigma);
  if (!PrepareOutline(local, problem.tip, s, knot_spacing_px, tip_spacing_px, options.max_knots, tip_blend_px,
                      &geometry, &result.failure)) {
    return result;
  }
  FootprintModel model(shifted, options, geometry, window);
  const Layout layout(geometry.knots);
  Priors priors;
  priors.smooth_sd_px = options.smoothness_mm * s;
  {
    const int k = geometry.knots;
    const double spacing = geometry.length_px / std::max(1, k);
    const double reference = std::max(knot_spacing_px, spacing);
    // Looser in the tip's zone of fine knots: the blur rounds a corner
    // there, which the displacement must be free to undo.
    const double zone = std::max(kTipKnotZoneMm * s, 2.0 * tip_spacing_px);
    // Every knot but the tip's is a centre: the tip's own displacement
    // then follows its neighbours' on both sides (no needle of no area),
    // while its corner stays free; the tip's extension lengthens it.
    for (int i = 1; i < k; ++i) {
      const double at = geometry.knot_at[static_cast<std::size_t>(i)];
      const bool near_tip = at < zone || at > geometry.length_px - zone;
      const double h1 = geometry.knot_at[static_cast<std::size_t>(i)] - geometry.knot_at[static_cast<std::size_t>(i - 1)];
      const double next = i + 1 < k ? geometry.knot_at[static_cast<std::size_t>(i + 1)] : geometry.length_px;
      const double h2 = next - geometry.knot_at[static_cast<std::size_t>(i)];
      const double scale2 = reference * reference * 2.0 / (h1 + h2) / (near_tip ? kTipSmoothnessRelief : 1.0);
      Curvature c;
      c.knot = {i - 1, i, (i + 1) % k};
      c.coefficient = {scale2 / h1, -scale2 / h1 - scale2 / h2, scale2 / h2};
      priors.curvature.push_back(c);
    }
  }
  priors.side_sd_px = problem.has_body ? options.side_shift_sd_mm * s : 1e-6;
  priors.halo_log0 = std::log(options.initial_halo_mm);

  Parameters p;
  p.displacement.assign(static_cast<std::size_t>(geometry.knots), 0.0);
  p.log_halo_mm = priors.halo_log0;
  Rendered rendered = model.Render(p, true);
  const cv::Rect area(window.col0, window.row0, window.cols, window.rows);
  const cv::Mat observed = problem.reflectance(area);
  const cv::Mat usable = problem.usable.empty() ? cv::Mat() : problem.usable(area);
  std::vector<double> residuals;
  double scale = 1.0, cost = 0.0;
  Eigen::MatrixXd h;
  Eigen::VectorXd grad;
  const double converged_px = options.convergence_mm * s;
  int iteration = 0;
  // The local levels depend on where the inks are: estimated at the start,
  // and again once the outline has settled.
  for (int pass = 0; pass < kLevelPasses; ++pass) {
    if (pass == 0) {
      model.SetFields(EstimateFields(observed, usable, rendered, options.level_scale_mm * s,
                                     std::max(kPlateauMarginMm * s, kPlateauMarginSigmas * sigma)));
    } else {
      // Then from the band's own residuals, each ink's by its share of
      // the pixel: the levels next to the edges (a thin tip's, a band's
      // between two edges) where no pixel lies well inside an ink.
      model.UpdateFields(p, rendered, residuals, options.level_scale_mm * s);
    }
    p.level = {};
    if (!SolveLevels(model, window, rendered, options.fit_halo, &p)) {
      result.failure = "the levels could not be fitted";
      return result;
    }
    DataCost(model, window, p, rendered, 1.0, 1e9, &residuals);
    scale = RobustScale(residuals);
    cost = DataCost(model, window, p, rendered, scale, options.huber_sigmas, &residuals) +
           PriorCost(p, priors, scale);
    double mu = 1e-3;
    for (int it = 0; it < options.max_iterations; ++it, ++iteration) {
      Linearise(model, geometry, window, layout, p, rendered, residuals, scale, options.huber_sigmas,
                priors, options.fit_halo, problem.has_body, &h, &grad);
      const Eigen::VectorXd diagonal = h.diagonal().cwiseMax(1e-12 * std::max(1.0, h.diagonal().maxCoeff()));
      bool accepted = false;
      double largest = 0.0;
      for (int attempt = 0; attempt < 6 && !accepted; ++attempt) {
        Eigen::MatrixXd damped = h;
        damped.diagonal() += mu * diagonal;
        const Eigen::VectorXd delta = damped.ldlt().solve(grad);
        if (!delta.allFinite()) {
          mu *= 10.0;
          continue;
        }
        Parameters trial = Step(p, layout, delta, std::max(0.5 * band_px, band_px - 3.0 * sigma));
        Rendered trial_rendered = model.Render(trial, true);
        std::vector<double> trial_residuals;
        const double trial_cost =
            DataCost(model, window, trial, trial_rendered, scale, options.huber_sigmas, &trial_residuals) +
            PriorCost(trial, priors, scale);
        if (trial_cost < cost) {
          largest = std::max(delta.head(layout.knots).cwiseAbs().maxCoeff(), std::abs(delta(layout.tip)));
          p = std::move(trial);
          rendered = std::move(trial_rendered);
          residuals = std::move(trial_residuals);
          cost = trial_cost;
          mu = std::max(1e-7, mu * 0.25);
          accepted = true;
        } else {
          mu *= 8.0;
        }
      }
      if (!accepted) break;
      // The residuals' scale as the fit improves (and the cost with it).
      const double new_scale = RobustScale(residuals);
      if (std::abs(new_scale - scale) > 0.02 * scale) {
        scale = new_scale;
        cost = DataCost(model, window, p, rendered, scale, options.huber_sigmas, &residuals) +
               PriorCost(p, priors, scale);
      }
      if (largest < converged_px) {
        ++iteration;
        break;
      }
    }
  }
  result.iterations = iteration;

  // The outline, its standard errors and local misfit.
  Linearise(model, geometry, window, layout, p, rendered, residuals, scale, options.huber_sigmas, priors,
            options.fit_halo, problem.has_body, &h, &grad);
  const Eigen::MatrixXd covariance = h.ldlt().solve(Eigen::MatrixXd::Identity(layout.size, layout.size));
  const double photo_per_patch = std::max(1e-6, problem.photo_px_per_patch_px);
  const double shared = std::max(1.0, kNoiseCorrelationPhotoPx / (photo_per_patch * photo_per_patch));
  const double variance_scale = scale * scale * shared;
  const std::size_t m = geometry.points.size();
  result.outline.resize(m);
  result.normal_se_px.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    result.outline[i] = rendered.outline[i] + cv::Point2d(window.col0, window.row0);
    // The point's displacement along its normal: its two knots and, near
    // the tip, the tip's extension.
    const int k = geometry.knot[i], k1 = (k + 1) % geometry.knots;
    const double f = geometry.weight[i];
    const std::array<int, 3> index = {k, k1, layout.tip};
    const std::array<double, 3> along = {1.0 - f, f, geometry.tip_weight[i] * geometry.axis.dot(geometry.normals[i])};
    double var = 0.0;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) var += along[static_cast<std::size_t>(a)] * along[static_cast<std::size_t>(b)] * covariance(index[static_cast<std::size_t>(a)], index[static_cast<std::size_t>(b)]);
    }
    result.normal_se_px[i] = std::sqrt(std::max(0.0, var) * variance_scale);
    result.moved_max_px = std::max(result.moved_max_px, cv::norm(rendered.outline[i] - geometry.points[i]));
  }
  {
    // Misfit: each band pixel within a few blur sigmas of the outline
    // counts for its nearest outline point; per knot, the RMS of their
    // residuals over the robust scale.
    cv::Mat seeds(window.rows, window.cols, CV_8U, cv::Scalar(255));
    cv::Mat owner(window.rows, window.cols, CV_32S, cv::Scalar(-1));
    for (std::size_t i = 0; i < m; ++i) {
      const int x = static_cast<int>(std::lround(rendered.outline[i].x));
      const int y = static_cast<int>(std::lround(rendered.outline[i].y));
      if (x < 0 || y < 0 || x >= window.cols || y >= window.rows) continue;
      seeds.at<std::uint8_t>(y, x) = 0;
      owner.at<int>(y, x) = static_cast<int>(i);
    }
    cv::Mat distance, labels;
    cv::distanceTransform(seeds, distance, labels, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
    std::vector<int> label_owner;
    for (int y = 0; y < window.rows; ++y) {
      for (int x = 0; x < window.cols; ++x) {
        if (seeds.at<std::uint8_t>(y, x) == 0) {
          const int l = labels.at<int>(y, x);
          if (l >= static_cast<int>(label_owner.size())) label_owner.resize(static_cast<std::size_t>(l) + 1, -1);
          label_owner[static_cast<std::size_t>(l)] = owner.at<int>(y, x);
        }
      }
    }
    // Each residual is judged against the noise of the inks it sees: the
    // paper's (fibres, noise growing with the level) is often several times
    // the ink's, and one scale for both makes every edge facing paper look
    // unexplained. The noise of each, from the band's pixels wholly on
    // paper (blurred coverage of the stroke's ink under kPureCoverage) or
    // wholly in ink (over 1 - kPureCoverage), all round (a blot is a small
    // share of them); a pixel between mixes the two by its coverage. The
    // fit's robust scale is the floor: a quiet ink does not make its edges
    // count more than the fit weighed them.
    double paper_noise = scale, ink_noise = scale;
    {
      std::vector<double> on_paper, in_ink;
      for (std::size_t j = 0; j < window.pixels.size(); ++j) {
        const cv::Point& q = window.pixels[j];
        const float c = rendered.ink.at<float>(q.y, q.x);
        if (c < kPureCoverage) on_paper.push_back(residuals[j]);
        if (c > 1.0f - kPureCoverage) in_ink.push_back(residuals[j]);
      }
      if (on_paper.size() >= kMinNoisePixels) paper_noise = std::max(scale, RobustScale(on_paper));
      if (in_ink.size() >= kMinNoisePixels) ink_noise = std::max(scale, RobustScale(in_ink));
    }
    std::vector<double> sum(static_cast<std::size_t>(geometry.knots), 0.0), count(sum.size(), 0.0);
    const double near = 3.0 * sigma + 1.5;
    for (std::size_t j = 0; j < window.pixels.size(); ++j) {
      const cv::Point& q = window.pixels[j];
      if (distance.at<float>(q.y, q.x) > near) continue;
      const int l = labels.at<int>(q.y, q.x);
      if (l < 0 || l >= static_cast<int>(label_owner.size()) || label_owner[static_cast<std::size_t>(l)] < 0) continue;
      const std::size_t i = static_cast<std::size_t>(label_owner[static_cast<std::size_t>(l)]);
      const int k = geometry.weight[i] < 0.5 ? geometry.knot[i] : (geometry.knot[i] + 1) % geometry.knots;
      const double c = std::clamp(static_cast<double>(rendered.ink.at<float>(q.y, q.x)), 0.0, 1.0);
      const double noise2 = (1.0 - c) * paper_noise * paper_noise + c * ink_noise * ink_noise;
      sum[static_cast<std::size_t>(k)] += residuals[j] * residuals[j] / noise2;
      count[static_cast<std::size_t>(k)] += 1.0;
    }
    std::vector<double> knot_misfit(sum.size(), 0.0);
    for (std::size_t k = 0; k < sum.size(); ++k) {
      knot_misfit[k] = count[k] > 0 ? std::sqrt(sum[k] / count[k]) : 0.0;
    }
    result.misfit.resize(m);
    for (std::size_t i = 0; i < m; ++i) {
      const int k = geometry.knot[i], k1 = (k + 1) % geometry.knots;
      const double f = geometry.weight[i];
      result.misfit[i] = (1 - f) * knot_misfit[static_cast<std::size_t>(k)] + f * knot_misfit[static_cast<std::size_t>(k1)];
    }
  }
  result.blur_scale = std::exp(p.log_blur);
  const cv::Point2d centre(0.5 * (window.cols - 1), 0.5 * (window.rows - 1));
  result.paper_level = model.PaperLevelAt(p, centre);
  result.body_level = model.BodyLevelAt(p, centre);
  result.footprint_level = model.FootLevelAt(p, centre);
  result.halo_amplitude = options.fit_halo ? p.level[kHalo] : 0.0;
  result.halo_length_mm = options.fit_halo ? std::exp(p.log_halo_mm) : 0.0;
  result.residual_scale = scale;
  result.left_shift_px = p.left_shift;
  result.right_shift_px = p.right_shift;
  result.pixels = static_cast<int>(window.pixels.size());
  result.ok = true;
  return result;
}

void RefinementVerdictOptions::Check() const {
  if (!(max_misfit > 0.0)) throw Error("RefinementVerdictOptions: max_misfit must be > 0");
  if (!(max_normal_se_mm > 0.0)) throw Error("RefinementVerdictOptions: max_normal_se_mm must be > 0");
  if (!(min_explained_fraction >= 0.0 && min_explained_fraction <= 1.0)) {
    throw Error("RefinementVerdictOptions: min_explained_fraction must be in [0, 1]");
  }
  if (!(max_unexplained_mm >= 0.0)) throw Error("RefinementVerdictOptions: max_unexplained_mm must be >= 0");
  if (!(max_tip_se_mm > 0.0)) throw Error("RefinementVerdictOptions: max_tip_se_mm must be > 0");
}

RefinementVerdict JudgeRefinement(const RefinementResult& result, double px_per_mm,
                                  const RefinementVerdictOptions& options) {
  options.Check();
  RefinementVerdict v;
  const std::size_t m = result.outline.size();
  if (!result.ok || m < 3 || result.misfit.size() != m || result.normal_se_px.size() != m) return v;
  std::vector<double> length(m), se(m);
  std::vector<bool> explained(m);
  double total = 0.0, good = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    length[i] = 0.5 * (cv::norm(result.outline[(i + 1) % m] - result.outline[i]) +
                       cv::norm(result.outline[i] - result.outline[(i + m - 1) % m])) / px_per_mm;
    se[i] = result.normal_se_px[i] / px_per_mm;
    explained[i] = result.misfit[i] <= options.max_misfit && se[i] <= options.max_normal_se_mm;
    total += length[i];
    if (explained[i]) good += length[i];
    v.max_misfit = std::max(v.max_misfit, result.misfit[i]);
  }
  v.explained_fraction = total > 0 ? good / total : 0.0;
  // Longest run of unexplained points, round the closed outline.
  std::size_t start = 0;
  while (start < m && !explained[start]) ++start;
  if (start == m) {
    v.longest_unexplained_mm = total;
  } else {
    double run = 0.0;
    for (std::size_t k = 1; k <= m; ++k) {
      const std::size_t i = (start + k) % m;
      if (explained[i]) {
        run = 0.0;
      } else {
        run += length[i];
        v.longest_unexplained_mm = std::max(v.longest_unexplained_mm, run);
      }
    }
  }
  v.tip_normal_se_mm = se[0];
  v.tip_misfit = result.misfit[0];
  v.median_normal_se_mm = UpperMedian(std::move(se));
  v.explains_tip = v.tip_misfit <= options.max_misfit && v.tip_normal_se_mm <= options.max_tip_se_mm;
  v.explains_outline = v.explained_fraction >= options.min_explained_fraction &&
                       v.longest_unexplained_mm <= options.max_unexplained_mm && v.explains_tip;
  return v;
}

std::string RefinementVerdict::BriefReport() const {
  std::ostringstream out;
  out << std::setprecision(3) << "the model explains " << std::lround(100.0 * explained_fraction)
      << " % of the outline (longest stretch not explained " << longest_unexplained_mm
      << " mm, median standard error " << median_normal_se_mm << " mm; the tip "
      << (explains_tip ? "explained" : "not explained") << ": misfit " << tip_misfit << ", standard error "
      << tip_normal_se_mm << " mm)";
  return out.str();
}

}  // namespace brushlab
