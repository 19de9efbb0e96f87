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

#include "calibration/extraction/footprint_refinement.h"
#include "calibration/lens_resampling.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Otsu's threshold of values in [lo, hi], 256 bins.
double OtsuThreshold(const std::vector<float>& values, double lo, double hi) {
  std::vector<double> hist(256, 0.0);
  for (float x : values) {
    const int b = std::clamp(static_cast<int>((x - lo) / (hi - lo) * 255.0), 0, 255);
    hist[static_cast<std::size_t>(b)] += 1.0;
  }
  double total = 0, sum = 0;
  for (int i = 0; i < 256; ++i) {
    total += hist[i];
    sum += i * hist[i];
  }
  double w0 = 0, sum0 = 0, best = -1;
  int best_i = 127;
  for (int i = 0; i < 255; ++i) {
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
  return lo + (best_i + 0.5) / 255.0 * (hi - lo);
}

// 8-connected components of a mask and the area of each. Labelled by
// cv::connectedComponents, as cv::connectedComponentsWithStats labels them
// (the same labelling), the areas counted here: that function's
// statistics, most of which nothing here uses, cost it ten times the
// labelling (~2.5 ms a patch on one thread, three times per stroke).
struct Components {
  cv::Mat labels;         // CV_32S, 0 = background
  std::vector<int> area;  // pixels per label; the background's is not counted
  int count() const { return static_cast<int>(area.size()); }
};

Components LabelComponents(const cv::Mat& mask) {
  Components c;
  const int n = cv::connectedComponents(mask, c.labels, 8, CV_32S);
  c.area.assign(static_cast<std::size_t>(n), 0);
  for (int r = 0; r < c.labels.rows; ++r) {
    const int* row = c.labels.ptr<int>(r);
    for (int col = 0; col < c.labels.cols; ++col) {
      if (row[col] != 0) ++c.area[static_cast<std::size_t>(row[col])];
    }
  }
  return c;
}

float Bilinear(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return std::nanf("");
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
                            fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

// Sub-pixel crossing of `level` along a sampled profile between i and i+1.
double Cross(double a, double b, double level) { return (level - a) / (b - a); }

// The outline's points furthest back (the tip's side) and forward.
std::vector<Point2>::const_iterator Rearmost(const std::vector<Point2>& outline) {
  return std::min_element(outline.begin(), outline.end(), [](const Point2& a, const Point2& b) { return a.v < b.v; });
}
std::vector<Point2>::const_iterator Foremost(const std::vector<Point2>& outline) {
  return std::max_element(outline.begin(), outline.end(), [](const Point2& a, const Point2& b) { return a.v < b.v; });
}

// Per point of a closed outline, its distance from the midpoint of its
// second neighbours (what a smooth outline keeps small).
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

// ------------------------------------------------------------ edge models --
//
// An edge in the photo is a step in reflectance blurred by the lens, the ink's
// bleed and the resampling: close to a Gaussian-blurred step,
// lo + (hi - lo) Phi((x - edge) / sigma). The footprint's edge is either one
// such step (footprint to paper, ahead of its widest part) or two (footprint
// to body, then body to paper: behind its widest part the body, swept by the
// footprints before it, runs beside it out to its straight sides).

// Tabulated (the fits evaluate them millions of times per photo), linear
// between entries 1/512 apart: errors below 1e-6.
struct NormalTable {
  static constexpr double kRange = 8.0;
  static constexpr int kPerUnit = 512;
  static constexpr int kSize = static_cast<int>(2 * kRange * kPerUnit) + 2;
  std::vector<double> cdf, pdf;
  NormalTable() : cdf(kSize), pdf(kSize) {
    for (int i = 0; i < kSize; ++i) {
      const double z = -kRange + static_cast<double>(i) / kPerUnit;
      cdf[static_cast<std::size_t>(i)] = 0.5 * std::erfc(-z * 0.70710678118654752);
      pdf[static_cast<std::size_t>(i)] = 0.39894228040143268 * std::exp(-0.5 * z * z);
    }
  }
  static double Lookup(const std::vector<double>& t, double z, double below, double above) {
    if (!(z > -kRange)) return below;
    if (!(z < kRange)) return above;
    const double x = (z + kRange) * kPerUnit;
    const int i = static_cast<int>(x);
    const double f = x - i;
    return t[static_cast<std::size_t>(i)] + f * (t[static_cast<std::size_t>(i) + 1] - t[static_cast<std::size_t>(i)]);
  }
};
const NormalTable& Normal() {
  static const NormalTable table;
  return table;
}
const std::vector<double>& kCdf = Normal().cdf;
const std::vector<double>& kPdf = Normal().pdf;
inline double Phi(double z) { return NormalTable::Lookup(kCdf, z, 0.0, 1.0); }
inline double PhiDensity(double z) { return NormalTable::Lookup(kPdf, z, 0.0, 0.0); }

// Solves the 2x2 system [a b; b c] x = (p, q) with a little damping; false
// if singular.
bool Solve2(double a, double b, double c, double p, double q, double* x, double* y) {
  a *= 1.0 + 1e-9;
  c *= 1.0 + 1e-9;
  const double det = a * c - b * b;
  if (!(std::abs(det) > 1e-300)) return false;
  *x = (c * p - b * q) / det;
  *y = (a * q - b * p) / det;
  return std::isfinite(*x) && std::isfinite(*y);
}

// Solves the 3x3 system a x = b by Cramer's rule; false if singular. This
// is what cv::solve does for a 3x3 system (its small-matrix path, the same
// operations in the same order, so the fits keep their exact results),
// without the Mat headers it builds at each call: the edge fit solves
// millions of these per photo.
bool Solve3(const cv::Matx33d& a, const cv::Vec3d& b, cv::Vec3d* x) {
  double d = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) -
             a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
             a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
  if (d == 0.) return false;
  d = 1. / d;
  (*x)[0] = ((a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) * b[0] +
             (a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2)) * b[1] +
             (a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1)) * b[2]) * d;
  (*x)[1] = ((a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2)) * b[0] +
             (a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0)) * b[1] +
             (a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2)) * b[2]) * d;
  (*x)[2] = ((a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0)) * b[0] +
             (a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1)) * b[1] +
             (a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0)) * b[2]) * d;
  return true;
}

