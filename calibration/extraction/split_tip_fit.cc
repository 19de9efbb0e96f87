#include "calibration/extraction/split_tip_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/tip_fit_solver.h"

namespace brushlab::extraction {
namespace {

// The parameters: the body's level, the step and its change along v (per
// mm), the left prong's cut and the right's, then each side's offset and
// slope (SplitTipSide's order).
constexpr int kParameters = 13;
enum Parameter { kBody = 0, kStep, kStepSlope, kCutLeft, kCutRight, kFirstSide };
constexpr int Offset(int side) { return kFirstSide + 2 * side; }
constexpr int Slope(int side) { return kFirstSide + 2 * side + 1; }
using Vector = Eigen::Matrix<double, kParameters, 1>;

// Fewest pixels per parameter.
constexpr int kPixelsPerParameter = 4;
// A robust scale never below this (reflectance): noiseless drawn pixels.
constexpr double kMinScale = 1e-6;
// Lines whose slopes differ by less than this are parallel (mm per mm).
constexpr double kParallel = 1e-9;

double At(const SplitTipLine& line, double x) { return line.c[0] + line.c[1] * x + line.c[2] * x * x; }

// The sides of parameters `x`, their curvatures those of `given`.
void Sides(const Vector& x, const SplitTipLine given[4], SplitTipLine sides[4]) {
  for (int s = 0; s < 4; ++s) sides[s] = {{x[Offset(s)], x[Slope(s)], given[s].c[2]}};
}

// The geometry the model stands for: each prong wider further from its
// apex, the notch closing towards its top, and the top behind (above)
// both apices and both cuts. Empty where it holds, else why not.
std::string Geometry(double v0, const SplitTipLine s[4], const double cut[2]) {
  if (!(s[kRightNotch].c[1] - s[kLeftNotch].c[1] < 0)) return "the notch does not close";
  const double top = SplitTipLinesMeet(v0, s[kLeftNotch], s[kRightNotch]).v;
  if (!(top > cut[0] && top > cut[1])) return "the notch's top lies ahead of a prong's cut";
  if (!std::isfinite(ProngEnd(v0, s[kLeftOuter], s[kLeftNotch], cut[0], top).v) ||
      !std::isfinite(ProngEnd(v0, s[kRightNotch], s[kRightOuter], cut[1], top).v)) {
    return "a prong's sides do not meet ahead of the notch's top";
  }
  return {};
}

using Model = tip_solver::BlurredRows;

// One row's ink: up to two intervals across, each bounded by a side (its
// index) at each end.
struct Interval {
  double lo, hi;
  int lo_side, hi_side;
  // The row's part the prong's cut leaves (1 above the notch's top), and
  // its derivative by the cut, and which cut (-1: none).
  double w = 1.0, dw = 0.0;
  int cut = -1;
};
struct Row {
  Interval part[2];
  int n = 0;
};

Row RowInk(const double u[4], const double w[2], const double dw[2]) {
  Row row;
  // A prong is there where its sides are apart, ahead of its end and cut.
  const bool left = u[kLeftNotch] > u[kLeftOuter] && (w[0] > 0 || dw[0] != 0);
  const bool right = u[kRightOuter] > u[kRightNotch] && (w[1] > 0 || dw[1] != 0);
  if (left && right && u[kLeftNotch] >= u[kRightNotch]) {
    // Above the notch's top: one region.
    const int lo = u[kLeftOuter] <= u[kRightNotch] ? kLeftOuter : kRightNotch;
    const int hi = u[kRightOuter] >= u[kLeftNotch] ? kRightOuter : kLeftNotch;
    row.part[row.n++] = {u[lo], u[hi], lo, hi};
    return row;
  }
  if (left) {
    row.part[row.n++] = {u[kLeftOuter], u[kLeftNotch], kLeftOuter, kLeftNotch, w[0], dw[0], kCutLeft};
  }
  if (right) {
    row.part[row.n++] = {u[kRightNotch], u[kRightOuter], kRightNotch, kRightOuter, w[1], dw[1], kCutRight};
  }
  return row;
}

// Residuals (pixel - model) and, if `jacobian`, the model's derivatives.
void Evaluate(const SplitTipFitProblem& p, const Model& m, const Vector& x, std::vector<double>* residual,
              std::vector<Vector>* jacobian) {
  SplitTipLine sides[4];
  Sides(x, p.sides, sides);
  const std::size_t nk = m.rows_v.size();
  // Below where a prong's sides meet it has ended (a curved side's may
  // part again further on).
  const double top = SplitTipLinesMeet(p.v0, sides[kLeftNotch], sides[kRightNotch]).v;
  const double meet[2] = {ProngEnd(p.v0, sides[kLeftOuter], sides[kLeftNotch], -1e30, top).v,
                          ProngEnd(p.v0, sides[kRightNotch], sides[kRightOuter], -1e30, top).v};
  std::vector<Row> rows(nk);
  for (std::size_t k = 0; k < nk; ++k) {
    const double xk = m.rows_v[k] - p.v0;
    const double u[4] = {At(sides[0], xk), At(sides[1], xk), At(sides[2], xk), At(sides[3], xk)};
    // The row stands for [v - h/2, v + h/2]: a prong's cut takes part of it.
    double w[2], dw[2];
    for (int c = 0; c < 2; ++c) {
      const double f = (m.rows_v[k] + 0.5 * m.h - x[kCutLeft + c]) / m.h;
      w[c] = std::clamp(f, 0.0, 1.0);
      dw[c] = f > 0.0 && f < 1.0 ? -1.0 / m.h : 0.0;
      if (!(m.rows_v[k] >= meet[c])) w[c] = dw[c] = 0.0;
    }
    rows[k] = RowInk(u, w, dw);
  }
  const double su = p.blur_u_mm;
  residual->resize(p.pixels.size());
  if (jacobian != nullptr) jacobian->resize(p.pixels.size());
  for (std::size_t i = 0; i < p.pixels.size(); ++i) {
    const TipPixel& px = p.pixels[i];
    double cover = 0, cover_x = 0;
    Vector d = Vector::Zero();
    const int n = m.Count(i);
    for (int j = 0; j < n; ++j) {
      const std::size_t k = static_cast<std::size_t>(m.first_row[i] + j);
      const Row& row = rows[k];
      if (row.n == 0) continue;
      const double g = m.weights[static_cast<std::size_t>(m.weights_at[i] + j)];
      const double xk = m.rows_v[k] - p.v0;
      const double step = x[kStep] + x[kStepSlope] * xk;
      for (int q = 0; q < row.n; ++q) {
        const Interval& in = row.part[q];
        const double zlo = (in.lo - px.u) / su, zhi = (in.hi - px.u) / su;
        const double across = Phi(zhi) - Phi(zlo);
        cover += in.w * g * across;
        cover_x += in.w * g * across * xk;
        if (jacobian == nullptr) continue;
        if (in.cut >= 0) d[in.cut] += in.dw * g * across * step;
        const double d_hi = in.w * g * step * PhiDensity(zhi) / su, d_lo = -in.w * g * step * PhiDensity(zlo) / su;
        d[Offset(in.hi_side)] += d_hi;
        d[Slope(in.hi_side)] += d_hi * xk;
        d[Offset(in.lo_side)] += d_lo;
        d[Slope(in.lo_side)] += d_lo * xk;
      }
    }
    (*residual)[i] = px.value - (x[kBody] + x[kStep] * cover + x[kStepSlope] * cover_x);
    if (jacobian != nullptr) {
      d[kBody] = 1.0;
      d[kStep] = cover;
      d[kStepSlope] = cover_x;
      (*jacobian)[i] = d;
    }
  }
}

}  // namespace

Point2 ProngEnd(double v0, const SplitTipLine& left, const SplitTipLine& right, double cut, double v_top) {
  return TipApex(v0, left.c, right.c, cut, v_top);
}

Point2 SplitTipLinesMeet(double v0, const SplitTipLine& a, const SplitTipLine& b) {
  const double slope = a.c[1] - b.c[1];
  if (std::abs(slope) < kParallel) return {kNaN, kNaN};
  const double x = (b.c[0] - a.c[0]) / slope;
  return {a.c[0] + a.c[1] * x, v0 + x};
}

SplitTipFit FitSplitTip(const SplitTipFitProblem& p, const TipFitOptions& o) {
  SplitTipFit out;
  out.v0 = p.v0;
  out.pixels = static_cast<int>(p.pixels.size());
  if (p.pixels.size() < static_cast<std::size_t>(kPixelsPerParameter * kParameters)) {
    out.failure = "too few pixels around the split tip (" + std::to_string(p.pixels.size()) + ")";
    return out;
  }
  if (!(p.blur_u_mm > 0 && p.blur_v_mm > 0)) {
    out.failure = "no blur";
    return out;
  }
  if (const std::string why = Geometry(p.v0, p.sides, p.cut); !why.empty()) {
    out.failure = "the sides to start from: " + why;
    return out;
  }
  // The rows, and each pixel's weights on those within the blur's reach.
  const Model m = tip_solver::MakeBlurredRows(p.pixels, p.blur_v_mm, o);
  const double reach = m.reach, v_min = m.v_min, v_max = m.v_max, v_lo = v_min - reach;
  Vector x = Vector::Zero();
  for (int s = 0; s < 4; ++s) x[Offset(s)] = p.sides[s].c[0], x[Slope(s)] = p.sides[s].c[1];
  for (int c = 0; c < 2; ++c) x[kCutLeft + c] = std::max(p.cut[c], v_lo - reach);
  // The levels to start from, by least squares with the prongs given.
  std::vector<double> residual;
  std::vector<Vector> jacobian;
  {
    Evaluate(p, m, x, &residual, &jacobian);
    if (!tip_solver::StartingLevels<kParameters>(p.pixels, jacobian, kStep, &x[kBody], &x[kStep])) {
      out.failure = "the prongs cover none of the pixels";
      return out;
    }
  }
  const double window = v_max - v_min;
  const auto evaluate = [&](const Vector& y, std::vector<double>* r, std::vector<Vector>* j) {
    Evaluate(p, m, y, r, j);
  };
  const auto admissible = [&](const Vector& trial) {
    SplitTipLine sides[4];
    Sides(trial, p.sides, sides);
    const double cuts[2] = {trial[kCutLeft], trial[kCutRight]};
    return Geometry(p.v0, sides, cuts).empty();
  };
  const auto converged = [&](const Vector& step) {
    double moved = 0.0;
    for (int s = 0; s < 4; ++s) moved = std::max(moved, std::abs(step[Offset(s)]) + std::abs(step[Slope(s)]) * window);
    moved = std::max({moved, std::abs(step[kCutLeft]), std::abs(step[kCutRight])});
    return moved < o.convergence_mm;
  };
  out.iterations = tip_solver::MinimiseHuberCost<kParameters>(o, evaluate, admissible, converged, &x, &residual, &jacobian);
  Sides(x, p.sides, out.sides);
  const auto apices = [&](const Vector& y, Point2* rear, Point2* other) {
    SplitTipLine s[4];
    Sides(y, p.sides, s);
    const double top = SplitTipLinesMeet(p.v0, s[kLeftNotch], s[kRightNotch]).v;
    const Point2 left = ProngEnd(p.v0, s[kLeftOuter], s[kLeftNotch], y[kCutLeft], top);
    const Point2 right = ProngEnd(p.v0, s[kRightNotch], s[kRightOuter], y[kCutRight], top);
    *rear = p.rear_is_left ? left : right;
    if (other != nullptr) *other = p.rear_is_left ? right : left;
  };
  apices(x, &out.rear_apex, &out.other_apex);
  out.notch_top = SplitTipLinesMeet(p.v0, out.sides[kLeftNotch], out.sides[kRightNotch]);
  out.body_level = x[kBody];
  out.step = x[kStep] + x[kStepSlope] * (0.5 * (v_min + v_max) - p.v0);
  // The rear apex's standard errors through the fit's covariance.
  const int rear_sides[2] = {p.rear_is_left ? kLeftOuter : kRightNotch, p.rear_is_left ? kLeftNotch : kRightOuter};
  const int rear_cut = p.rear_is_left ? kCutLeft : kCutRight;
  std::vector<int> moving;
  for (int s : rear_sides) moving.insert(moving.end(), {Offset(s), Slope(s), rear_cut});
  const auto rear_apex = [&](const Vector& y) {
    Point2 rear;
    apices(y, &rear, nullptr);
    return rear;
  };
  const tip_solver::ApexUncertainty se =
      tip_solver::ApexStandardErrors<kParameters>(residual, jacobian, x, p.correlated, moving, rear_apex);
  const double sse = se.sse, n = static_cast<double>(residual.size());
  out.apex_se_mm = se.se_v_mm;
  out.apex_u_se_mm = se.se_u_mm;
  out.misfit = std::sqrt(sse / n) / std::max(kMinScale, p.noise);
  out.sse = sse;
  out.variance = sse / std::max(1.0, n - kParameters);
  const double cuts[2] = {x[kCutLeft], x[kCutRight]};
  out.rear_cut = (p.rear_is_left ? cuts[0] : cuts[1]) >= out.rear_apex.v;
  out.cut[0] = cuts[0];
  out.cut[1] = cuts[1];
  const std::string geometry = Geometry(p.v0, out.sides, cuts);
  out.ok = geometry.empty() && std::isfinite(out.apex_se_mm) && std::isfinite(out.rear_apex.v) && out.step < 0;
  if (!out.ok) {
    out.failure = !geometry.empty()            ? "the fitted sides: " + geometry
                  : !(out.step < 0)            ? "the prongs are not darker"
                                               : "the apex's standard error is not finite";
  }
  return out;
}

}  // namespace brushlab::extraction
