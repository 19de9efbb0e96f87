#include "modeling/model_selection.h"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {

std::string CrossValidationMethodToString(CrossValidationMethod method) {
  return method == CrossValidationMethod::kKFold ? "kfold" : "loso";
}

CrossValidationMethod StringToCrossValidationMethod(const std::string& text) {
  if (text == "kfold") return CrossValidationMethod::kKFold;
  if (text == "loso") return CrossValidationMethod::kLeaveOneSessionOut;
  throw Error("unknown cross-validation method '" + text + "' (expected kfold or loso)");
}

void CrossValidationOptions::Check() const {
  if (method == CrossValidationMethod::kKFold && folds < 2) {
    throw Error("cross-validation needs at least 2 folds");
  }
  if (min_order < 0 || max_order < min_order || max_order > 20) {
    throw Error("cross-validation orders must satisfy 0 <= min_order <= max_order <= 20");
  }
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    throw Error("rank_tolerance must be in (0, 1)");
  }
}

std::string CrossValidationSummary::BriefReport() const {
  std::ostringstream out;
  out << CrossValidationMethodToString(method) << " cross-validation, " << folds << " folds, "
      << scores.size() << " orders";
  if (chosen < 0) return out.str() + ": no order feasible";
  const OrderScore& b = scores[static_cast<std::size_t>(best)];
  const OrderScore& c = scores[static_cast<std::size_t>(chosen)];
  out << std::setprecision(4) << ": best (" << b.order_d << ", " << b.order_theta << ") "
      << b.rms_mm << " ± " << b.standard_error_mm << " mm, chosen (" << c.order_d << ", "
      << c.order_theta << ") " << c.rms_mm << " mm";
  return out.str();
}

void ChooseByOneStandardError(CrossValidationSummary* summary) {
  summary->best = -1;
  summary->chosen = -1;
  for (std::size_t i = 0; i < summary->scores.size(); ++i) {
    const OrderScore& s = summary->scores[i];
    if (!s.feasible) continue;
    if (summary->best < 0 || s.rms_mm < summary->scores[static_cast<std::size_t>(summary->best)].rms_mm) {
      summary->best = static_cast<int>(i);
    }
  }
  if (summary->best < 0) return;
  const OrderScore& best = summary->scores[static_cast<std::size_t>(summary->best)];
  const double limit = best.rms_mm + best.standard_error_mm;
  auto terms = [](const OrderScore& s) { return (s.order_d + 1) * (s.order_theta + 1); };
  for (std::size_t i = 0; i < summary->scores.size(); ++i) {
    const OrderScore& s = summary->scores[i];
    if (!s.feasible || s.rms_mm > limit) continue;
    if (summary->chosen < 0) {
      summary->chosen = static_cast<int>(i);
      continue;
    }
    const OrderScore& c = summary->scores[static_cast<std::size_t>(summary->chosen)];
    if (terms(s) < terms(c) || (terms(s) == terms(c) && s.rms_mm < c.rms_mm)) {
      summary->chosen = static_cast<int>(i);
    }
  }
}