// One blurred step fitted to samples y[k] at x = x0 + k dx: edge and sigma
// by Gauss-Newton, the two levels by linear least squares at each step.
struct StepFit {
  bool ok = false;
  double edge = 0, sigma = 0, lo = 0, hi = 0, rms = 0;
};

StepFit FitBlurredStep(const std::vector<double>& y, double x0, double dx, double edge,
                       double sigma) {
  StepFit f;
  const std::size_t n = y.size();
  if (n < 6) return f;
  double lo = 0, hi = 0;
  const auto levels = [&](double e, double s) {
    double s1 = 0, sp = 0, spp = 0, sy = 0, spy = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double ph = Phi((x0 + k * dx - e) / s);
      s1 += 1;
      sp += ph;
      spp += ph * ph;
      sy += y[k];
      spy += ph * y[k];
    }
    double a, b;  // lo, hi - lo
    if (!Solve2(s1, sp, spp, sy, spy, &a, &b)) return false;
    lo = a;
    hi = a + b;
    return true;
  };
  for (int it = 0; it < 12; ++it) {
    if (!levels(edge, sigma)) return f;
    double jee = 0, jes = 0, jss = 0, je_r = 0, js_r = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double z = (x0 + k * dx - edge) / sigma;
      const double r = y[k] - (lo + (hi - lo) * Phi(z));
      const double g = -(hi - lo) * PhiDensity(z) / sigma;  // d model / d edge
      const double gs = g * z;                             // d model / d sigma
      jee += g * g;
      jes += g * gs;
      jss += gs * gs;
      je_r += g * r;
      js_r += gs * r;
    }
    double de, ds;
    if (!Solve2(jee, jes, jss, je_r, js_r, &de, &ds)) return f;
    de = std::clamp(de, -2.0 * sigma, 2.0 * sigma);
    ds = std::clamp(ds, -0.5 * sigma, 0.5 * sigma);
    edge += de;
    sigma = std::max(0.05 * std::abs(dx) + 1e-3, sigma + ds);
    if (std::abs(de) < 1e-4 * std::abs(dx) && std::abs(ds) < 1e-4 * std::abs(dx)) break;
  }
  if (!levels(edge, sigma)) return f;
  double sse = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = y[k] - (lo + (hi - lo) * Phi((x0 + k * dx - edge) / sigma));
    sse += r * r;
  }
  f.ok = edge > x0 && edge < x0 + (n - 1) * dx;
  f.edge = edge;
  f.sigma = sigma;
  f.lo = lo;
  f.hi = hi;
  f.rms = std::sqrt(sse / n);
  return f;
}

