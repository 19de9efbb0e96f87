#include "modeling/robust_fit.h"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>
#include <vector>

#include "datasets/error.h"
#include "datasets/statistics.h"
#include "modeling/footprint_residual.h"

namespace brushlab {
namespace {

// 1.4826 × median absolute deviation: the standard deviation of normal
// data, unmoved by a minority of outliers.
double RobustScale(const Eigen::VectorXd& r) {
  const double centre = Median(std::vector<double>(r.data(), r.data() + r.size()));
  const Eigen::VectorXd dev = (r.array() - centre).abs();
  return 1.4826 * Median(std::vector<double>(dev.data(), dev.data() + dev.size()));
}

std::array<double, 16> Scales(const CoordinateMatrix& residuals) {
  std::array<double, 16> scale;
  for (int c = 0; c < 16; ++c) {
    const double s = RobustScale(residuals.col(c));
    const double rms = std::sqrt(residuals.col(c).squaredNorm() /
                                 std::max<double>(1.0, static_cast<double>(residuals.rows())));
    // Exact data has zero scale: keep the cost finite.
    scale[c] = std::max({s, 1e-6 * rms, 1e-12});
  }
  return scale;
}

double Weight(RobustLoss loss, double a, double s) {
  switch (loss) {
    case RobustLoss::kHuber:
      return s <= a * a ? 1.0 : a / std::sqrt(s);
    case RobustLoss::kCauchy:
      return 1.0 / (1.0 + s / (a * a));
    case RobustLoss::kNone:
      break;
  }
  return 1.0;
}

}  // namespace

std::string RobustLossToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "none";
}

RobustLoss StringToRobustLoss(const std::string& text) {
  if (text == "none") return RobustLoss::kNone;
  if (text == "huber") return RobustLoss::kHuber;
  if (text == "cauchy") return RobustLoss::kCauchy;
  throw Error("unknown robust loss '" + text + "' (expected none, huber or cauchy)");
}

void RobustFitOptions::Check() const {
  if (!(loss_scale > 0.0)) throw Error("robust loss_scale must be > 0");
  if (!(outlier_threshold > 0.0)) throw Error("robust outlier_threshold must be > 0");
  if (max_iterations < 1) throw Error("robust max_iterations must be >= 1");
}

std::string RobustFitSummary::BriefReport() const {
  std::ostringstream out;
  out << "robust " << RobustLossToString(loss) << " fit: " << robust.BriefReport() << " (least "
      << "squares " << std::setprecision(4) << least_squares.total_rms_mm << " mm), "
      << outliers.size() << " outlier(s), " << iterations << " iterations"
      << (converged ? "" : ", NOT CONVERGED");
  return out.str();
}

