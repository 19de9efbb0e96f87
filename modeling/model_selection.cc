#include "modeling/model_selection.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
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
  std::vector<FootprintData> train(static_cast<std::size_t>(folds));
  std::vector<FootprintData> test(static_cast<std::size_t>(folds));
  for (int f = 0; f < folds; ++f) {
    std::vector<std::size_t> in, out;
    for (std::size_t k = 0; k < n; ++k) (fold[k] == f ? out : in).push_back(k);
    train[static_cast<std::size_t>(f)] = data.Subset(in);
    test[static_cast<std::size_t>(f)] = data.Subset(out);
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
      std::vector<double> errors;
      FitOptions fit;
      fit.order_d = m;
      fit.order_theta = t;
      fit.rank_tolerance = options.rank_tolerance;
      for (int f = 0; f < folds && score.feasible; ++f) {
        try {
          const FootprintModel model = FitFootprintModel(train[static_cast<std::size_t>(f)], fit);
          const CoordinateMatrix e = Residuals(model, test[static_cast<std::size_t>(f)]);
          errors.push_back(e.squaredNorm() / static_cast<double>(e.size()));
        } catch (const Error&) {
          score.feasible = false;
        }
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
  for (std::size_t i = 0; i < summary.scores.size(); ++i) {
    const OrderScore& s = summary.scores[i];
    if (!s.feasible) continue;
    if (summary.best < 0 || s.rms_mm < summary.scores[static_cast<std::size_t>(summary.best)].rms_mm) {
      summary.best = static_cast<int>(i);
    }
  }
  if (summary.best < 0) return summary;
  const OrderScore& best = summary.scores[static_cast<std::size_t>(summary.best)];
  const double limit = best.rms_mm + best.standard_error_mm;
  auto terms = [](const OrderScore& s) { return (s.order_d + 1) * (s.order_theta + 1); };
  for (std::size_t i = 0; i < summary.scores.size(); ++i) {
    const OrderScore& s = summary.scores[i];
    if (!s.feasible || s.rms_mm > limit) continue;
    if (summary.chosen < 0) {
      summary.chosen = static_cast<int>(i);
      continue;
    }
    const OrderScore& c = summary.scores[static_cast<std::size_t>(summary.chosen)];
    if (terms(s) < terms(c) || (terms(s) == terms(c) && s.rms_mm < c.rms_mm)) {
      summary.chosen = static_cast<int>(i);
    }
  }
  return summary;
}

}  // namespace brushlab
