#include "modeling/footprint_model.h"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>
#include <thread>
#include <utility>

#include "datasets/error.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Powers s^0..s^order and their derivatives d(s^i)/ds.
void Powers(double s, int order, double* p, double* dp) {
  p[0] = 1.0;
  dp[0] = 0.0;
  for (int i = 1; i <= order; ++i) {
    p[i] = p[i - 1] * s;
    dp[i] = i * p[i - 1];
  }
}

// Asks the kernel for transparent huge pages on a large fresh output
// before it is first written: 1,000,000 predictions with derivatives are
// 384 MB, and faulting them in 4 KB pages costs more than computing them
// (about 1 s on a virtual machine). A hint only; harmless where unsupported.
void AdviseHugePages(CoordinateMatrix& m) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = 2u << 20;
  const std::size_t bytes = static_cast<std::size_t>(m.size()) * sizeof(double);
  if (bytes < 4 * kHuge) return;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(m.data());
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHuge - 1);
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)m;
#endif
}

// Everything the evaluation of rows needs; outputs row-major (N, 16), null
// when not asked for.
struct EvaluationKernel {
  const double* at = nullptr;  // a^T, (P, 16) row-major
  int order_d = 0;
  int order_theta = 0;
  VariableRange pressure;
  VariableRange inclination;
  const double* pressure_mm = nullptr;
  const double* inclination_deg = nullptr;
  double* f = nullptr;
  double* f_d = nullptr;
  double* f_t = nullptr;
  double* se = nullptr;
  const double* covariance = nullptr;  // (P, P), symmetric
  const double* sigma = nullptr;       // 16
};

// GCC builds the hot loop twice, for AVX2 + FMA and for any x86-64, and
// picks one when the program starts: the default build stays portable.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define BRUSHLAB_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define BRUSHLAB_VECTOR_CLONES
#endif

// Rows [begin, end), nested like Horner's scheme: per power i of d, the 16
// coordinates' polynomial in θ, b_i = sum_j a_ij s_θ^j (and d b_i / d θ),
// then f = sum_i s_d^i b_i; 16 contiguous coordinates per term vectorise.
BRUSHLAB_VECTOR_CLONES
void EvaluateRows(const EvaluationKernel& k, std::int64_t begin, std::int64_t end) {
  constexpr int kMaxTerms = 21 * 21;
  const int nt = k.order_theta + 1;
  const int p = (k.order_d + 1) * nt;
  const double ds_dd = k.pressure.ScaleDerivative();
  const double ds_dt = k.inclination.ScaleDerivative();
  const bool derivatives = k.f_d != nullptr;
  double pd[21], dpd[21], pt[21], dpt[21];
  alignas(64) double phi[kMaxTerms];
  for (std::int64_t row = begin; row < end; ++row) {
    Powers(k.pressure.Scale(k.pressure_mm[row]), k.order_d, pd, dpd);
    Powers(k.inclination.Scale(k.inclination_deg[row]), k.order_theta, pt, dpt);
    for (int j = 0; j < nt; ++j) dpt[j] *= ds_dt;
    alignas(64) double f[16] = {}, fd[16] = {}, ft[16] = {};
    for (int i = 0; i <= k.order_d; ++i) {
      alignas(64) double b[16] = {}, bt[16] = {};
      const double* a = k.at + 16 * i * nt;
      if (derivatives) {
        for (int j = 0; j < nt; ++j, a += 16) {
          for (int c = 0; c < 16; ++c) {
            b[c] += a[c] * pt[j];
            bt[c] += a[c] * dpt[j];
          }
        }
        const double w = pd[i], wd = dpd[i] * ds_dd;
        for (int c = 0; c < 16; ++c) {
          f[c] += w * b[c];
          fd[c] += wd * b[c];
          ft[c] += w * bt[c];
        }
      } else {
        for (int j = 0; j < nt; ++j, a += 16) {
          for (int c = 0; c < 16; ++c) b[c] += a[c] * pt[j];
        }
        for (int c = 0; c < 16; ++c) f[c] += pd[i] * b[c];
      }
    }
    double* out_f = k.f + 16 * row;
    for (int c = 0; c < 16; ++c) out_f[c] = f[c];
    if (derivatives) {
      double* out_d = k.f_d + 16 * row;
      double* out_t = k.f_t + 16 * row;
      for (int c = 0; c < 16; ++c) {
        out_d[c] = fd[c];
        out_t[c] = ft[c];
      }
    }
    if (k.se != nullptr) {
      // phi^T C phi, C = (X^T X)^{-1}: the leverage of the query.
      for (int i = 0; i <= k.order_d; ++i) {
        for (int j = 0; j < nt; ++j) phi[i * nt + j] = pd[i] * pt[j];
      }
      double q = 0.0;
      for (int i = 0; i < p; ++i) {
        double sum = 0.0;
        for (int j = 0; j < p; ++j) sum += k.covariance[static_cast<std::size_t>(i) * p + j] * phi[j];
        q += phi[i] * sum;
      }
      const double root = std::sqrt(std::max(0.0, q));
      double* out_se = k.se + 16 * row;
      for (int c = 0; c < 16; ++c) out_se[c] = k.sigma[c] * root;
    }
  }
}