// The footprint's edge on a profile y[k] at x = x0 + k dx (outward), the
// blur `sigma` known: a step at e1 from the footprint's level to the level
// outside it, and, when the body's paper edge lies further out on this
// normal (at `outer`, known from the body's straight sides; NaN or beyond
// the profile: none), a second step there from the body to the paper. The
// levels are fitted (linear least squares for each e1, so the ink's slow
// unevenness does not bias the edge); e1 by a scan then golden section,
// over [lo, hi]. The outer step's place is measured, not fitted: fitted,
// two steps could stand in for one anywhere between them.
struct EdgeFit {
  bool ok = false;
  double edge = 0;
  double inside = 0, beyond = 0;  // levels either side of e1
  double band = 0;                // outer - e1 when two steps were fitted
  double rms = 0;
};

EdgeFit FitEdgeProfile(const std::vector<double>& y, double x0, double dx, double sigma,
                       double outer, double lo, double hi, double fixed_body = kNaN) {
  const std::size_t n = y.size();
  const double x_end = x0 + (n - 1) * dx;
  // An outer edge behind the search's start (the body's side at the
  // footprint's widest part) leaves one step.
  const bool has_outer = std::isfinite(outer) && outer < x_end + 2.5 * sigma && outer > lo;
  EdgeFit best;
  // What does not move with e1: the samples' places, the outer step's
  // column and the sums.
  const double inv_sigma = 1.0 / sigma;
  std::vector<double> xs(n), p2(n, 0.0);
  double s1 = static_cast<double>(n), s2 = 0, s22 = 0, sy = 0, s2y = 0, syy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    xs[k] = x0 + k * dx;
    if (has_outer) p2[k] = Phi((xs[k] - outer) * inv_sigma);
    s2 += p2[k];
    s22 += p2[k] * p2[k];
    sy += y[k];
    s2y += p2[k] * y[k];
    syy += y[k] * y[k];
  }
  const auto fit_at = [&](double e1) {
    EdgeFit f;
    const bool given = std::isfinite(fixed_body) && has_outer;
    const double e = given ? std::min(e1, outer) : e1;
    f.edge = e;
    double s_1 = 0, s_11 = 0, s_12 = 0, s_1y = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double p1 = Phi((xs[k] - e) * inv_sigma);
      s_1 += p1;
      s_11 += p1 * p1;
      s_12 += p1 * p2[k];
      s_1y += p1 * y[k];
    }
    if (given) {
      // The body's level B known: y - B (P1 - P2) = D (1 - P1) + P P2, one
      // step when e1 reaches the outer edge.
      const double B = fixed_body;
      const double a11 = s1 - 2 * s_1 + s_11, a12 = s2 - s_12, a22 = s22;
      // t = y - B (p1 - p2)
      const double st_q1 = (sy - s_1y) - B * ((s_1 - s_11) - (s2 - s_12));  // sum (1 - p1) t
      const double st_p2 = s2y - B * (s_12 - s22);                          // sum p2 t
      double dwell, paper;
      if (!Solve2(a11, a12, a22, st_q1, st_p2, &dwell, &paper)) return f;
      // sum t^2 - solution . rhs
      const double stt = syy - 2 * B * (s_1y - s2y) + B * B * (s_11 - 2 * s_12 + s22);
      const double sse = std::max(0.0, stt - dwell * st_q1 - paper * st_p2);
      f.inside = dwell;
      f.beyond = outer - e > 0.5 * sigma ? B : paper;
      f.rms = std::sqrt(sse / n);
      f.ok = true;
      return f;
    }
    // Two steps only while they are apart; closer, they are one.
    const bool two = has_outer && outer - e > 0.5 * sigma;
    cv::Matx33d a(s1, s_1, two ? s2 : 0.0, s_1, s_11, two ? s_12 : 0.0, two ? s2 : 0.0,
                  two ? s_12 : 0.0, two ? s22 : 1.0);
    cv::Vec3d b(sy, s_1y, two ? s2y : 0.0);
    cv::Vec3d c;
    if (!Solve3(a, b, &c)) return f;
    f.inside = c[0];
    f.beyond = c[0] + c[1];
    f.band = two ? outer - e : 0.0;
    const double sse = std::max(0.0, syy - c.dot(b));
    f.rms = std::sqrt(sse / n);
    f.ok = true;
    return f;
  };
  if (std::isfinite(fixed_body) && has_outer) hi = std::min(hi, outer);
  if (!(hi > lo)) return best;
  const double step = std::max(0.05, 0.25 * sigma);
  double best_e = kNaN;
  for (double e = lo; e <= hi; e += step) {
    const EdgeFit f = fit_at(e);
    if (f.ok && f.beyond > f.inside && (!best.ok || f.rms < best.rms)) {
      best = f;
      best_e = e;
    }
  }
  if (!best.ok) return best;
  double a = std::max(lo, best_e - step), b = std::min(hi, best_e + step);
  constexpr double kGolden = 0.6180339887498949;
  double c = b - kGolden * (b - a), d = a + kGolden * (b - a);
  EdgeFit fc = fit_at(c), fd = fit_at(d);
  for (int it = 0; it < 14; ++it) {
    if (fc.ok && (!fd.ok || fc.rms < fd.rms)) {
      b = d;
      d = c;
      fd = fc;
      c = b - kGolden * (b - a);
      fc = fit_at(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + kGolden * (b - a);
      fd = fit_at(d);
    }
  }
  const EdgeFit f = fit_at(0.5 * (a + b));
  if (f.ok && f.beyond > f.inside && f.rms <= best.rms) best = f;
  best.ok = best.edge > x0 && best.edge < x_end;
  return best;
}

