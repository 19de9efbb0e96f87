#include "calibration/extraction/edge_models.h"

#include <algorithm>
#include <cmath>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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
// The scan's trial edges are taken in batches of this many (on the stack;
// a longer scan takes several).
constexpr int kScanBatch = 64;
constexpr double kGolden = 0.6180339887498949;

// 1 / sqrt(2) and 1 / sqrt(2 pi).
constexpr double kInvSqrt2 = 0.70710678118654752;
constexpr double kInvSqrt2Pi = 0.39894228040143268;


// FitEdgeProfile's sums over the samples for one trial edge e (already
// held at the outer step where the body's level is given): of p1 =
// Phi((x_k - e) / sigma), p1^2, p1 p2_k and p1 y_k.
struct TrialSums {
  double e = 0, s_1 = 0, s_11 = 0, s_12 = 0, s_1y = 0;
};

// What the sums read: the samples' places, the outer step's column (0
// without one), the samples, and the table.
struct ProfileColumns {
  const double* xs = nullptr;
  const double* p2 = nullptr;
  const double* y = nullptr;
  std::size_t n = 0;
  double inv_sigma = 0;
  bool has_outer = false;
  const NormalTable::Entry* cdf = nullptr;
};

void SumTrial(const ProfileColumns& c, TrialSums* t) {
  const double e = t->e;
  double s_1 = 0, s_11 = 0, s_12 = 0, s_1y = 0;
  if (c.has_outer) {
    for (std::size_t k = 0; k < c.n; ++k) {
      const double p1 = NormalTable::Lookup(c.cdf, (c.xs[k] - e) * c.inv_sigma, 0.0, 1.0);
      s_1 += p1;
      s_11 += p1 * p1;
      s_12 += p1 * c.p2[k];
      s_1y += p1 * c.y[k];
    }
  } else {
    // No outer step: p2 is 0 and s_12 is read by neither system.
    for (std::size_t k = 0; k < c.n; ++k) {
      const double p1 = NormalTable::Lookup(c.cdf, (c.xs[k] - e) * c.inv_sigma, 0.0, 1.0);
      s_1 += p1;
      s_11 += p1 * p1;
      s_1y += p1 * c.y[k];
    }
  }
  t->s_1 = s_1;
  t->s_11 = s_11;
  t->s_12 = s_12;
  t->s_1y = s_1y;
}

#if defined(__x86_64__)
// Four trial edges at once, one per AVX2 lane; two per SSE2 lane pair.
// Per lane the same operations in the same order as SumTrial (Lookup's
// branches as masks: below and NaN 0, above 1, between the entry plus its
// fraction of the step; no fused multiply-add), so the same values: the
// lanes' chains of sums interleave, which is what makes it faster.
__attribute__((target("avx2"))) void SumTrials4(const ProfileColumns& c, TrialSums* t) {
  const __m256d e = _mm256_set_pd(t[3].e, t[2].e, t[1].e, t[0].e), inv = _mm256_set1_pd(c.inv_sigma);
  const __m256d range = _mm256_set1_pd(NormalTable::kRange), minus_range = _mm256_set1_pd(-NormalTable::kRange);
  const __m256d per_unit = _mm256_set1_pd(NormalTable::kPerUnit), one = _mm256_set1_pd(1.0);
  __m256d s_1 = _mm256_setzero_pd(), s_11 = _mm256_setzero_pd(), s_12 = _mm256_setzero_pd(),
          s_1y = _mm256_setzero_pd();
  for (std::size_t k = 0; k < c.n; ++k) {
    const __m256d z = _mm256_mul_pd(_mm256_sub_pd(_mm256_set1_pd(c.xs[k]), e), inv);
    const __m256d above_low = _mm256_cmp_pd(z, minus_range, _CMP_GT_OQ);
    const __m256d inside = _mm256_and_pd(above_low, _mm256_cmp_pd(z, range, _CMP_LT_OQ));
    const __m256d x = _mm256_and_pd(inside, _mm256_mul_pd(_mm256_add_pd(z, range), per_unit));
    const __m128i i = _mm256_cvttpd_epi32(x);
    const __m256d f = _mm256_sub_pd(x, _mm256_cvtepi32_pd(i));
    // The four entries read one by one (a gather is slower here), then
    // their values and steps gathered into lanes.
    const __m128d e0 = _mm_loadu_pd(&c.cdf[_mm_cvtsi128_si32(i)].value);
    const __m128d e1 = _mm_loadu_pd(&c.cdf[_mm_extract_epi32(i, 1)].value);
    const __m128d e2 = _mm_loadu_pd(&c.cdf[_mm_extract_epi32(i, 2)].value);
    const __m128d e3 = _mm_loadu_pd(&c.cdf[_mm_extract_epi32(i, 3)].value);
    const __m256d value = _mm256_set_m128d(_mm_unpacklo_pd(e2, e3), _mm_unpacklo_pd(e0, e1));
    const __m256d step = _mm256_set_m128d(_mm_unpackhi_pd(e2, e3), _mm_unpackhi_pd(e0, e1));
    const __m256d looked_up = _mm256_add_pd(value, _mm256_mul_pd(f, step));
    const __m256d p1 =
        _mm256_or_pd(_mm256_and_pd(inside, looked_up), _mm256_andnot_pd(inside, _mm256_and_pd(above_low, one)));
    s_1 = _mm256_add_pd(s_1, p1);
    s_11 = _mm256_add_pd(s_11, _mm256_mul_pd(p1, p1));
    if (c.has_outer) s_12 = _mm256_add_pd(s_12, _mm256_mul_pd(p1, _mm256_set1_pd(c.p2[k])));
    s_1y = _mm256_add_pd(s_1y, _mm256_mul_pd(p1, _mm256_set1_pd(c.y[k])));
  }
  double lanes[4][4];
  _mm256_storeu_pd(lanes[0], s_1);
  _mm256_storeu_pd(lanes[1], s_11);
  _mm256_storeu_pd(lanes[2], s_12);
  _mm256_storeu_pd(lanes[3], s_1y);
  for (int j = 0; j < 4; ++j) {
    t[j].s_1 = lanes[0][j];
    t[j].s_11 = lanes[1][j];
    t[j].s_12 = lanes[2][j];
    t[j].s_1y = lanes[3][j];
  }
}