std::string Where(const FootprintData& data, std::size_t k) {
  std::string where = "footprint " + std::to_string(k);
  if (k < data.stroke.size()) where += " (stroke " + std::to_string(data.stroke[k]) + ")";
  return where;
}

std::string RankMessage(const FootprintData& data, const FitOptions& options, int rank) {
  const int p = options.NumTerms();
  std::set<double> pressures(data.pressure_mm.begin(), data.pressure_mm.end());
  std::set<double> inclinations(data.inclination_deg.begin(), data.inclination_deg.end());
  std::set<std::pair<double, double>> pairs;
  for (std::size_t k = 0; k < data.size(); ++k) {
    pairs.emplace(data.pressure_mm[k], data.inclination_deg[k]);
  }
  std::ostringstream out;
  out << "rank " << rank << " < p = " << p << ": the data cannot determine the "
      << p << " coefficients of orders (" << options.order_d << ", " << options.order_theta
      << ")";
  std::vector<std::string> reasons;
  if (static_cast<int>(inclinations.size()) < options.order_theta + 1) {
    reasons.push_back("only " + std::to_string(inclinations.size()) +
                      " distinct inclination(s), order_theta " +
                      std::to_string(options.order_theta) + " needs " +
                      std::to_string(options.order_theta + 1) +
                      ": add strokes at more inclinations");
  }
  if (static_cast<int>(pressures.size()) < options.order_d + 1) {
    reasons.push_back("only " + std::to_string(pressures.size()) +
                      " distinct pressure(s), order_d " + std::to_string(options.order_d) +
                      " needs " + std::to_string(options.order_d + 1) +
                      ": add strokes at more pressures");
  }
  if (static_cast<int>(pairs.size()) < p) {
    reasons.push_back("only " + std::to_string(pairs.size()) + " distinct (d, θ) pair(s) for " +
                      std::to_string(p) + " coefficients (duplicates add nothing): add strokes "
                      "at new (d, θ)");
  }
  if (reasons.empty()) {
    reasons.push_back("the (d, θ) points are degenerate for this basis: add strokes spread "
                      "over the grid");
  }
  for (const std::string& r : reasons) out << "; " << r;
  out << "; or lower the order (--order)";
  return out.str();
}

}  // namespace

FootprintData FootprintData::Subset(const std::vector<std::size_t>& rows) const {
  FootprintData out;
  out.coordinates_mm.resize(static_cast<Eigen::Index>(rows.size()), 16);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::size_t k = rows[r];
    THROW_CHECK(k < size());
    out.pressure_mm.push_back(pressure_mm[k]);
    out.inclination_deg.push_back(inclination_deg[k]);
    out.coordinates_mm.row(static_cast<Eigen::Index>(r)) =
        coordinates_mm.row(static_cast<Eigen::Index>(k));
    if (!session.empty()) out.session.push_back(session[k]);
    if (!stroke.empty()) out.stroke.push_back(stroke[k]);
  }
  return out;
}

void FootprintData::Check() const {
  const std::size_t n = size();
  if (inclination_deg.size() != n || static_cast<std::size_t>(coordinates_mm.rows()) != n ||
      (!session.empty() && session.size() != n) || (!stroke.empty() && stroke.size() != n)) {
    throw Error("footprint data: pressure, inclination, coordinate, session and stroke "
                "counts differ");
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(pressure_mm[k]) || !std::isfinite(inclination_deg[k])) {
      throw Error(Where(*this, k) + ": pressure or inclination is not finite");
    }
    if (!coordinates_mm.row(static_cast<Eigen::Index>(k)).allFinite()) {
      throw Error(Where(*this, k) + ": a vertex coordinate is NaN or infinite");
    }
  }
}