struct Patch {
  cv::Mat r;       // reflectance, CV_32F
  cv::Mat smooth;  // smoothed reflectance
  double s = 16;   // px/mm
  double u0 = 0;   // u of column 0
  double v0 = 0;   // v of row 0 (rows go up in v)
  double U(double col) const { return u0 + col / s; }
  double V(double row) const { return v0 + row / s; }
  double Col(double u) const { return (u - u0) * s; }
  double Row(double v) const { return (v - v0) * s; }
  // The photo's blur seen in the patch: a blur isotropic in the photo is,
  // in patch pixels, sigma^2 n^T m n along a unit normal n (m = J^-1 J^-T,
  // J = d photo / d patch at the patch's centre).
  double m00 = 1, m01 = 0, m11 = 1;
  double BlurScale(double nx, double ny) const {
    return std::sqrt(std::max(1e-12, m00 * nx * nx + 2 * m01 * nx * ny + m11 * ny * ny));
  }
};

// Resamples the photo on the footprint-frame grid of the planned stroke.
bool MakePatch(const cv::Mat& image, const SheetHomography& h, const PlannedStroke& stroke,
               double u_min, double u_max, double v_min, double v_max, double s, Patch* patch) {
  const double phi = stroke.direction_deg * kPi / 180.0;
  const double tx = std::cos(phi), ty = std::sin(phi);  // +v
  const double rx = std::sin(phi), ry = -std::cos(phi);  // +u
  const int cols = static_cast<int>(std::ceil((u_max - u_min) * s)) + 1;
  const int rows = static_cast<int>(std::ceil((v_max - v_min) * s)) + 1;
  // patch (col, row) -> sheet mm
  const cv::Matx33d sheet_from_patch(rx / s, tx / s, stroke.x_mm + u_min * rx + v_min * tx,
                                     ry / s, ty / s, stroke.y_mm + u_min * ry + v_min * ty, 0, 0, 1);
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = h.image_from_sheet[static_cast<std::size_t>(i)];
  const cv::Matx33d image_from_patch = image_from_sheet * sheet_from_patch;
  // The photo region the patch covers, converted to float alone.
  double x_lo = 1e18, x_hi = -1e18, y_lo = 1e18, y_hi = -1e18;
  for (double c : {0.0, cols - 1.0}) {
    for (double r : {0.0, rows - 1.0}) {
      const cv::Vec3d p = image_from_patch * cv::Vec3d(c, r, 1);
      x_lo = std::min(x_lo, p[0] / p[2]);
      x_hi = std::max(x_hi, p[0] / p[2]);
      y_lo = std::min(y_lo, p[1] / p[2]);
      y_hi = std::max(y_hi, p[1] / p[2]);
    }
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(x_lo)) - 2);
  const int y0 = std::max(0, static_cast<int>(std::floor(y_lo)) - 2);
  const int x1 = std::min(image.cols, static_cast<int>(std::ceil(x_hi)) + 3);
  const int y1 = std::min(image.rows, static_cast<int>(std::ceil(y_hi)) + 3);
  if (x1 - x0 < 8 || y1 - y0 < 8) return false;
  cv::Mat roi;
  image(cv::Rect(x0, y0, x1 - x0, y1 - y0)).convertTo(roi, CV_32F);
  cv::Mat raw;
  ResamplePatch(image, roi, x0, y0, image_from_patch, h.camera, cv::Size(cols, rows), &raw);
  // Lighting: plane through the paper pixels (the brightest), twice.
  std::vector<float> sample;
  for (int r = 0; r < rows; r += 3) {
    for (int c = 0; c < cols; c += 3) {
      const float x = raw.at<float>(r, c);
      if (std::isfinite(x)) sample.push_back(x);
    }
  }
  if (sample.size() < 100) return false;
  std::vector<float> sorted = sample;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() * 7 / 10, sorted.end());
  const double p70 = sorted[sorted.size() * 7 / 10];
  cv::Vec3d plane(p70, 0, 0);
  for (int pass = 0; pass < 3; ++pass) {
    // The normal equations a = sum f f^T, b = sum f x of f = (1, c, r),
    // summed element by element (Matx expressions per sample cost more
    // than the sums): the same products, added in the same order.
    double s1 = 0, sc = 0, sr = 0, scc = 0, scr = 0, srr = 0, sx = 0, scx = 0, srx = 0;
    for (int r = 0; r < rows; r += 3) {
      for (int c = 0; c < cols; c += 3) {
        const float x = raw.at<float>(r, c);
        if (!std::isfinite(x)) continue;
        const double expected = plane[0] + plane[1] * c + plane[2] * r;
        if (x < 0.88 * expected || x > 1.12 * expected) continue;
        const double fc = c, fr = r, fx = x;
        s1 += 1.0;
        sc += fc;
        sr += fr;
        scc += fc * fc;
        scr += fc * fr;
        srr += fr * fr;
        sx += fx;
        scx += fc * fx;
        srx += fr * fx;
      }
    }
    const cv::Matx33d a(s1, sc, sr, sc, scc, scr, sr, scr, srr);
    const cv::Vec3d b(sx, scx, srx);
    if (cv::determinant(a) == 0) return false;
    plane = a.solve(b, cv::DECOMP_CHOLESKY);
  }
  patch->r.create(rows, cols, CV_32F);
  // The plane's part along a row once: plane[0] + plane[1] c + plane[2] r
  // is (plane[0] + plane[1] c) + plane[2] r, the same sum.
  std::vector<double> along_row(static_cast<std::size_t>(cols));
  for (int c = 0; c < cols; ++c) along_row[static_cast<std::size_t>(c)] = plane[0] + plane[1] * c;
  for (int r = 0; r < rows; ++r) {
    float* out = patch->r.ptr<float>(r);
    const float* in = raw.ptr<float>(r);
    const double across = plane[2] * r;
    for (int c = 0; c < cols; ++c) {
      const double bg = along_row[static_cast<std::size_t>(c)] + across;
      out[c] = std::isfinite(in[c]) && bg > 1 ? static_cast<float>(in[c] / bg) : 1.0f;
    }
  }
  {
    const double c = 0.5 * (cols - 1), r = 0.5 * (rows - 1);
    const auto map = [&](double x, double y, double* px, double* py) {
      const cv::Vec3d q = image_from_patch * cv::Vec3d(x, y, 1);
      *px = q[0] / q[2];
      *py = q[1] / q[2];
    };
    double x0, y0, x1, y1, x2, y2;
    map(c, r, &x0, &y0);
    map(c + 1, r, &x1, &y1);
    map(c, r + 1, &x2, &y2);
    const cv::Matx22d jac(x1 - x0, x2 - x0, y1 - y0, y2 - y0);
    const cv::Matx22d inv = jac.inv();
    const cv::Matx22d m = inv * inv.t();
    patch->m00 = m(0, 0);
    patch->m01 = m(0, 1);
    patch->m11 = m(1, 1);
  }
  patch->s = s;
  patch->u0 = u_min;
  patch->v0 = v_min;
  return true;
}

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
  // Sets a flag and says why, in words and figures (shown to the operator).
  const auto flag = [&](std::uint32_t bit, const std::string& why) {
    e.flags |= bit;
    if (!e.why.empty()) e.why += "; ";
    e.why += why;
  };
  const auto figure = [](double x) {
    std::ostringstream out;
    out << std::setprecision(3) << x;
    return out.str();
  };
  const auto missing = [&](std::uint32_t more, const std::string& why) {
    flag(kFlagMissing | more, why);
    e.found = false;
    e.outline.clear();
    for (Point2& p : e.vertices) p = {kNaN, kNaN};
    e.quality = kNaN;
    return e;
  };
  // Checks failed so far beyond what a measurement survives (the outline
  // mostly a guess): the footprint is then given as missing, with the
  // reasons, not as vertices a model would be fitted to.
  bool guess = false;
  const double u_min = -o.side_margin_mm;
  const double u_max = ref_offset + ref_length + 3.0;
  const double v_min = -stroke.length_mm - 4.0;
  const double v_max = o.end_margin_mm;
  Patch p;
  if (!MakePatch(image, h, stroke, u_min, u_max, v_min, v_max, o.patch_px_per_mm, &p)) {
    return missing(0, "the photo does not cover the stroke");
  }
  const double sigma_px = std::max(0.5, o.smoothing_mm * p.s);
  cv::GaussianBlur(p.r, p.smooth, cv::Size(0, 0), sigma_px);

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
  cv::Mat gy;
  cv::Sobel(p.smooth, gy, CV_32F, 0, 1, 3);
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
  cv::Mat gx;
  cv::Sobel(p.smooth, gx, CV_32F, 1, 0, 3);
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
    guess |= e.edge_fraction < 0.5;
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
      guess |= worst_sag > 0.2;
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
  // The outline refined by a model of the footprint's pixels: edges, tip,
  // levels, blur and halo fitted at once.
  if (o.refine) {
    RefinementProblem problem;
    problem.reflectance = p.r;
    {
      // Not the pixels of another stroke's ink or of the reference line.
      cv::Mat other = ink & ~body;
      const int grow = std::max(1, static_cast<int>(std::lround(0.3 * p.s)));
      cv::dilate(other, other, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
      problem.usable = ~other;
    }
    problem.px_per_mm = p.s;
    for (const Point2& q : smoothed) problem.outline.emplace_back(p.Col(q.u + u_origin), p.Row(q.v + v_ref));
    problem.tip = static_cast<std::size_t>(Rearmost(smoothed) - smoothed.begin());
    problem.left = {left_side.at0, left_side.slope};
    problem.right = {right_side.at0, right_side.slope};
    problem.blur_col_px = blur_u;
    problem.blur_row_px = blur_v;
    problem.photo_px_per_patch_px = 1.0 / std::sqrt(p.BlurScale(1.0, 0.0) * p.BlurScale(0.0, 1.0));
    const RefinementResult refined = RefineFootprintOutline(problem, o.refinement);
    if (refined.ok) {
      // About one point per patch pixel of outline, as before.
      std::vector<Point2> outline_mm;
      for (std::size_t i = 0; i < refined.outline.size(); i += 2) {
        outline_mm.push_back({p.U(refined.outline[i].x) - u_origin, p.V(refined.outline[i].y) - v_ref});
      }
      if (outline_mm.size() >= 16) smoothed = std::move(outline_mm);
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
      guess = true;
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
      guess |= std::abs(v_tip_contour - v_tip_rays) > 1.0;
    }
    if (std::abs(v_tip_contour - v_tip_line) > 0.3 && !rays_agree) {
      flag(kFlagIrregularOutline, "tip " + figure(v_tip_contour - v_tip_line) +
                                      " mm from the centre line's darkening step");
    }
    if (std::abs(e.vertices[4].v - v_front_line) > 0.2) {
      flag(kFlagIrregularOutline, "bottom " + figure(e.vertices[4].v - v_front_line) +
                                      " mm from the body's front end");
      guess |= std::abs(e.vertices[4].v - v_front_line) > 1.0;
    }
  }
  if (guess) return missing(kFlagIrregularOutline, "too uncertain to give");
  e.outline = std::move(smoothed);
  e.found = true;
  // Quality in [0, 1]: contrast, edges found, agreement with the plan.
  const double contrast_term = std::min(1.0, 0.5 * o.max_edge_se_mm / edge_se_mm);
  const double plan_term = std::exp(-std::hypot(u_path, v_ref) / o.max_plan_offset_mm);
  e.quality = contrast_term * e.edge_fraction * (0.5 + 0.5 * plan_term);
  return e;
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
  // An exception in a worker thread would end the process: the stroke is
  // given as missing, with the reason, and the others are extracted.
  const auto work = [&] {
    for (std::size_t i = next++; i < strokes.size(); i = next++) {
      try {
        out[i] = ExtractOne(image, homography, strokes[i], reference_offset_mm, reference_length_mm,
                            options);
      } catch (const std::exception& e) {
        FootprintExtraction& failed = out[i] = FootprintExtraction();
        failed.stroke = strokes[i].stroke;
        for (Point2& p : failed.vertices) p = {kNaN, kNaN};
        failed.quality = kNaN;
        failed.dwell_x_mm = strokes[i].x_mm;
        failed.dwell_y_mm = strokes[i].y_mm;
        failed.reference_end_offset_across_mm = kNaN;
        failed.flags = kFlagMissing;
        failed.why = std::string("extraction failed: ") + e.what();
        std::replace(failed.why.begin(), failed.why.end(), '\n', ' ');
      }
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
