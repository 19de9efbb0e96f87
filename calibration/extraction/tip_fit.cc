#include "calibration/extraction/tip_fit.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>

#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/tip_fit_solver.h"

namespace brushlab::extraction {
namespace {

// The parameters: the body's level, the step at the tip and its change
// along v (per mm), the left side's offset and slope, the right side's,
// the cut.
constexpr int kParameters = 8;
enum Parameter { kBody = 0, kStep, kStepSlope, kLeft0, kLeft1, kRight0, kRight1, kCut };
using Vector = Eigen::Matrix<double, kParameters, 1>;

// Below this a polynomial coefficient is zero (frame mm).
constexpr double kTinyCoefficient = 1e-12;

double Quadratic(const double c[3], double x) { return c[0] + c[1] * x + c[2] * x * x; }

using Model = tip_solver::BlurredRows;

// Residuals (pixel - model) and, if `jacobian`, the model's derivatives,
// for parameters `x`.
void Evaluate(const TipFitProblem& p, const Model& m, const Vector& x, double v_top, std::vector<double>* residual,
              std::vector<Vector>* jacobian) {
  const double left[3] = {x[kLeft0], x[kLeft1], p.left[2]};
  const double right[3] = {x[kRight0], x[kRight1], p.right[2]};
  const double v_meet = TipApex(p.v0, left, right, -1e30, v_top).v;
  const std::size_t nk = m.rows_v.size();
  std::vector<double> l(nk), r(nk), w(nk), dw(nk);
  for (std::size_t k = 0; k < nk; ++k) {
    const double xk = m.rows_v[k] - p.v0;
    l[k] = Quadratic(left, xk);
    r[k] = Quadratic(right, xk);
    // The row stands for [v - h/2, v + h/2]: the cut takes part of it.
    const double f = (m.rows_v[k] + 0.5 * m.h - x[kCut]) / m.h;
    w[k] = std::clamp(f, 0.0, 1.0);
    dw[k] = f > 0.0 && f < 1.0 ? -1.0 / m.h : 0.0;
    // Below where the sides meet the wedge has ended (a quadratic's sides
    // may part again further on).
    if (!(m.rows_v[k] >= v_meet) || !(r[k] > l[k])) w[k] = dw[k] = 0.0;
  }
  const double su = p.blur_u_mm;
  residual->resize(p.pixels.size());
  if (jacobian != nullptr) jacobian->resize(p.pixels.size());
  for (std::size_t i = 0; i < p.pixels.size(); ++i) {
    const TipPixel& px = p.pixels[i];
    double cover = 0, cover_x = 0, d_l0 = 0, d_l1 = 0, d_r0 = 0, d_r1 = 0, d_cut = 0;
    const int n = m.Count(i);
    for (int j = 0; j < n; ++j) {
      const std::size_t k = static_cast<std::size_t>(m.first_row[i] + j);
      if (w[k] == 0.0 && dw[k] == 0.0) continue;
      const double g = m.weights[static_cast<std::size_t>(m.weights_at[i] + j)];
      const double zl = (l[k] - px.u) / su, zr = (r[k] - px.u) / su;
      const double across = Phi(zr) - Phi(zl);
      const double xk = m.rows_v[k] - p.v0;
      const double step = x[kStep] + x[kStepSlope] * xk;
      cover += w[k] * g * across;
      cover_x += w[k] * g * across * xk;
      if (jacobian == nullptr) continue;
      const double gl = -w[k] * g * step * PhiDensity(zl) / su, gr = w[k] * g * step * PhiDensity(zr) / su;
      d_l0 += gl;
      d_l1 += gl * xk;
      d_r0 += gr;
      d_r1 += gr * xk;
      d_cut += dw[k] * g * across * step;
    }
    (*residual)[i] = px.value - (x[kBody] + x[kStep] * cover + x[kStepSlope] * cover_x);
    if (jacobian != nullptr) {
      Vector& d = (*jacobian)[i];
      d << 1.0, cover, cover_x, d_l0, d_l1, d_r0, d_r1, d_cut;
    }
  }
}

}  // namespace

double TipHuberCost(const std::vector<double>& residual, double threshold) {
  double cost = 0.0;
  for (double r : residual) {
    const double a = std::abs(r);
    cost += a <= threshold ? 0.5 * r * r : threshold * (a - 0.5 * threshold);
  }
  return cost;
}

double TipRobustScale(const std::vector<double>& residual) {
  std::vector<double> a(residual.size());
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = std::abs(residual[i]);
  if (a.empty()) return tip_solver::kMinScale;
  std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2), a.end());
  return std::max(tip_solver::kMinScale, kMadToSigma * a[a.size() / 2]);
}