FootprintModel RobustFitFootprintModel(const FootprintData& data, const FitOptions& fit_options,
                                       const RobustFitOptions& options,
                                       RobustFitSummary* summary) {
  options.Check();
  RobustFitSummary local;
  RobustFitSummary& s = summary != nullptr ? *summary : local;
  s = RobustFitSummary();
  s.loss = options.loss;
  FootprintModel model = FitFootprintModel(data, fit_options, &s.least_squares);
  if (options.loss == RobustLoss::kNone) {
    s.robust = s.least_squares;
    s.converged = true;
    s.scale_mm = s.least_squares.sigma_mm;
    return model;
  }

  const int p = fit_options.NumTerms();
  const Eigen::Index n = static_cast<Eigen::Index>(data.size());
  const Eigen::MatrixXd x =
      DesignMatrix(data.pressure_mm, data.inclination_deg, fit_options.order_d,
                   fit_options.order_theta, model.pressure_range_mm(),
                   model.inclination_range_deg());
  // a[c] = coefficients of coordinate c (a parameter block each).
  std::vector<std::vector<double>> a(16, std::vector<double>(static_cast<std::size_t>(p)));
  for (int c = 0; c < 16; ++c) {
    for (int k = 0; k < p; ++k) a[c][k] = model.coefficients()(c, k);
  }
  auto residuals = [&] {
    Eigen::MatrixXd coeff(p, 16);
    for (int c = 0; c < 16; ++c) {
      for (int k = 0; k < p; ++k) coeff(k, c) = a[c][k];
    }
    return CoordinateMatrix(data.coordinates_mm - x * coeff);
  };

  std::array<double, 16> scale = Scales(residuals());
  // Two passes: the second with scales re-estimated from the robust fit,
  // which outliers no longer inflate.
  for (int pass = 0; pass < 2; ++pass) {
    ceres::Problem problem;
    for (Eigen::Index k = 0; k < n; ++k) {
      std::vector<double> phi(static_cast<std::size_t>(p));
      for (int j = 0; j < p; ++j) phi[j] = x(k, j);
      std::array<double, 16> y;
      for (int c = 0; c < 16; ++c) y[c] = data.coordinates_mm(k, c);
      ceres::LossFunction* loss =
          options.loss == RobustLoss::kHuber
              ? static_cast<ceres::LossFunction*>(new ceres::HuberLoss(options.loss_scale))
              : new ceres::CauchyLoss(options.loss_scale);
      std::vector<double*> blocks;
      for (int c = 0; c < 16; ++c) blocks.push_back(a[c].data());
      problem.AddResidualBlock(new internal::FootprintResidual(std::move(phi), y, scale), loss,
                               blocks);
    }
    ceres::Solver::Options solver;
    solver.max_num_iterations = options.max_iterations;
    solver.linear_solver_type = ceres::DENSE_QR;
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
      solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    }
    solver.num_threads = 1;
    solver.logging_type = ceres::SILENT;
    solver.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver, &problem, &ceres_summary);
    s.iterations += static_cast<int>(ceres_summary.iterations.size());
    s.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
    if (!ceres_summary.IsSolutionUsable()) {
      throw Error("robust fit failed: " + ceres_summary.message);
    }
    if (pass == 0) scale = Scales(residuals());
  }

  const CoordinateMatrix r = residuals();
  Eigen::VectorXd weight(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    double e2 = 0.0;
    for (int c = 0; c < 16; ++c) e2 += (r(k, c) / scale[c]) * (r(k, c) / scale[c]);
    e2 /= 16.0;
    weight[k] = Weight(options.loss, options.loss_scale, e2);
    const double e = std::sqrt(e2);
    if (e > options.outlier_threshold) {
      Outlier o;
      o.index = static_cast<std::size_t>(k);
      o.session = data.session.empty() ? -1 : data.session[static_cast<std::size_t>(k)];
      o.stroke = data.stroke.empty() ? -1 : data.stroke[static_cast<std::size_t>(k)];
      o.rms_residual_mm = std::sqrt(r.row(k).squaredNorm() / 16.0);
      o.standardized = e;
      s.outliers.push_back(o);
    }
  }

  // Covariance (X^T W X)^{-1} from the QR of the weighted design.
  const Eigen::MatrixXd xw = weight.cwiseSqrt().asDiagonal() * x;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(xw.rows(), xw.cols());
  qr.setThreshold(fit_options.rank_tolerance);
  qr.compute(xw);
  const Eigen::MatrixXd rr = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::VectorXd singular = Eigen::JacobiSVD<Eigen::MatrixXd>(rr).singularValues();
  const Eigen::MatrixXd r_inv =
      rr.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const auto& perm = qr.colsPermutation();
  const Eigen::MatrixXd cov = perm * (r_inv * r_inv.transpose()) * perm.transpose();
  std::vector<double> cov_row(static_cast<std::size_t>(p * p));
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < p; ++j) cov_row[static_cast<std::size_t>(i * p + j)] = cov(i, j);
  }
  std::vector<double> coefficients(static_cast<std::size_t>(16 * p));
  for (int c = 0; c < 16; ++c) {
    for (int k = 0; k < p; ++k) coefficients[static_cast<std::size_t>(c * p + k)] = a[c][k];
  }
  s.scale_mm.assign(scale.begin(), scale.end());
  FootprintModel robust(fit_options.order_d, fit_options.order_theta, model.pressure_range_mm(),
                        model.inclination_range_deg(), coefficients, cov_row, s.scale_mm);

  s.robust = s.least_squares;
  s.robust.rank = static_cast<int>(qr.rank());
  s.robust.condition_number = singular[0] / singular[p - 1];
  const Eigen::Matrix<double, 1, 16> rss = r.colwise().squaredNorm();
  for (int c = 0; c < 16; ++c) {
    s.robust.rms_mm[c] = std::sqrt(rss[c] / static_cast<double>(n));
    s.robust.sigma_mm[c] = scale[c];
  }
  s.robust.total_rms_mm = std::sqrt(rss.sum() / static_cast<double>(16 * n));
  return robust;
}

}  // namespace brushlab
