#include "planner/width_response.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "datasets/error.h"
#include "datasets/statistics.h"

namespace brushlab {

void WidthResponseOptions::Check() const {
  if (!(huber_k > 0.0)) throw Error("WidthResponseOptions: huber_k must be > 0");
  if (max_iterations < 1) throw Error("WidthResponseOptions: max_iterations must be >= 1");
  if (min_samples < 3) throw Error("WidthResponseOptions: min_samples must be >= 3");
  if (min_clusters < 2) throw Error("WidthResponseOptions: min_clusters must be >= 2");
}

std::string WidthResponse::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  if (!fitted) {
    out << "width response not fitted (" << samples << " samples over " << clusters << " strokes)";
    return out.str();
  }
  out << "width response over " << samples << " samples of " << clusters
      << " strokes: error " << offset_mm << " ± " << offset_se_mm << " mm at the model's width "
      << mean_model_width_mm << " mm, slope " << slope << " ± " << slope_se
      << ", residual sigma " << residual_sigma_mm << " mm";
  return out.str();
}

WidthResponse FitWidthResponse(const std::vector<WidthResponseSample>& samples,
                               const WidthResponseOptions& options) {
  options.Check();
  WidthResponse out;
  out.samples = static_cast<int>(samples.size());
  std::set<int> clusters;
  for (const WidthResponseSample& s : samples) clusters.insert(s.cluster);
  out.clusters = static_cast<int>(clusters.size());
  if (out.samples < options.min_samples || out.clusters < options.min_clusters) return out;

  const std::size_t n = samples.size();
  double mean = 0.0;
  for (const WidthResponseSample& s : samples) mean += s.model_width_mm;
  mean /= static_cast<double>(n);
  Eigen::MatrixXd x(n, 2);
  Eigen::VectorXd y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x(i, 0) = 1.0;
    x(i, 1) = samples[i].model_width_mm - mean;
    y(i) = samples[i].width_error_mm;
  }
  // A line needs spread in the model's width; without it only the offset.
  const bool with_slope = x.col(1).cwiseAbs().maxCoeff() > 1e-9;
  const int p = with_slope ? 2 : 1;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(2);
  double sigma = 0.0;
  for (int it = 0; it < options.max_iterations; ++it) {
    const Eigen::MatrixXd xp = x.leftCols(p);
    const Eigen::MatrixXd a = xp.transpose() * w.asDiagonal() * xp;
    const Eigen::VectorXd b = xp.transpose() * w.asDiagonal() * y;
    Eigen::VectorXd next = Eigen::VectorXd::Zero(2);
    next.head(p) = a.ldlt().solve(b);
    const Eigen::VectorXd r = y - x * next;
    std::vector<double> res(r.data(), r.data() + n);
    sigma = RobustSigma(res, UpperMedian(res));
    const bool converged = it > 0 && (next - beta).cwiseAbs().maxCoeff() < 1e-7;
    beta = next;
    if (converged || !(sigma > 0.0)) break;
    for (std::size_t i = 0; i < n; ++i) {
      const double u = std::abs(r(i)) / (options.huber_k * sigma);
      w(i) = u <= 1.0 ? 1.0 : 1.0 / u;
    }
  }
  // Cluster-robust (sandwich) covariance, strokes as clusters, with the
  // small-sample factor G / (G - 1).
  const Eigen::MatrixXd xp = x.leftCols(p);
  const Eigen::MatrixXd bread = (xp.transpose() * w.asDiagonal() * xp).inverse();
  const Eigen::VectorXd r = y - x * beta;
  std::map<int, Eigen::VectorXd> scores;
  for (std::size_t i = 0; i < n; ++i) {
    auto [it, inserted] = scores.try_emplace(samples[i].cluster, Eigen::VectorXd::Zero(p));
    it->second += w(i) * r(i) * xp.row(i).transpose();
  }
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(p, p);
  for (const auto& [cluster, u] : scores) meat += u * u.transpose();
  const double g = static_cast<double>(scores.size());
  const Eigen::MatrixXd covariance = bread * meat * bread * (g / (g - 1.0));

  out.fitted = true;
  out.mean_model_width_mm = mean;
  out.offset_mm = beta(0);
  out.slope = beta(1);
  out.offset_se_mm = std::sqrt(std::max(0.0, covariance(0, 0)));
  out.slope_se = with_slope ? std::sqrt(std::max(0.0, covariance(1, 1))) : 0.0;
  out.residual_sigma_mm = sigma;
  return out;
}

}  // namespace brushlab