Point2 TipApex(double v0, const double left[3], const double right[3], double v_cut, double v_top, bool* by_cut) {
  if (by_cut != nullptr) *by_cut = false;
  // The width r - l = c + b x + a x^2; the sides meet at its largest root
  // below the top, where it is positive.
  const double a = right[2] - left[2], b = right[1] - left[1], c = right[0] - left[0];
  const double x_top = v_top - v0;
  const auto width = [&](double x) { return c + b * x + a * x * x; };
  double x_meet = -std::numeric_limits<double>::infinity();
  if (width(x_top) > 0) {
    std::array<double, 2> roots = {kNaN, kNaN};
    if (std::abs(a) < kTinyCoefficient) {
      if (std::abs(b) > kTinyCoefficient) roots[0] = -c / b;
    } else {
      const double disc = b * b - 4 * a * c;
      if (disc >= 0) {
        const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
        roots = {q / a, std::abs(q) > kTinyCoefficient ? c / q : kNaN};
      }
    }
    for (double x : roots) {
      if (std::isfinite(x) && x < x_top) x_meet = std::max(x_meet, x);
    }
  } else {
    return {kNaN, kNaN};
  }
  const double v_meet = v0 + x_meet;
  if (!(v_cut < v_top)) return {kNaN, kNaN};
  const double v = std::max(v_meet, v_cut);
  if (!std::isfinite(v)) return {kNaN, kNaN};
  if (by_cut != nullptr) *by_cut = v_cut > v_meet;
  const double x = v - v0;
  return {0.5 * (Quadratic(left, x) + Quadratic(right, x)), v};
}

TipFit FitTip(const TipFitProblem& p, const TipFitOptions& o) {
  TipFit out;
  out.v0 = p.v0;
  out.pixels = static_cast<int>(p.pixels.size());
  out.failure = tip_solver::CannotFit(p.pixels.size(), kParameters, p.blur_u_mm, p.blur_v_mm, "the tip");
  if (!out.failure.empty()) return out;
  // The rows, and each pixel's weights on those within the blur's reach.
  const Model m = tip_solver::MakeBlurredRows(p.pixels, p.blur_v_mm, o);
  const double reach = m.reach, v_min = m.v_min, v_max = m.v_max, v_lo = v_min - reach;
  // The wedge beyond the window's top still has two sides: they are taken
  // to meet below it.
  const double v_top = v_max + reach;
  Vector x;
  x << 0.0, 0.0, 0.0, p.left[0], p.left[1], p.right[0], p.right[1], std::max(p.v_cut, v_lo - reach);
  if (!std::isfinite(TipApex(p.v0, p.left, p.right, x[kCut], v_top).v)) {
    out.failure = "the sides to start from do not bound a tip";
    return out;
  }
  // The levels to start from, by least squares with the wedge given.
  std::vector<double> residual;
  std::vector<Vector> jacobian;
  {
    Evaluate(p, m, x, v_top, &residual, &jacobian);
    if (!tip_solver::StartingLevels<kParameters>(p.pixels, jacobian, kStep, &x[kBody], &x[kStep])) {
      out.failure = "the wedge covers none of the pixels";
      return out;
    }
  }
  const auto evaluate = [&](const Vector& y, std::vector<double>* r, std::vector<Vector>* j) {
    Evaluate(p, m, y, v_top, r, j);
  };
  const auto admissible = [&](const Vector& trial) {
    return std::isfinite(TipApex(p.v0, std::array{trial[kLeft0], trial[kLeft1], p.left[2]}.data(),
                                 std::array{trial[kRight0], trial[kRight1], p.right[2]}.data(), trial[kCut], v_top)
                             .v);
  };
  // How far the sides moved within the window, and the cut.
  const double window = v_max - v_min;
  const auto converged = [&](const Vector& step) {
    const double moved = std::max({std::abs(step[kLeft0]) + std::abs(step[kLeft1]) * window,
                                   std::abs(step[kRight0]) + std::abs(step[kRight1]) * window, std::abs(step[kCut])});
    return moved < o.convergence_mm;
  };
  out.iterations = tip_solver::MinimiseHuberCost<kParameters>(o, evaluate, admissible, converged, &x, &residual, &jacobian);
  const double left[3] = {x[kLeft0], x[kLeft1], p.left[2]};
  const double right[3] = {x[kRight0], x[kRight1], p.right[2]};
  out.apex = TipApex(p.v0, left, right, x[kCut], v_top, &out.cut_apex);
  if (!std::isfinite(out.apex.v)) {
    out.failure = "the fitted sides do not bound a tip";
    return out;
  }
  for (int i = 0; i < 3; ++i) {
    out.left[i] = left[i];
    out.right[i] = right[i];
  }
  out.v_cut = x[kCut];
  out.body_level = x[kBody];
  out.step = x[kStep] + x[kStepSlope] * (0.5 * (v_min + v_max) - p.v0);
  // The apex's standard errors through the fit's covariance.
  const auto apex = [&](const Vector& y) {
    const double l[3] = {y[kLeft0], y[kLeft1], p.left[2]}, r[3] = {y[kRight0], y[kRight1], p.right[2]};
    return TipApex(p.v0, l, r, y[kCut], v_top);
  };
  const tip_solver::ApexUncertainty se = tip_solver::ApexStandardErrors<kParameters>(
      residual, jacobian, x, p.correlated, {kLeft0, kLeft1, kRight0, kRight1, kCut}, apex);
  const double sse = se.sse, n = static_cast<double>(residual.size());
  out.apex_se_mm = se.se_v_mm;
  out.apex_u_se_mm = se.se_u_mm;
  out.misfit = std::sqrt(sse / n) / std::max(tip_solver::kMinScale, p.noise);
  out.sse = sse;
  out.variance = sse / std::max(1.0, n - kParameters);
  out.ok = std::isfinite(out.apex_se_mm) && out.step < 0;
  if (!out.ok) out.failure = out.step < 0 ? "the apex's standard error is not finite" : "the wedge is not darker";
  return out;
}

}  // namespace brushlab::extraction
