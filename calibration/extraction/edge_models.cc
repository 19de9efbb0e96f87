#include "calibration/extraction/edge_models.h"

#include <algorithm>
#include <cmath>

namespace brushlab::extraction {
namespace {

// Solve2's relative damping of the diagonal (keeps a nearly singular system
// finite) and the determinant below which it is singular.
constexpr double kSolve2Damping = 1e-9;
constexpr double kSolve2MinDeterminant = 1e-300;

// FitBlurredStep: fewest samples (four parameters and some redundancy),
// Gauss-Newton iterations (it converges in 3-6 from the sides' start),
// the largest step of the edge and of sigma per iteration in sigmas (a
// trust region: far from the edge the Jacobian is flat), the least sigma
// in samples plus an absolute floor (sigma must stay > 0), and the
// convergence threshold in samples.
constexpr std::size_t kStepFitMinSamples = 6;
constexpr int kStepFitMaxIterations = 12;
constexpr double kStepFitMaxEdgeStep = 2.0;
constexpr double kStepFitMaxSigmaStep = 0.5;
constexpr double kStepFitMinSigmaSamples = 0.05;
constexpr double kStepFitMinSigma = 1e-3;
constexpr double kStepFitConverged = 1e-4;

// FitEdgeProfile: an outer edge counts while it lies within this many
// sigmas beyond the profile's end (its blur still reaches the samples);
// two steps closer than kMergeSigmas are one; the scan's step is a
// quarter sigma (the rms is smooth in e1 on that scale) but at least
// kMinScanStep samples' units; the golden section's iterations shrink
// the bracket by 0.618^14 ~ 1e-3.
constexpr double kOuterReachSigmas = 2.5;
constexpr double kMergeSigmas = 0.5;
constexpr double kScanStepSigmas = 0.25;
constexpr double kMinScanStep = 0.05;
constexpr int kGoldenIterations = 14;
constexpr double kGolden = 0.6180339887498949;

// 1 / sqrt(2) and 1 / sqrt(2 pi).
constexpr double kInvSqrt2 = 0.70710678118654752;
constexpr double kInvSqrt2Pi = 0.39894228040143268;

}  // namespace

NormalTable::NormalTable() : cdf(kSize), pdf(kSize) {
  for (int i = 0; i < kSize; ++i) {
    const double z = -kRange + static_cast<double>(i) / kPerUnit;
    cdf[static_cast<std::size_t>(i)] = 0.5 * std::erfc(-z * kInvSqrt2);
    pdf[static_cast<std::size_t>(i)] = kInvSqrt2Pi * std::exp(-0.5 * z * z);
  }
  cdf_steps.resize(kSize);
  for (int i = 0; i < kSize; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    // The last entry is never read past: a z below kRange lands on i <= kSize - 2.
    cdf_steps[k] = {cdf[k], i + 1 < kSize ? cdf[k + 1] - cdf[k] : 0.0};
  }
}

const NormalTable& Normal() {
  static const NormalTable table;
  return table;
}

bool Solve2(double a, double b, double c, double p, double q, double* x, double* y) {
  a *= 1.0 + kSolve2Damping;
  c *= 1.0 + kSolve2Damping;
  const double det = a * c - b * b;
  if (!(std::abs(det) > kSolve2MinDeterminant)) return false;
  *x = (c * p - b * q) / det;
  *y = (a * q - b * p) / det;
  return std::isfinite(*x) && std::isfinite(*y);
}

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

StepFit FitBlurredStep(const std::vector<double>& y, double x0, double dx, double edge, double sigma) {
  StepFit f;
  const std::size_t n = y.size();
  if (n < kStepFitMinSamples) return f;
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
  for (int it = 0; it < kStepFitMaxIterations; ++it) {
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
    de = std::clamp(de, -kStepFitMaxEdgeStep * sigma, kStepFitMaxEdgeStep * sigma);
    ds = std::clamp(ds, -kStepFitMaxSigmaStep * sigma, kStepFitMaxSigmaStep * sigma);
    edge += de;
    sigma = std::max(kStepFitMinSigmaSamples * std::abs(dx) + kStepFitMinSigma, sigma + ds);
    if (std::abs(de) < kStepFitConverged * std::abs(dx) && std::abs(ds) < kStepFitConverged * std::abs(dx)) break;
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

EdgeFit FitEdgeProfile(const std::vector<double>& y, double x0, double dx, double sigma, double outer,
                       double lo, double hi, double fixed_body) {
  const std::size_t n = y.size();
  const double x_end = x0 + (n - 1) * dx;
  // An outer edge behind the search's start (the body's side at the
  // footprint's widest part) leaves one step.
  const bool has_outer = std::isfinite(outer) && outer < x_end + kOuterReachSigmas * sigma && outer > lo;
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
  // The table once, not through Normal() per sample (the scan and the
  // golden section evaluate ~50 trial edges): the same lookups.
  const NormalTable::Entry* cdf = Normal().cdf_steps.data();
  const auto fit_at = [&](double e1) {
    EdgeFit f;
    const bool given = std::isfinite(fixed_body) && has_outer;
    const double e = given ? std::min(e1, outer) : e1;
    f.edge = e;
    double s_1 = 0, s_11 = 0, s_12 = 0, s_1y = 0;
    if (has_outer) {
      for (std::size_t k = 0; k < n; ++k) {
        const double p1 = NormalTable::Lookup(cdf, (xs[k] - e) * inv_sigma, 0.0, 1.0);
        s_1 += p1;
        s_11 += p1 * p1;
        s_12 += p1 * p2[k];
        s_1y += p1 * y[k];
      }
    } else {
      // No outer step: p2 is 0 and s_12 is read by neither system.
      for (std::size_t k = 0; k < n; ++k) {
        const double p1 = NormalTable::Lookup(cdf, (xs[k] - e) * inv_sigma, 0.0, 1.0);
        s_1 += p1;
        s_11 += p1 * p1;
        s_1y += p1 * y[k];
      }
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
      f.beyond = outer - e > kMergeSigmas * sigma ? B : paper;
      f.rms = std::sqrt(sse / n);
      f.ok = true;
      return f;
    }
    // Two steps only while they are apart; closer, they are one.
    const bool two = has_outer && outer - e > kMergeSigmas * sigma;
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
  const double step = std::max(kMinScanStep, kScanStepSigmas * sigma);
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
  double c = b - kGolden * (b - a), d = a + kGolden * (b - a);
  EdgeFit fc = fit_at(c), fd = fit_at(d);
  for (int it = 0; it < kGoldenIterations; ++it) {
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

}  // namespace brushlab::extraction
