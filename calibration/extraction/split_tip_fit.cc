#include "calibration/extraction/split_tip_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/tip_fit_solver.h"

namespace brushlab::extraction {
namespace {

// The parameters: the body's level, the step and its change along v (per
// mm), then per prong (SplitTipSide's order) its end's u and v, its notch
// side's slope, its width and its exponent.
constexpr int kProngParameters = 5;
constexpr int kParameters = 3 + 2 * kProngParameters;
enum Parameter { kBody = 0, kStep, kStepSlope, kFirstProng };
enum ProngParameter { kEndU = 0, kEndV, kSlope, kWidth, kExponent };
constexpr int Index(int prong, int parameter) { return kFirstProng + kProngParameters * prong + parameter; }
using Vector = Eigen::Matrix<double, kParameters, 1>;

// Lines whose slopes differ by less than this are parallel (mm per mm).
constexpr double kParallel = 1e-9;
// A pixel is at the prongs' edges where their blurred cover lies between
// this and 1 less this (within about 1.3 blurs of an edge), and where the
// model is flat where it lies within this of 0 or 1 (over 2 blurs from
// any edge); each zone counts where it has at least this many pixels.
constexpr double kEdgeCover = 0.1;
constexpr double kFlatCover = 0.02;
constexpr int kMinZonePixels = 20;

// Each prong's outer side lies this way of its notch side.
constexpr double kOutward[2] = {-1.0, 1.0};

void Prongs(const Vector& x, SplitTipProng prongs[2]) {
  for (int p = 0; p < 2; ++p) {
    prongs[p].end = {x[Index(p, kEndU)], x[Index(p, kEndV)]};
    prongs[p].slope = x[Index(p, kSlope)];
    prongs[p].width = x[Index(p, kWidth)];
    prongs[p].exponent = x[Index(p, kExponent)];
  }
}

// The geometry the model stands for: each prong of some width and an
// exponent within the options' bounds, the notch closing towards its top,
// and the top a row or more behind (above) both ends (so that the union
// above it is whole rows). Empty where it holds, else why not.
std::string Geometry(const SplitTipProng s[2], const TipFitOptions& o, double row_mm) {
  for (int p = 0; p < 2; ++p) {
    if (!(s[p].width > 0)) return "a prong has no width";
    if (!(s[p].exponent >= o.prong_min_exponent && s[p].exponent <= o.prong_max_exponent)) {
      return "a prong's exponent is outside [" + Figure(o.prong_min_exponent) + ", " + Figure(o.prong_max_exponent) + "]";
    }
  }
  if (!(s[kLeftProng].slope - s[kRightProng].slope > kParallel)) return "the notch does not close";
  const double top = SplitTipNotchTop(s[kLeftProng], s[kRightProng]).v;
  if (!(top >= std::max(s[kLeftProng].end.v, s[kRightProng].end.v) + row_mm)) {
    return "the notch's top lies ahead of a prong's end";
  }
  return {};
}

using Model = tip_solver::BlurredRows;

// A side in one row: where it lies across and its derivatives by its
// prong's parameters (ProngParameter's order).
struct Side {
  double u = 0.0;
  double d[kProngParameters] = {0, 0, 0, 0, 0};
};

// One prong in one row. The row stands for [v - h/2, v + h/2]: the prong's
// end takes part of it (`w`, its derivative by the end's v `dw`), and its
// sides are taken at the middle of the part it covers.
struct ProngRow {
  bool there = false;
  double w = 0.0, dw = 0.0;
  Side notch, outer;
};

ProngRow ProngInRow(const SplitTipProng& s, double outward, double v, double h) {
  ProngRow row;
  const double f = (v + 0.5 * h - s.end.v) / h;
  if (!(f > 0.0)) return row;
  row.there = true;
  row.w = std::min(f, 1.0);
  row.dw = f < 1.0 ? -1.0 / h : 0.0;
  const double x = f < 1.0 ? 0.5 * f * h : v - s.end.v;
  const double dx = f < 1.0 ? -0.5 : -1.0;  // by the end's v
  const double power = std::pow(x, s.exponent);
  row.notch.u = s.end.u + s.slope * x;
  row.notch.d[kEndU] = 1.0;
  row.notch.d[kEndV] = s.slope * dx;
  row.notch.d[kSlope] = x;
  row.outer = row.notch;
  row.outer.u += outward * s.width * power;
  row.outer.d[kEndV] += outward * s.width * s.exponent * power / x * dx;
  row.outer.d[kWidth] = outward * power;
  row.outer.d[kExponent] = outward * s.width * power * std::log(x);
  return row;
}

// One row's ink: up to two intervals across, each bounded by a side at
// each end (its prong, and its derivatives).
struct Interval {
  const Side* lo;
  const Side* hi;
  int lo_prong, hi_prong;
  // The row's part the prong covers (1 above the notch's top), its
  // derivative by the end's v, and which prong's end (-1: none).
  double w = 1.0, dw = 0.0;
  int end = -1;
};
struct Row {
  ProngRow prong[2];
  Interval part[2];
  int n = 0;
};

void RowInk(Row* row) {
  const ProngRow& l = row->prong[kLeftProng];
  const ProngRow& r = row->prong[kRightProng];
  row->n = 0;
  if (l.there && r.there && l.notch.u >= r.notch.u) {
    // Above the notch's top: one region (both prongs whole there).
    const bool lo_left = l.outer.u <= r.notch.u, hi_right = r.outer.u >= l.notch.u;
    row->part[row->n++] = {lo_left ? &l.outer : &r.notch, hi_right ? &r.outer : &l.notch, lo_left ? kLeftProng : kRightProng,
                           hi_right ? kRightProng : kLeftProng};
    return;
  }
  if (l.there) row->part[row->n++] = {&l.outer, &l.notch, kLeftProng, kLeftProng, l.w, l.dw, kLeftProng};
  if (r.there) row->part[row->n++] = {&r.notch, &r.outer, kRightProng, kRightProng, r.w, r.dw, kRightProng};
}

// Residuals (pixel - model) and, if `jacobian`, the model's derivatives.
void Evaluate(const SplitTipFitProblem& p, const Model& m, const Vector& x, std::vector<double>* residual,
              std::vector<Vector>* jacobian) {
  SplitTipProng prongs[2];
  Prongs(x, prongs);
  const std::size_t nk = m.rows_v.size();
  std::vector<Row> rows(nk);
  for (std::size_t k = 0; k < nk; ++k) {
    for (int q = 0; q < 2; ++q) rows[k].prong[q] = ProngInRow(prongs[q], kOutward[q], m.rows_v[k], m.h);
    RowInk(&rows[k]);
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
        const double zlo = (in.lo->u - px.u) / su, zhi = (in.hi->u - px.u) / su;
        const double across = Phi(zhi) - Phi(zlo);
        cover += in.w * g * across;
        cover_x += in.w * g * across * xk;
        if (jacobian == nullptr) continue;
        if (in.end >= 0) d[Index(in.end, kEndV)] += in.dw * g * across * step;
        const double d_hi = in.w * g * step * PhiDensity(zhi) / su, d_lo = -in.w * g * step * PhiDensity(zlo) / su;
        for (int a = 0; a < kProngParameters; ++a) {
          d[Index(in.hi_prong, a)] += d_hi * in.hi->d[a];
          d[Index(in.lo_prong, a)] += d_lo * in.lo->d[a];
        }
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

double SplitTipProng::OuterAt(double v, double outward) const {
  const double x = std::max(0.0, v - end.v);
  return NotchAt(v) + outward * width * std::pow(x, exponent);
}

Point2 SplitTipNotchTop(const SplitTipProng& left, const SplitTipProng& right) {
  const double slope = left.slope - right.slope;
  if (std::abs(slope) < kParallel) return {kNaN, kNaN};
  // left.end.u + left.slope (v - left.end.v) = right.end.u + right.slope (v - right.end.v)
  const double v = (right.end.u - left.end.u + left.slope * left.end.v - right.slope * right.end.v) / slope;
  return {left.NotchAt(v), v};
}

SplitTipFit FitSplitTip(const SplitTipFitProblem& p, const TipFitOptions& o) {
  SplitTipFit out;
  out.pixels = static_cast<int>(p.pixels.size());
  out.failure = tip_solver::CannotFit(p.pixels.size(), kParameters, p.blur_u_mm, p.blur_v_mm, "the split tip");
  if (!out.failure.empty()) return out;
  // The rows, and each pixel's weights on those within the blur's reach.
  const Model m = tip_solver::MakeBlurredRows(p.pixels, p.blur_v_mm, o);
  const double h = m.h, v_min = m.v_min, v_max = m.v_max;
  if (const std::string why = Geometry(p.prongs, o, h); !why.empty()) {
    out.failure = "the prongs to start from: " + why;
    return out;
  }
  Vector x = Vector::Zero();
  for (int q = 0; q < 2; ++q) {
    x[Index(q, kEndU)] = p.prongs[q].end.u;
    x[Index(q, kEndV)] = p.prongs[q].end.v;
    x[Index(q, kSlope)] = p.prongs[q].slope;
    x[Index(q, kWidth)] = p.prongs[q].width;
    x[Index(q, kExponent)] = p.prongs[q].exponent;
  }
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
  const auto evaluate = [&](const Vector& y, std::vector<double>* r, std::vector<Vector>* j) {
    Evaluate(p, m, y, r, j);
  };
  const auto admissible = [&](const Vector& trial) {
    SplitTipProng prongs[2];
    Prongs(trial, prongs);
    return Geometry(prongs, o, h).empty();
  };
  // How far the ends and the sides at the window's top moved.
  const auto converged = [&](const Vector& step) {
    SplitTipProng before[2], after[2];
    Prongs(x, before);
    Prongs(x + step, after);
    double moved = 0.0;
    for (int q = 0; q < 2; ++q) {
      moved = std::max({moved, std::abs(after[q].end.u - before[q].end.u), std::abs(after[q].end.v - before[q].end.v),
                        std::abs(after[q].NotchAt(v_max) - before[q].NotchAt(v_max)),
                        std::abs(after[q].OuterAt(v_max, kOutward[q]) - before[q].OuterAt(v_max, kOutward[q]))});
    }
    return moved < o.convergence_mm;
  };
  out.iterations = tip_solver::MinimiseHuberCost<kParameters>(o, evaluate, admissible, converged, &x, &residual, &jacobian);
  Prongs(x, out.prongs);
  const int rear = p.rear_is_left ? kLeftProng : kRightProng;
  out.rear_apex = out.prongs[rear].end;
  out.other_apex = out.prongs[1 - rear].end;
  out.notch_top = SplitTipNotchTop(out.prongs[kLeftProng], out.prongs[kRightProng]);
  out.body_level = x[kBody];
  out.step = x[kStep] + x[kStepSlope] * (0.5 * (v_min + v_max) - p.v0);
  // The rear end's standard errors through the fit's covariance: the end
  // is two of the parameters.
  const auto rear_end = [&](const Vector& y) { return Point2{y[Index(rear, kEndU)], y[Index(rear, kEndV)]}; };
  const tip_solver::ApexUncertainty se = tip_solver::ApexStandardErrors<kParameters>(
      residual, jacobian, x, p.correlated, {Index(rear, kEndU), Index(rear, kEndV)}, rear_end);
  const double sse = se.sse, n = static_cast<double>(residual.size());
  out.apex_se_mm = se.se_v_mm;
  out.apex_u_se_mm = se.se_u_mm;
  // The misfit: the residuals where the prongs' edges are (where their
  // shape shows) against those where the model is flat, inside or out (the
  // ink's and the paper's unevenness, which no model of uniform ink
  // explains, and the noise), at least the pixels' noise.
  double edge_sse = 0, flat_sse = 0;
  int edge_n = 0, flat_n = 0;
  for (std::size_t i = 0; i < residual.size(); ++i) {
    const double cover = jacobian[i][kStep], r2 = residual[i] * residual[i];
    if (cover > kEdgeCover && cover < 1.0 - kEdgeCover) {
      edge_sse += r2;
      ++edge_n;
    } else if (cover < kFlatCover || cover > 1.0 - kFlatCover) {
      flat_sse += r2;
      ++flat_n;
    }
  }
  out.spread = std::max(tip_solver::kMinScale, p.noise);
  if (flat_n >= kMinZonePixels) out.spread = std::max(out.spread, std::sqrt(flat_sse / flat_n));
  out.misfit = edge_n >= kMinZonePixels ? std::sqrt(edge_sse / edge_n) / out.spread : kNaN;
  out.sse = sse;
  out.variance = sse / std::max(1.0, n - kParameters);
  const std::string geometry = Geometry(out.prongs, o, h);
  out.ok = geometry.empty() && std::isfinite(out.apex_se_mm) && out.step < 0;
  if (!out.ok) {
    out.failure = !geometry.empty()            ? "the fitted prongs: " + geometry
                  : !(out.step < 0)            ? "the prongs are not darker"
                                               : "the end's standard error is not finite";
  }
  return out;
}

}  // namespace brushlab::extraction
