#include "calibration/across_origin.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>

#include <Eigen/Dense>

#include "calibration/footprint_extraction.h"
#include "datasets/error.h"
#include "datasets/statistics.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;
// Fits and rejections: the bodies left out settle in two or three.
constexpr int kPasses = 4;

// Monomials x^i y^j, i + j <= degree, of the variables scaled to [-1, 1]
// over the fitted strokes (a variable that does not change drops out: its
// columns are the constant's, and the fit takes the least-norm solution).
class Basis {
 public:
  Basis(const std::vector<double>& d, const std::vector<double>& t, int degree) : degree_(degree) {
    const auto [d_lo, d_hi] = std::minmax_element(d.begin(), d.end());
    const auto [t_lo, t_hi] = std::minmax_element(t.begin(), t.end());
    d_mid_ = 0.5 * (*d_lo + *d_hi);
    t_mid_ = 0.5 * (*t_lo + *t_hi);
    d_half_ = std::max(1e-9, 0.5 * (*d_hi - *d_lo));
    t_half_ = std::max(1e-9, 0.5 * (*t_hi - *t_lo));
  }
  int Terms() const { return (degree_ + 1) * (degree_ + 2) / 2; }
  Eigen::RowVectorXd Row(double d, double t) const {
    const double x = (d - d_mid_) / d_half_, y = (t - t_mid_) / t_half_;
    Eigen::RowVectorXd row(Terms());
    int k = 0;
    for (int total = 0; total <= degree_; ++total) {
      for (int i = total; i >= 0; --i) row[k++] = std::pow(x, i) * std::pow(y, total - i);
    }
    return row;
  }

 private:
  int degree_;
  double d_mid_ = 0, t_mid_ = 0, d_half_ = 1, t_half_ = 1;
};

std::string Num(double value) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << value;
  return out.str();
}

}  // namespace

void AcrossOriginOptions::Check() const {
  if (degree < 0 || degree > 3) throw Error("AcrossOriginOptions: degree must be in [0, 3]");
  if (min_dof < 1) throw Error("AcrossOriginOptions: min_dof must be >= 1");
  if (!(rejection_sigmas > 0.0) || !std::isfinite(rejection_sigmas)) {
    throw Error("AcrossOriginOptions: rejection_sigmas must be > 0");
  }
}

std::string AcrossOriginSummary::BriefReport() const {
  if (!applied) return "across, the registered path (" + reason + ")";
  std::ostringstream out;
  out << "across, the registered path moved by " << std::fixed << std::setprecision(2) << weight
      << " of each body's departure from the fitted offset (" << strokes << " strokes, " << rejected
      << " left out; the bodies scatter " << Num(residual_sigma_mm) << " mm, the robot " << Num(robot_scatter_mm)
      << " mm)";
  return out.str();
}

AcrossOriginSummary PlaceOriginAcross(const std::vector<PlannedStroke>& strokes, double robot_scatter_mm,
                                      const AcrossOriginOptions& o, std::vector<FootprintExtraction>* extracted) {
  o.Check();
  if (extracted->size() != strokes.size()) {
    throw Error("origin across: " + std::to_string(extracted->size()) + " extractions for " +
                std::to_string(strokes.size()) + " strokes");
  }
  AcrossOriginSummary s;
  s.robot_scatter_mm = robot_scatter_mm;
  if (!o.enabled) {
    s.reason = "not asked for";
    return s;
  }
  if (!(std::isfinite(robot_scatter_mm) && robot_scatter_mm > 0.0)) {
    s.reason = "the robot's scatter across is not known";
    return s;
  }
  std::vector<std::size_t> index;
  std::vector<double> d, t, c;
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    const FootprintExtraction& e = (*extracted)[i];
    if (strokes[i].role != StrokeRole::kGrid || !e.found || !std::isfinite(e.body_centre_offset_mm)) continue;
    index.push_back(i);
    d.push_back(strokes[i].pressure_mm);
    t.push_back(strokes[i].inclination_deg);
    c.push_back(e.body_centre_offset_mm);
  }
  const int n = static_cast<int>(index.size());
  if (n == 0) {
    s.reason = "no grid stroke's body was found";
    return s;
  }
  const Basis basis(d, t, o.degree);
  Eigen::MatrixXd a(n, basis.Terms());
  for (int k = 0; k < n; ++k) a.row(k) = basis.Row(d[k], t[k]);
  const Eigen::Map<const Eigen::VectorXd> y(c.data(), n);
  std::vector<bool> keep(static_cast<std::size_t>(n), true);
  Eigen::VectorXd residual = y;
  double sigma = 0.0;
  int rank = 0;
  for (int pass = 0; pass < kPasses; ++pass) {
    Eigen::VectorXd w(n);
    for (int k = 0; k < n; ++k) w[k] = keep[static_cast<std::size_t>(k)] ? 1.0 : 0.0;
    const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> fit(w.asDiagonal() * a);
    rank = static_cast<int>(fit.rank());
    residual = y - a * fit.solve(w.asDiagonal() * y);
    std::vector<double> kept;
    for (int k = 0; k < n; ++k) {
      if (keep[static_cast<std::size_t>(k)]) kept.push_back(residual[k]);
    }
    if (static_cast<int>(kept.size()) - rank < o.min_dof) break;
    sigma = RobustSigma(kept, 0.0);
    std::vector<bool> next(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) next[static_cast<std::size_t>(k)] = std::abs(residual[k]) <= o.rejection_sigmas * sigma;
    if (next == keep) break;
    keep = next;
  }
  s.strokes = static_cast<int>(std::count(keep.begin(), keep.end(), true));
  s.rejected = n - s.strokes;
  if (s.strokes - rank < o.min_dof || !(sigma > 0.0)) {
    s.reason = "too few grid strokes' bodies (" + std::to_string(s.strokes) + ") for their offset's " +
               std::to_string(rank) + " terms";
    s.strokes = 0;
    s.rejected = 0;
    return s;
  }
  s.applied = true;
  s.residual_sigma_mm = sigma;
  s.weight = std::min(1.0, (robot_scatter_mm * robot_scatter_mm) / (sigma * sigma));
  for (int k = 0; k < n; ++k) {
    if (!keep[static_cast<std::size_t>(k)]) continue;
    FootprintExtraction& e = (*extracted)[index[static_cast<std::size_t>(k)]];
    const double move = s.weight * residual[k];
    for (Point2& q : e.vertices) q.u -= move;
    for (Point2& q : e.outline) q.u -= move;
    // +u is to the right of travel: (sin, -cos) of the direction.
    const double phi = strokes[index[static_cast<std::size_t>(k)]].direction_deg * kRad;
    e.dwell_x_mm += move * std::sin(phi);
    e.dwell_y_mm -= move * std::cos(phi);
    e.offset_across_mm += move;
  }
  return s;
}

}  // namespace brushlab