void FitOptions::Check() const {
  if (order_d < 0 || order_d > 20) throw Error("order_d must be in 0..20");
  if (order_theta < 0 || order_theta > 20) throw Error("order_theta must be in 0..20");
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    throw Error("rank_tolerance must be in (0, 1)");
  }
}

bool FitSummary::IsUsable() const {
  return footprints > num_terms && rank == num_terms && std::isfinite(condition_number) &&
         std::isfinite(total_rms_mm);
}

std::string FitSummary::BriefReport() const {
  std::ostringstream out;
  out << "order (" << order_d << ", " << order_theta << "), " << num_terms << " terms, "
      << footprints << " footprints, rank " << rank << ", condition " << std::setprecision(3)
      << condition_number << ", RMS " << std::setprecision(4) << total_rms_mm << " mm"
      << (IsUsable() ? "" : " (NOT USABLE)");
  return out.str();
}

std::size_t ModelPrediction::NumOutOfRange() const {
  return static_cast<std::size_t>(std::count(out_of_range.begin(), out_of_range.end(), true));
}

FootprintModel::FootprintModel(int order_d, int order_theta, VariableRange pressure_mm,
                               VariableRange inclination_deg,
                               const std::vector<double>& coefficients,
                               const std::vector<double>& covariance_unscaled,
                               const std::vector<double>& sigma_mm)
    : order_d_(order_d), order_theta_(order_theta), pressure_(pressure_mm),
      inclination_(inclination_deg) {
  if (order_d < 0 || order_theta < 0) throw Error("model orders must be >= 0");
  const int p = num_terms();
  if (coefficients.size() != static_cast<std::size_t>(16 * p)) {
    throw Error("model: " + std::to_string(coefficients.size()) + " coefficients, expected 16 x " +
                std::to_string(p));
  }
  a_ = Eigen::Map<const Eigen::Matrix<double, 16, Eigen::Dynamic, Eigen::RowMajor>>(
      coefficients.data(), 16, p);
  if (!covariance_unscaled.empty()) {
    if (covariance_unscaled.size() != static_cast<std::size_t>(p * p)) {
      throw Error("model: covariance has " + std::to_string(covariance_unscaled.size()) +
                  " values, expected " + std::to_string(p) + " x " + std::to_string(p));
    }
    covariance_unscaled_ = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                                          Eigen::RowMajor>>(
        covariance_unscaled.data(), p, p);
  }
  if (!sigma_mm.empty()) {
    if (sigma_mm.size() != 16) throw Error("model: residual sigma needs 16 values");
    sigma_ = Eigen::Map<const Eigen::VectorXd>(sigma_mm.data(), 16);
  }
}

Eigen::Matrix<double, 16, Eigen::Dynamic> FootprintModel::CoefficientStandardErrors() const {
  Eigen::Matrix<double, 16, Eigen::Dynamic> se(16, num_terms());
  if (!HasStandardErrors()) {
    se.setConstant(kNaN);
    return se;
  }
  const Eigen::VectorXd diag = covariance_unscaled_.diagonal().cwiseMax(0.0).cwiseSqrt();
  se = sigma_ * diag.transpose();
  return se;
}

std::vector<double> FootprintModel::CoefficientsRowMajor() const {
  std::vector<double> out(static_cast<std::size_t>(16 * num_terms()));
  Eigen::Map<Eigen::Matrix<double, 16, Eigen::Dynamic, Eigen::RowMajor>>(out.data(), 16,
                                                                         num_terms()) = a_;
  return out;
}

std::vector<double> FootprintModel::CovarianceRowMajor() const {
  std::vector<double> out(static_cast<std::size_t>(covariance_unscaled_.size()));
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      out.data(), covariance_unscaled_.rows(), covariance_unscaled_.cols()) = covariance_unscaled_;
  return out;
}

ModelPrediction FootprintModel::Evaluate(const std::vector<double>& pressure_mm,
                                         const std::vector<double>& inclination_deg,
                                         const EvaluateOptions& options) const {
  ModelPrediction out;
  EvaluateInto(pressure_mm, inclination_deg, options, &out);
  return out;
}