void SumTrials2(const ProfileColumns& c, TrialSums* t) {
  const __m128d e = _mm_set_pd(t[1].e, t[0].e), inv = _mm_set1_pd(c.inv_sigma);
  const __m128d range = _mm_set1_pd(NormalTable::kRange), minus_range = _mm_set1_pd(-NormalTable::kRange);
  const __m128d per_unit = _mm_set1_pd(NormalTable::kPerUnit), one = _mm_set1_pd(1.0);
  __m128d s_1 = _mm_setzero_pd(), s_11 = _mm_setzero_pd(), s_12 = _mm_setzero_pd(), s_1y = _mm_setzero_pd();
  for (std::size_t k = 0; k < c.n; ++k) {
    const __m128d z = _mm_mul_pd(_mm_sub_pd(_mm_set1_pd(c.xs[k]), e), inv);
    const __m128d above_low = _mm_cmpgt_pd(z, minus_range);
    const __m128d inside = _mm_and_pd(above_low, _mm_cmplt_pd(z, range));
    const __m128d x = _mm_and_pd(inside, _mm_mul_pd(_mm_add_pd(z, range), per_unit));
    const __m128i i = _mm_cvttpd_epi32(x);
    const __m128d f = _mm_sub_pd(x, _mm_cvtepi32_pd(i));
    const __m128d entry_a = _mm_loadu_pd(&c.cdf[_mm_cvtsi128_si32(i)].value);
    const __m128d entry_b = _mm_loadu_pd(&c.cdf[_mm_cvtsi128_si32(_mm_shuffle_epi32(i, 1))].value);
    const __m128d value = _mm_unpacklo_pd(entry_a, entry_b), step = _mm_unpackhi_pd(entry_a, entry_b);
    const __m128d looked_up = _mm_add_pd(value, _mm_mul_pd(f, step));
    const __m128d p1 = _mm_or_pd(_mm_and_pd(inside, looked_up), _mm_andnot_pd(inside, _mm_and_pd(above_low, one)));
    s_1 = _mm_add_pd(s_1, p1);
    s_11 = _mm_add_pd(s_11, _mm_mul_pd(p1, p1));
    if (c.has_outer) s_12 = _mm_add_pd(s_12, _mm_mul_pd(p1, _mm_set1_pd(c.p2[k])));
    s_1y = _mm_add_pd(s_1y, _mm_mul_pd(p1, _mm_set1_pd(c.y[k])));
  }
  double lanes[4][2];
  _mm_storeu_pd(lanes[0], s_1);
  _mm_storeu_pd(lanes[1], s_11);
  _mm_storeu_pd(lanes[2], s_12);
  _mm_storeu_pd(lanes[3], s_1y);
  for (int j = 0; j < 2; ++j) {
    t[j].s_1 = lanes[0][j];
    t[j].s_11 = lanes[1][j];
    t[j].s_12 = lanes[2][j];
    t[j].s_1y = lanes[3][j];
  }
}

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
#endif

