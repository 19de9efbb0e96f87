#pragma once

// Edge models of the footprint extraction (internal to the calibration
// library).
//
// An edge in the photo is a step in reflectance blurred by the lens, the ink's
// bleed and the resampling: close to a Gaussian-blurred step,
// lo + (hi - lo) Phi((x - edge) / sigma). The footprint's edge is either one
// such step (footprint to paper, ahead of its widest part) or two (footprint
// to body, then body to paper: behind its widest part the body, swept by the
// footprints before it, runs beside it out to its straight sides).

#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"

namespace brushlab::extraction {

// The standard normal's distribution and density, tabulated (the fits
// evaluate them millions of times per photo), linear between entries
// 1/kPerUnit apart: errors below 1e-6.
struct NormalTable {
  // |z| beyond which the distribution is 0 or 1 (to 1e-15).
  static constexpr double kRange = 8.0;
  static constexpr int kPerUnit = 512;
  static constexpr int kSize = static_cast<int>(2 * kRange * kPerUnit) + 2;
  std::vector<double> cdf, pdf;
  // The distribution again, each entry with the step to the next one
  // (cdf[i + 1] - cdf[i], the same difference Lookup takes): one read per
  // lookup in the edge fit's inner loop, the same values.
  struct Entry {
    double value, step;
  };
  std::vector<Entry> cdf_steps;
  NormalTable();
  static double Lookup(const std::vector<double>& t, double z, double below, double above) {
    if (!(z > -kRange)) return below;
    if (!(z < kRange)) return above;
    const double x = (z + kRange) * kPerUnit;
    const int i = static_cast<int>(x);
    const double f = x - i;
    return t[static_cast<std::size_t>(i)] + f * (t[static_cast<std::size_t>(i) + 1] - t[static_cast<std::size_t>(i)]);
  }
  // Lookup of `cdf` through cdf_steps: the same value.
  static double Lookup(const Entry* t, double z, double below, double above) {
    if (!(z > -kRange)) return below;
    if (!(z < kRange)) return above;
    const double x = (z + kRange) * kPerUnit;
    const int i = static_cast<int>(x);
    const double f = x - i;
    return t[i].value + f * t[i].step;
  }
};
const NormalTable& Normal();
inline double Phi(double z) { return NormalTable::Lookup(Normal().cdf, z, 0.0, 1.0); }
inline double PhiDensity(double z) { return NormalTable::Lookup(Normal().pdf, z, 0.0, 0.0); }

// Solves the 2x2 system [a b; b c] x = (p, q) with a little damping; false
// if singular.
bool Solve2(double a, double b, double c, double p, double q, double* x, double* y);

// Solves the 3x3 system a x = b by Cramer's rule; false if singular. This
// is what cv::solve does for a 3x3 system (its small-matrix path, the same
// operations in the same order, so the fits keep their exact results),
// without the Mat headers it builds at each call: the edge fit solves
// millions of these per photo.
bool Solve3(const cv::Matx33d& a, const cv::Vec3d& b, cv::Vec3d* x);

// One blurred step fitted to samples y[k] at x = x0 + k dx: edge and sigma
// by Gauss-Newton from the given start, the two levels by linear least
// squares at each step. ok: converged with the edge inside the samples.
struct StepFit {
  bool ok = false;
  double edge = 0, sigma = 0, lo = 0, hi = 0, rms = 0;
};
StepFit FitBlurredStep(const std::vector<double>& y, double x0, double dx, double edge, double sigma);

// The footprint's edge on a profile y[k] at x = x0 + k dx (outward), the
// blur `sigma` known: a step at e1 from the footprint's level to the level
// outside it, and, when the body's paper edge lies further out on this
// normal (at `outer`, known from the body's straight sides; NaN or beyond
// the profile: none), a second step there from the body to the paper. The
// levels are fitted (linear least squares for each e1, so the ink's slow
// unevenness does not bias the edge), or the body's given (`fixed_body`);
// e1 by a scan then golden section, over [lo, hi]. The outer step's place
// is measured, not fitted: fitted, two steps could stand in for one
// anywhere between them. ok: the edge found inside the profile.
struct EdgeFit {
  bool ok = false;
  double edge = 0;
  double inside = 0, beyond = 0;  // levels either side of e1
  double band = 0;                // outer - e1 when two steps were fitted
  double rms = 0;
};
EdgeFit FitEdgeProfile(const std::vector<double>& y, double x0, double dx, double sigma, double outer,
                       double lo, double hi, double fixed_body = kNaN);

}  // namespace brushlab::extraction