void FootprintModel::EvaluateInto(const std::vector<double>& pressure_mm,
                                  const std::vector<double>& inclination_deg,
                                  const EvaluateOptions& options, ModelPrediction* out) const {
  THROW_CHECK(out != nullptr);
  if (pressure_mm.size() != inclination_deg.size()) {
    throw Error("model evaluation: " + std::to_string(pressure_mm.size()) + " pressures but " +
                std::to_string(inclination_deg.size()) + " inclinations");
  }
  THROW_CHECK(a_.cols() == num_terms());
  const Eigen::Index n = static_cast<Eigen::Index>(pressure_mm.size());
  const int p = num_terms();
  const bool derivatives = options.derivatives;
  const bool se = options.standard_errors && HasStandardErrors();
  // resize() keeps the storage when the size is unchanged: a caller that
  // evaluates batches of one size allocates (and page-faults) once.
  out->coordinates_mm.resize(n, 16);
  out->out_of_range.resize(static_cast<std::size_t>(n));
  if (derivatives) {
    out->d_by_pressure.resize(n, 16);
    out->d_by_inclination.resize(n, 16);
  } else {
    out->d_by_pressure.resize(0, 16);
    out->d_by_inclination.resize(0, 16);
  }
  if (options.standard_errors) {
    out->standard_error_mm.resize(n, 16);
    if (!se) out->standard_error_mm.setConstant(kNaN);
  } else {
    out->standard_error_mm.resize(0, 16);
  }
  AdviseHugePages(out->coordinates_mm);
  AdviseHugePages(out->d_by_pressure);
  AdviseHugePages(out->d_by_inclination);
  AdviseHugePages(out->standard_error_mm);
  // Queries are checked, and flagged, before any work is shared out.
  for (Eigen::Index row = 0; row < n; ++row) {
    const std::size_t k = static_cast<std::size_t>(row);
    const double d = pressure_mm[k];
    const double t = inclination_deg[k];
    if (!std::isfinite(d) || !std::isfinite(t)) {
      throw Error("model evaluation: query " + std::to_string(k) + " (" + std::to_string(d) +
                  ", " + std::to_string(t) + ") is not finite");
    }
    out->out_of_range[k] = !pressure_.Contains(d) || !inclination_.Contains(t);
  }

  // a^T, (P, 16) row-major: term k's 16 coefficients are contiguous, so
  // the inner loop over coordinates vectorises.
  std::vector<double> at(static_cast<std::size_t>(16 * p));
  for (int k = 0; k < p; ++k) {
    for (int c = 0; c < 16; ++c) at[static_cast<std::size_t>(16 * k + c)] = a_(c, k);
  }
  EvaluationKernel kernel;
  kernel.at = at.data();
  kernel.order_d = order_d_;
  kernel.order_theta = order_theta_;
  kernel.pressure = pressure_;
  kernel.inclination = inclination_;
  kernel.pressure_mm = pressure_mm.data();
  kernel.inclination_deg = inclination_deg.data();
  kernel.f = out->coordinates_mm.data();
  kernel.f_d = derivatives ? out->d_by_pressure.data() : nullptr;
  kernel.f_t = derivatives ? out->d_by_inclination.data() : nullptr;
  kernel.se = se ? out->standard_error_mm.data() : nullptr;
  kernel.covariance = se ? covariance_unscaled_.data() : nullptr;
  kernel.sigma = se ? sigma_.data() : nullptr;
  // Large batches are shared between the cores: each thread also takes the
  // page faults of its part of a fresh output.
  const std::int64_t threads =
      n < 65536 ? 1
                : std::clamp<std::int64_t>(std::thread::hardware_concurrency(), 1, 8);
  if (threads == 1) {
    EvaluateRows(kernel, 0, n);
    return;
  }
  std::vector<std::thread> workers;
  for (std::int64_t w = 0; w < threads; ++w) {
    const std::int64_t begin = n * w / threads, end = n * (w + 1) / threads;
    workers.emplace_back([&kernel, begin, end] { EvaluateRows(kernel, begin, end); });
  }
  for (std::thread& worker : workers) worker.join();
}

