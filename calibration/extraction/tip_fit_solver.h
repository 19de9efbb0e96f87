#pragma once

// What the tip fits (tip_fit.cc, split_tip_fit.cc) share: the model's rows
// seen through the blur along v, the levels to start from, Levenberg-
// Marquardt on Huber-weighted residuals over a fixed number of parameters,
// and the apex's standard errors. Included only by those fits' sources (it
// carries Eigen).

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/extraction_options.h"
#include "calibration/extraction/tip_fit.h"

namespace brushlab::extraction::tip_solver {

// The damping to start from (of the normal equations' diagonal), its change
// on a step taken or refused, the refusals in a row at which it gives up,
// and a ridge (of the diagonal's mean) that keeps a parameter the pixels
// hardly see (a cut below where the sides meet) from making the equations
// singular.
inline constexpr double kInitialDamping = 1e-3;
inline constexpr double kDampingDown = 0.3;
inline constexpr double kDampingUp = 4.0;
inline constexpr int kMaxRefusals = 8;
inline constexpr double kRidge = 1e-9;

// The apex's derivatives by central differences of this step (mm, and mm
// per mm for slopes).
inline constexpr double kApexStep = 1e-4;

template <int N>
using Vector = Eigen::Matrix<double, N, 1>;

// Fewest pixels per parameter.
inline constexpr int kPixelsPerParameter = 4;
// A robust scale or spread never below this (reflectance): noiseless drawn
// pixels.
inline constexpr double kMinScale = 1e-6;

// Why a fit of `parameters` parameters cannot start on `pixels` pixels
// around `what` under the blur (too few of them, or no blur); empty where
// it can.
inline std::string CannotFit(std::size_t pixels, int parameters, double blur_u_mm, double blur_v_mm,
                             const std::string& what) {
  if (pixels < static_cast<std::size_t>(kPixelsPerParameter * parameters)) {
    return "too few pixels around " + what + " (" + std::to_string(pixels) + ")";
  }
  if (!(blur_u_mm > 0 && blur_v_mm > 0)) return "no blur";
  return {};
}

// A tip model is drawn row by row along v (each row's ink blurred across)
// and seen through the blur along v: a pixel's value is its rows' values
// weighted by the Gaussian along v times the row step over sigma.
struct BlurredRows {
  // The rows (every o.row_step_blurs blurs, from the pixels' nearest less
  // the blur's reach to their farthest plus it), their step, the reach.
  std::vector<double> rows_v;
  double h = 0.0;
  double reach = 0.0;
  // The pixels' extent along v.
  double v_min = 0.0;
  double v_max = 0.0;
  // Per pixel: the first row within the blur's reach and where its weights
  // start in `weights`.
  std::vector<int> first_row;
  std::vector<int> weights_at;
  std::vector<float> weights;

  // Pixel i's weights' count.
  int Count(std::size_t i) const {
    return (i + 1 < weights_at.size() ? weights_at[i + 1] : static_cast<int>(weights.size())) - weights_at[i];
  }
};

// The rows and weights for `pixels` under the blur along v (blur_v_mm > 0,
// pixels not empty).
inline BlurredRows MakeBlurredRows(const std::vector<TipPixel>& pixels, double blur_v_mm, const TipFitOptions& o) {
  BlurredRows m;
  const double sv = blur_v_mm;
  m.reach = o.support_blurs * sv;
  m.h = o.row_step_blurs * sv;
  m.v_min = 1e30;
  m.v_max = -1e30;
  for (const TipPixel& px : pixels) {
    m.v_min = std::min(m.v_min, px.v);
    m.v_max = std::max(m.v_max, px.v);
  }
  const double v_lo = m.v_min - m.reach;
  for (double v = v_lo; v <= m.v_max + m.reach; v += m.h) m.rows_v.push_back(v);
  for (const TipPixel& px : pixels) {
    const int k0 = std::max(0, static_cast<int>(std::ceil((px.v - m.reach - v_lo) / m.h)));
    const int k1 =
        std::min(static_cast<int>(m.rows_v.size()) - 1, static_cast<int>(std::floor((px.v + m.reach - v_lo) / m.h)));
    m.first_row.push_back(k0);
    m.weights_at.push_back(static_cast<int>(m.weights.size()));
    for (int k = k0; k <= k1; ++k) {
      m.weights.push_back(static_cast<float>(PhiDensity((px.v - m.rows_v[static_cast<std::size_t>(k)]) / sv) * m.h / sv));
    }
  }
  return m;
}

// The body's level and the step to start from, by least squares with the
// model's shape given: the pixels' values against the model's derivative in
// the step (the shape's blurred ink), the body's level the intercept. False
// where the shape covers none of the pixels.
template <int N>
bool StartingLevels(const std::vector<TipPixel>& pixels, const std::vector<Vector<N>>& jacobian, int step_index,
                    double* body, double* step) {
  double s1 = 0, sc = 0, scc = 0, sy = 0, scy = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const double c = jacobian[i][step_index], y = pixels[i].value;
    s1 += 1;
    sc += c;
    scc += c * c;
    sy += y;
    scy += c * y;
  }
  return Solve2(s1, sc, scc, sy, scy, body, step);
}