CrossValidationSummary CrossValidateOrders(const FootprintData& data,
                                           const CrossValidationOptions& options) {
  options.Check();
  data.Check();
  const std::size_t n = data.size();
  // fold[k] of footprint k.
  std::vector<int> fold(n, 0);
  int folds = options.folds;
  if (options.method == CrossValidationMethod::kLeaveOneSessionOut) {
    if (data.session.empty()) throw Error("leave-one-session-out needs session labels");
    std::vector<int> sessions = data.session;
    std::sort(sessions.begin(), sessions.end());
    sessions.erase(std::unique(sessions.begin(), sessions.end()), sessions.end());
    if (sessions.size() < 2) {
      throw Error("leave-one-session-out cross-validation needs at least 2 sessions, got " +
                  std::to_string(sessions.size()));
    }
    folds = static_cast<int>(sessions.size());
    for (std::size_t k = 0; k < n; ++k) {
      fold[k] = static_cast<int>(std::lower_bound(sessions.begin(), sessions.end(),
                                                  data.session[k]) -
                                 sessions.begin());
    }
  } else {
    if (n < static_cast<std::size_t>(folds)) {
      throw Error(std::to_string(folds) + "-fold cross-validation needs at least " +
                  std::to_string(folds) + " footprints, got " + std::to_string(n));
    }
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(options.seed);
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t r = 0; r < n; ++r) fold[order[r]] = static_cast<int>(r % folds);
  }
  // Footprints at the same (d, θ) -- every session of a grid repeats its
  // points -- enter a least-squares fit only through their count and mean:
  // sum_k |y_k - x a|^2 = sum_g [n_g |ybar_g - x_g a|^2 + scatter_g]. So
  // each fold's fit factors one weighted row per distinct (d, θ) (X^T X and
  // X^T y are unchanged, the QR is still of X, never of X^T X), and each
  // held-out error is summed per distinct point; 150,000 footprints of a
  // 150-point grid cost no more than 150. Results equal fitting every fold
  // from its footprints (the polynomial space does not depend on the
  // affine scaling, so one scaling over all data serves every fold).
  std::map<std::pair<double, double>, int> group_of;
  std::vector<int> group(n);
  std::vector<std::pair<double, double>> points;
  for (std::size_t k = 0; k < n; ++k) {
    const auto [it, added] = group_of.try_emplace({data.pressure_mm[k], data.inclination_deg[k]},
                                                  static_cast<int>(points.size()));
    if (added) points.push_back(it->first);
    group[k] = it->second;
  }
  const std::size_t num_groups = points.size();
  // Cells: (fold, group) pairs that hold footprints.
  std::map<std::pair<int, int>, int> cell_of;
  std::vector<int> cell(n);
  std::vector<int> cell_fold, cell_group;
  for (std::size_t k = 0; k < n; ++k) {
    const auto [it, added] = cell_of.try_emplace({fold[k], group[k]}, static_cast<int>(cell_fold.size()));
    if (added) {
      cell_fold.push_back(fold[k]);
      cell_group.push_back(group[k]);
    }
    cell[k] = it->second;
  }
  const std::size_t num_cells = cell_fold.size();
  std::vector<double> cell_count(num_cells, 0.0);
  Eigen::MatrixXd cell_sum = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_cells), 16);
  for (std::size_t k = 0; k < n; ++k) {
    cell_count[static_cast<std::size_t>(cell[k])] += 1.0;
    cell_sum.row(cell[k]) += data.coordinates_mm.row(static_cast<Eigen::Index>(k));
  }
  Eigen::MatrixXd cell_mean = cell_sum;
  for (std::size_t c = 0; c < num_cells; ++c) cell_mean.row(static_cast<Eigen::Index>(c)) /= cell_count[c];
  // Scatter about the cell mean, second pass (stable).
  std::vector<double> cell_scatter(num_cells, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    cell_scatter[static_cast<std::size_t>(cell[k])] +=
        (data.coordinates_mm.row(static_cast<Eigen::Index>(k)) - cell_mean.row(cell[k])).squaredNorm();
  }
  std::vector<double> group_count(num_groups, 0.0);
  Eigen::MatrixXd group_sum = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_groups), 16);
  for (std::size_t c = 0; c < num_cells; ++c) {
    group_count[static_cast<std::size_t>(cell_group[c])] += cell_count[c];
    group_sum.row(cell_group[c]) += cell_sum.row(static_cast<Eigen::Index>(c));
  }
  std::vector<std::vector<int>> cells_of_fold(static_cast<std::size_t>(folds));
  for (std::size_t c = 0; c < num_cells; ++c) cells_of_fold[static_cast<std::size_t>(cell_fold[c])].push_back(static_cast<int>(c));

  // The design of every distinct point at the highest order; an order's
  // columns are a subset.
  const int max_order = options.max_order;
  const int nt_max = max_order + 1;
  std::vector<double> pd, pt;
  for (const auto& [d, t] : points) {
    pd.push_back(d);
    pt.push_back(t);
  }
  FootprintData range_data;
  range_data.pressure_mm = data.pressure_mm;
  range_data.inclination_deg = data.inclination_deg;
  const Eigen::MatrixXd design = DesignMatrix(pd, pt, max_order, max_order, PressureRange(range_data),
                                              InclinationRange(range_data));

  // Per fold: the training points (weight, mean) and the held-out cells.
  struct FoldData {
    std::vector<int> train_groups;
    Eigen::VectorXd sqrt_weight;
    Eigen::MatrixXd train_mean;  // (G_train, 16)
    double test_count = 0.0;
  };
  std::vector<FoldData> fold_data(static_cast<std::size_t>(folds));
  for (int f = 0; f < folds; ++f) {
    FoldData& fd = fold_data[static_cast<std::size_t>(f)];
    std::vector<double> out_count(num_groups, 0.0);
    Eigen::MatrixXd out_sum = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_groups), 16);
    for (int c : cells_of_fold[static_cast<std::size_t>(f)]) {
      out_count[static_cast<std::size_t>(cell_group[static_cast<std::size_t>(c)])] += cell_count[static_cast<std::size_t>(c)];
      out_sum.row(cell_group[static_cast<std::size_t>(c)]) += cell_sum.row(c);
      fd.test_count += cell_count[static_cast<std::size_t>(c)];
    }
    for (std::size_t g = 0; g < num_groups; ++g) {
      if (group_count[g] - out_count[g] > 0.5) fd.train_groups.push_back(static_cast<int>(g));
    }
    const Eigen::Index rows = static_cast<Eigen::Index>(fd.train_groups.size());
    fd.sqrt_weight.resize(rows);
    fd.train_mean.resize(rows, 16);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const int g = fd.train_groups[static_cast<std::size_t>(r)];
      const double w = group_count[static_cast<std::size_t>(g)] - out_count[static_cast<std::size_t>(g)];
      fd.sqrt_weight[r] = std::sqrt(w);
      fd.train_mean.row(r) = (group_sum.row(g) - out_sum.row(g)) / w;
    }
  }

  CrossValidationSummary summary;
  summary.method = options.method;
  summary.folds = folds;
  for (int m = options.min_order; m <= options.max_order; ++m) {
    for (int t = options.min_order; t <= options.max_order; ++t) {
      OrderScore score;
      score.order_d = m;
      score.order_theta = t;
      score.feasible = true;
      const int p = (m + 1) * (t + 1);
      std::vector<Eigen::Index> columns;
      for (int i = 0; i <= m; ++i) {
        for (int j = 0; j <= t; ++j) columns.push_back(i * nt_max + j);
      }
      std::vector<double> errors;
      for (int f = 0; f < folds && score.feasible; ++f) {
        const FoldData& fd = fold_data[static_cast<std::size_t>(f)];
        const Eigen::Index rows = static_cast<Eigen::Index>(fd.train_groups.size());
        // As FitFootprintModel: fewer footprints than terms, or rank < p,
        // is an order the fold cannot support.
        if (static_cast<double>(n) - fd.test_count < p || rows < p) {
          score.feasible = false;
          break;
        }
        Eigen::MatrixXd x(rows, p);
        for (Eigen::Index r = 0; r < rows; ++r) {
          for (int c = 0; c < p; ++c) {
            x(r, c) = fd.sqrt_weight[r] * design(fd.train_groups[static_cast<std::size_t>(r)], columns[static_cast<std::size_t>(c)]);
          }
        }
        Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(rows, p);
        qr.setThreshold(options.rank_tolerance);
        qr.compute(x);
        if (qr.rank() < p) {
          score.feasible = false;
          break;
        }
        const Eigen::MatrixXd y = fd.sqrt_weight.asDiagonal() * fd.train_mean;
        const Eigen::MatrixXd a = qr.solve(y);  // (p, 16)
        double sse = 0.0;
        for (int c : cells_of_fold[static_cast<std::size_t>(f)]) {
          const std::size_t cc = static_cast<std::size_t>(c);
          Eigen::RowVectorXd phi(p);
          for (int j = 0; j < p; ++j) phi[j] = design(cell_group[cc], columns[static_cast<std::size_t>(j)]);
          const Eigen::RowVectorXd e = cell_mean.row(c) - phi * a;
          sse += cell_scatter[cc] + cell_count[cc] * e.squaredNorm();
        }
        errors.push_back(sse / (16.0 * fd.test_count));
      }
      if (score.feasible) {
        const double k = static_cast<double>(errors.size());
        const double mean = std::accumulate(errors.begin(), errors.end(), 0.0) / k;
        double var = 0.0;
        for (double e : errors) var += (e - mean) * (e - mean);
        var /= std::max(1.0, k - 1.0);
        const double se_mse = std::sqrt(var / k);
        score.rms_mm = std::sqrt(mean);
        // Delta method: d sqrt(x) = dx / (2 sqrt(x)).
        score.standard_error_mm = score.rms_mm > 0 ? se_mse / (2.0 * score.rms_mm) : 0.0;
      } else {
        score.rms_mm = std::numeric_limits<double>::infinity();
        score.standard_error_mm = std::numeric_limits<double>::infinity();
      }
      summary.scores.push_back(score);
    }
  }
  ChooseByOneStandardError(&summary);
  return summary;
}

}  // namespace brushlab