Eigen::MatrixXd DesignMatrix(const std::vector<double>& pressure_mm,
                             const std::vector<double>& inclination_deg, int order_d,
                             int order_theta, const VariableRange& pressure,
                             const VariableRange& inclination) {
  THROW_CHECK(pressure_mm.size() == inclination_deg.size());
  const int nt = order_theta + 1;
  Eigen::MatrixXd x(static_cast<Eigen::Index>(pressure_mm.size()), (order_d + 1) * nt);
  std::vector<double> pd(order_d + 1), dpd(order_d + 1), pt(nt), dpt(nt);
  for (std::size_t k = 0; k < pressure_mm.size(); ++k) {
    Powers(pressure.Scale(pressure_mm[k]), order_d, pd.data(), dpd.data());
    Powers(inclination.Scale(inclination_deg[k]), order_theta, pt.data(), dpt.data());
    for (int i = 0; i <= order_d; ++i) {
      for (int j = 0; j < nt; ++j) x(static_cast<Eigen::Index>(k), i * nt + j) = pd[i] * pt[j];
    }
  }
  return x;
}

VariableRange PressureRange(const FootprintData& data) {
  if (data.size() == 0) return {};
  const auto [lo, hi] = std::minmax_element(data.pressure_mm.begin(), data.pressure_mm.end());
  return {*lo, *hi};
}

VariableRange InclinationRange(const FootprintData& data) {
  if (data.size() == 0) return {};
  const auto [lo, hi] =
      std::minmax_element(data.inclination_deg.begin(), data.inclination_deg.end());
  return {*lo, *hi};
}

FootprintModel FitFootprintModel(const FootprintData& data, const FitOptions& options,
                                 FitSummary* summary) {
  options.Check();
  data.Check();
  if (data.size() == 0) throw Error("no footprints to fit");
  const int p = options.NumTerms();
  const Eigen::Index n = static_cast<Eigen::Index>(data.size());

  FootprintModel model;
  model.order_d_ = options.order_d;
  model.order_theta_ = options.order_theta;
  model.pressure_ = PressureRange(data);
  model.inclination_ = InclinationRange(data);
  const Eigen::MatrixXd x =
      DesignMatrix(data.pressure_mm, data.inclination_deg, options.order_d, options.order_theta,
                   model.pressure_, model.inclination_);

  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x.rows(), x.cols());
  qr.setThreshold(options.rank_tolerance);
  qr.compute(x);
  const int rank = static_cast<int>(qr.rank());
  if (rank < p || n < p) throw Error(RankMessage(data, options, rank));

  const Eigen::MatrixXd solution = qr.solve(data.coordinates_mm);  // (P, 16)
  model.a_ = solution.transpose();

  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::VectorXd singular = Eigen::JacobiSVD<Eigen::MatrixXd>(r).singularValues();
  const Eigen::MatrixXd r_inv =
      r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd c_perm = r_inv * r_inv.transpose();
  const auto& perm = qr.colsPermutation();
  model.covariance_unscaled_ = perm * c_perm * perm.transpose();

  const CoordinateMatrix residuals = data.coordinates_mm - x * solution;
  const Eigen::Matrix<double, 1, 16> rss = residuals.colwise().squaredNorm();
  model.sigma_.resize(16);
  for (int c = 0; c < 16; ++c) {
    model.sigma_[c] = n > p ? std::sqrt(rss[c] / static_cast<double>(n - p)) : kNaN;
  }

  if (summary != nullptr) {
    *summary = FitSummary();
    summary->order_d = options.order_d;
    summary->order_theta = options.order_theta;
    summary->footprints = n;
    summary->num_terms = p;
    summary->rank = rank;
    summary->condition_number = singular[0] / singular[p - 1];
    summary->rms_mm.resize(16);
    summary->sigma_mm.resize(16);
    for (int c = 0; c < 16; ++c) {
      summary->rms_mm[c] = std::sqrt(rss[c] / static_cast<double>(n));
      summary->sigma_mm[c] = model.sigma_[c];
    }
    summary->total_rms_mm = std::sqrt(rss.sum() / static_cast<double>(16 * n));
  }
  return model;
}

CoordinateMatrix Residuals(const FootprintModel& model, const FootprintData& data) {
  EvaluateOptions options;
  options.derivatives = false;
  const ModelPrediction prediction =
      model.Evaluate(data.pressure_mm, data.inclination_deg, options);
  return data.coordinates_mm - prediction.coordinates_mm;
}

}  // namespace brushlab
