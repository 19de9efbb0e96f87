#pragma once

// The tip fits' solver (tip_fit.cc, split_tip_fit.cc): Levenberg-Marquardt
// on Huber-weighted residuals over a fixed number of parameters. Included
// only by those fits' sources (it carries Eigen).

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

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