// SumTrial for `count` trial edges, as many at once as the processor
// takes: the same values.
void SumTrials(const ProfileColumns& c, TrialSums* t, int count) {
  int j = 0;
#if defined(__x86_64__)
  if (HasAvx2()) {
    for (; j + 4 <= count; j += 4) SumTrials4(c, t + j);
    if (count - j >= 2) {
      // Two or three left: four lanes cost hardly more than two (the
      // spare lanes sum the first one again, and are dropped).
      TrialSums rest[4];
      for (int k = 0; k < 4; ++k) rest[k] = t[j + (k < count - j ? k : 0)];
      SumTrials4(c, rest);
      for (int k = 0; j + k < count; ++k) t[j + k] = rest[k];
      j = count;
    }
  }
  for (; j + 2 <= count; j += 2) SumTrials2(c, t + j);
#endif
  for (; j < count; ++j) SumTrial(c, t + j);
}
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
  const bool given = std::isfinite(fixed_body) && has_outer;
  ProfileColumns columns;
  columns.xs = xs.data();
  columns.p2 = p2.data();
  columns.y = y.data();
  columns.n = n;
  columns.inv_sigma = inv_sigma;
  columns.has_outer = has_outer;
  columns.cdf = Normal().cdf_steps.data();
  // A trial edge e1: held at the outer step where the body's level is given.
  const auto trial = [&](double e1) {
    TrialSums t;
    t.e = given ? std::min(e1, outer) : e1;
    return t;
  };
  const auto fit_of = [&](const TrialSums& t) {
    EdgeFit f;
    const double e = t.e;
    f.edge = e;
    const double s_1 = t.s_1, s_11 = t.s_11, s_12 = t.s_12, s_1y = t.s_1y;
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
  const auto fit_at = [&](double e1) {
    TrialSums t = trial(e1);
    SumTrial(columns, &t);
    return fit_of(t);
  };
  // The scan: its trial edges (the same additions as stepping through
  // them) summed several at a time, then read in order.
  double best_e = kNaN;
  TrialSums batch[kScanBatch];
  double batch_e[kScanBatch];
  for (double e = lo; e <= hi;) {
    int trials = 0;
    for (; e <= hi && trials < kScanBatch; e += step) {
      batch_e[trials] = e;
      batch[trials++] = trial(e);
    }
    SumTrials(columns, batch, trials);
    for (int t = 0; t < trials; ++t) {
      const EdgeFit f = fit_of(batch[t]);
      if (f.ok && f.beyond > f.inside && (!best.ok || f.rms < best.rms)) {
        best = f;
        best_e = batch_e[t];
      }
    }
  }
  if (!best.ok) return best;
  // The golden section, two iterations per round: the next point and
  // both of the points the iteration after it may need, summed together;
  // the comparisons then take the same path, on the same values, as one
  // iteration at a time.
  double a = std::max(lo, best_e - step), b = std::min(hi, best_e + step);
  double c = b - kGolden * (b - a), d = a + kGolden * (b - a);
  TrialSums ends[2] = {trial(c), trial(d)};
  SumTrials(columns, ends, 2);
  EdgeFit fc = fit_of(ends[0]), fd = fit_of(ends[1]);
  const auto c_side = [](const EdgeFit& fc, const EdgeFit& fd) { return fc.ok && (!fd.ok || fc.rms < fd.rms); };
  // One iteration, given the new point's sums (c_side: the bracket
  // shrinks to [a, d] and c is new; else to [c, b] and d is).
  const auto iterate = [&](bool toward_c, const TrialSums& sums) {
    if (toward_c) {
      b = d;
      d = c;
      fd = fc;
      c = b - kGolden * (b - a);
      fc = fit_of(sums);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + kGolden * (b - a);
      fd = fit_of(sums);
    }
  };
  for (int it = 0; it < kGoldenIterations;) {
    const bool first = c_side(fc, fd);
    // The bracket after this iteration, and its new point.
    const double a1 = first ? a : c, b1 = first ? d : b;
    const double c1 = first ? b1 - kGolden * (b1 - a1) : d;
    const double d1 = first ? c : a1 + kGolden * (b1 - a1);
    TrialSums round[3] = {trial(first ? c1 : d1), {}, {}};
    int count = 1;
    if (it + 1 < kGoldenIterations) {
      // The next iteration's new point either way.
      const double b2 = d1, a2 = c1;
      round[1] = trial(b2 - kGolden * (b2 - a1));  // toward c: [a1, d1]
      round[2] = trial(a2 + kGolden * (b1 - a2));  // toward d: [c1, b1]
      count = 3;
    }
    SumTrials(columns, round, count);
    iterate(first, round[0]);
    ++it;
    if (it < kGoldenIterations) {
      const bool second = c_side(fc, fd);
      iterate(second, second ? round[1] : round[2]);
      ++it;
    }
  }
  const EdgeFit f = fit_at(0.5 * (a + b));
  if (f.ok && f.beyond > f.inside && f.rms <= best.rms) best = f;
  best.ok = best.edge > x0 && best.edge < x_end;
  return best;
}

}  // namespace brushlab::extraction