// Minimises the Huber cost (TipHuberCost, its threshold o.huber_sigmas
// robust scales of the current residuals) from *x. evaluate(x, residual,
// jacobian) fills the residuals at x and, where jacobian is not null, their
// derivatives; admissible(trial) refuses a step whose parameters are no
// model (the damping then rises); converged(step) ends the descent after a
// step taken. Returns the iterations done, *residual and *jacobian left at
// the final *x.
template <int N, typename Evaluate, typename Admissible, typename Converged>
int MinimiseHuberCost(const TipFitOptions& o, const Evaluate& evaluate, const Admissible& admissible,
                      const Converged& converged, Vector<N>* x, std::vector<double>* residual,
                      std::vector<Vector<N>>* jacobian) {
  using Matrix = Eigen::Matrix<double, N, N>;
  double damping = kInitialDamping;
  evaluate(*x, residual, jacobian);
  int iterations = 0;
  for (; iterations < o.max_iterations; ++iterations) {
    const double threshold = o.huber_sigmas * TipRobustScale(*residual);
    Matrix a = Matrix::Zero();
    Vector<N> g = Vector<N>::Zero();
    for (std::size_t i = 0; i < residual->size(); ++i) {
      const double r = (*residual)[i];
      const double weight = std::abs(r) <= threshold ? 1.0 : threshold / std::abs(r);
      a.noalias() += weight * (*jacobian)[i] * (*jacobian)[i].transpose();
      g.noalias() += weight * r * (*jacobian)[i];
    }
    const double cost = TipHuberCost(*residual, threshold);
    const double ridge = kRidge * a.trace() / N;
    bool taken = false;
    Vector<N> step = Vector<N>::Zero();
    std::vector<double> trial_residual;
    for (int refusal = 0; refusal < kMaxRefusals && !taken; ++refusal) {
      Matrix damped = a;
      for (int j = 0; j < N; ++j) damped(j, j) += damping * a(j, j) + ridge;
      step = damped.ldlt().solve(g);
      const Vector<N> trial = *x + step;
      if (!admissible(trial)) {
        damping *= kDampingUp;
        continue;
      }
      evaluate(trial, &trial_residual, nullptr);
      if (TipHuberCost(trial_residual, threshold) < cost) {
        *x = trial;
        damping *= kDampingDown;
        taken = true;
      } else {
        damping *= kDampingUp;
      }
    }
    if (!taken) break;
    evaluate(*x, residual, jacobian);
    if (converged(step)) break;
  }
  return iterations;
}


// The fit's apex and how well the fit places it.
struct ApexUncertainty {
  double se_v_mm = 0.0;  // along v
  double se_u_mm = 0.0;  // across
  double sse = 0.0;      // the residuals' sum of squares
};

// The standard errors of apex(x) (a Point2) through the fit's covariance at
// x: the residuals' variance, alike over `correlated` pixels, and the apex's
// derivatives by central differences in the parameters `moving` (the
// others' derivatives taken as zero).
template <int N, typename Apex>
ApexUncertainty ApexStandardErrors(const std::vector<double>& residual, const std::vector<Vector<N>>& jacobian,
                                   const Vector<N>& x, double correlated, const std::vector<int>& moving,
                                   const Apex& apex) {
  using Matrix = Eigen::Matrix<double, N, N>;
  ApexUncertainty out;
  Matrix a = Matrix::Zero();
  for (std::size_t i = 0; i < residual.size(); ++i) {
    a.noalias() += jacobian[i] * jacobian[i].transpose();
    out.sse += residual[i] * residual[i];
  }
  const double n = static_cast<double>(residual.size());
  const double ridge = kRidge * a.trace() / N;
  for (int j = 0; j < N; ++j) a(j, j) += ridge;
  Vector<N> d = Vector<N>::Zero(), d_u = Vector<N>::Zero();
  for (int j : moving) {
    Vector<N> plus = x, minus = x;
    plus[j] += kApexStep;
    minus[j] -= kApexStep;
    const auto a_plus = apex(plus), a_minus = apex(minus);
    d[j] = (a_plus.v - a_minus.v) / (2 * kApexStep);
    d_u[j] = (a_plus.u - a_minus.u) / (2 * kApexStep);
  }
  const double variance = out.sse / std::max(1.0, n - N) * std::max(1.0, correlated);
  const auto solver = a.ldlt();
  out.se_v_mm = std::sqrt(std::max(0.0, variance * d.dot(solver.solve(d))));
  out.se_u_mm = std::sqrt(std::max(0.0, variance * d_u.dot(solver.solve(d_u))));
  return out;
}

}  // namespace brushlab::extraction::tip_solver
