#pragma once

// The polynomial footprint model of the paper (section III.C, eq. (1)-(3)):
// each of the 16 vertex coordinates (u1, v1, ..., u8, v8) of the footprint
// frame is a bivariate polynomial of pressure d and inclination θ,
//
//   f(d, θ) = Σ_{i<=m} Σ_{j<=n} a_ij s_d^i s_θ^j,
//
// with s_d, s_θ the variables scaled linearly from their training range to
// [-1, 1] (s = 2 (x - min) / (max - min) - 1). The paper solves the normal
// equations (eq. (3)); here the design matrix is factored by column-pivoted
// Householder QR, which loses no digits to squaring the condition number,
// reveals the rank, and gives the coefficients' covariance from R.
//
// Units: pressure in mm, inclination in degrees, coordinates in mm.

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace brushlab {

// Row-major (N, 16): row k holds u1, v1, ..., u8, v8 of footprint k, mm.
using CoordinateMatrix = Eigen::Matrix<double, Eigen::Dynamic, 16, Eigen::RowMajor>;

// The footprints a model is fitted from, one row per footprint.
struct FootprintData {
  std::vector<double> pressure_mm;
  std::vector<double> inclination_deg;
  CoordinateMatrix coordinates_mm;
  // Index into the training sessions (leave-one-session-out folds), per
  // footprint; empty means one session.
  std::vector<int> session;
  // The stroke of its session, per footprint (for outlier lists); may be empty.
  std::vector<int> stroke;

  std::size_t size() const { return pressure_mm.size(); }
  // The rows `rows` of this data set, in that order.
  FootprintData Subset(const std::vector<std::size_t>& rows) const;
  // Throws brushlab::Error for inconsistent sizes or a non-finite value,
  // naming the footprint (and its stroke).
  void Check() const;
};

struct FitOptions {
  // Highest power of the pressure d (m of eq. (1)), >= 0.
  int order_d = 3;
  // Highest power of the inclination θ (n of eq. (1)), >= 0.
  int order_theta = 3;
  // A pivot |R_kk| below rank_tolerance * |R_00| counts as zero (relative,
  // on the scaled design matrix), > 0 and < 1.
  double rank_tolerance = 1e-10;

  int NumTerms() const { return (order_d + 1) * (order_theta + 1); }
  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

// What a fit did and how well, over the training set.
struct FitSummary {
  int order_d = 0;
  int order_theta = 0;
  std::int64_t footprints = 0;
  int num_terms = 0;
  int rank = 0;
  // Ratio of the largest to the smallest singular value of the scaled
  // design matrix.
  double condition_number = 0.0;
  // Per coordinate (16): RMS residual sqrt(RSS / N) and the residual
  // standard deviation sqrt(RSS / (N - P)), mm (NaN when N == P).
  std::vector<double> rms_mm;
  std::vector<double> sigma_mm;
  // RMS residual over all 16 coordinates, mm.
  double total_rms_mm = 0.0;

  bool IsUsable() const;
  std::string BriefReport() const;
};

// The range of a variable the model was trained on, and its scaling.
struct VariableRange {
  double min = 0.0;
  double max = 1.0;

  // 2 (x - min) / (max - min) - 1; 0 for an empty range (a variable of
  // order 0 that never varied).
  double Scale(double x) const { return max > min ? 2.0 * (x - min) / (max - min) - 1.0 : 0.0; }
  // d s / d x.
  double ScaleDerivative() const { return max > min ? 2.0 / (max - min) : 0.0; }
  bool Contains(double x) const { return x >= min && x <= max; }
};

// Predictions at N points: row k of each matrix belongs to query k.
struct ModelPrediction {
  // The 8 vertices (u1, v1, ..., u8, v8), mm.
  CoordinateMatrix coordinates_mm;
  // d/dd (mm per mm) and d/dθ (mm per degree), in unscaled units; empty
  // unless derivatives were asked for.
  CoordinateMatrix d_by_pressure;
  CoordinateMatrix d_by_inclination;
  // Standard error of each predicted coordinate, mm; empty unless asked for
  // (and NaN when the model has no residual variance).
  CoordinateMatrix standard_error_mm;
  // True where (d, θ) lies outside the training range (an extrapolation).
  std::vector<bool> out_of_range;

  std::size_t NumOutOfRange() const;
};

struct EvaluateOptions {
  // Compute d_by_pressure and d_by_inclination.
  bool derivatives = true;
  // Compute standard_error_mm (P^2 work per point).
  bool standard_errors = false;
};

class FootprintModel {
 public:
  FootprintModel() = default;
  // A model from its parts (e.g. a model file): coefficients row-major
  // (16, P) in the basis above; covariance_unscaled (P, P) and sigma_mm (16)
  // may be empty (then no standard errors).
  FootprintModel(int order_d, int order_theta, VariableRange pressure_mm,
                 VariableRange inclination_deg, const std::vector<double>& coefficients,
                 const std::vector<double>& covariance_unscaled = {},
                 const std::vector<double>& sigma_mm = {});

  int order_d() const { return order_d_; }
  int order_theta() const { return order_theta_; }
  int num_terms() const { return (order_d_ + 1) * (order_theta_ + 1); }
  const VariableRange& pressure_range_mm() const { return pressure_; }
  const VariableRange& inclination_range_deg() const { return inclination_; }
  // (16, P): row r = coordinate r, column i*(order_theta+1)+j = a_ij.
  const Eigen::Matrix<double, 16, Eigen::Dynamic>& coefficients() const { return a_; }
  // (X^T X)^{-1} of the scaled design matrix X, (P, P); empty if unknown.
  const Eigen::MatrixXd& covariance_unscaled() const { return covariance_unscaled_; }
  // Residual standard deviation per coordinate, mm; empty if unknown.
  const Eigen::VectorXd& sigma_mm() const { return sigma_; }
  bool HasStandardErrors() const { return covariance_unscaled_.size() > 0 && sigma_.size() == 16; }
  // Standard error of each coefficient, (16, P), mm.
  Eigen::Matrix<double, 16, Eigen::Dynamic> CoefficientStandardErrors() const;

  std::vector<double> CoefficientsRowMajor() const;
  std::vector<double> CovarianceRowMajor() const;

  // Evaluates at pressure_mm[k], inclination_deg[k] for every k. Throws
  // brushlab::Error for different lengths or a non-finite query.
  ModelPrediction Evaluate(const std::vector<double>& pressure_mm,
                           const std::vector<double>& inclination_deg,
                           const EvaluateOptions& options = EvaluateOptions()) const;
  // The same into `out`, reusing its storage when the sizes match (no
  // allocation and no page faults for repeated batches of one size).
  void EvaluateInto(const std::vector<double>& pressure_mm,
                    const std::vector<double>& inclination_deg, const EvaluateOptions& options,
                    ModelPrediction* out) const;

 private:
  friend FootprintModel FitFootprintModel(const FootprintData&, const FitOptions&, FitSummary*);
  int order_d_ = 0;
  int order_theta_ = 0;
  VariableRange pressure_;
  VariableRange inclination_;
  Eigen::Matrix<double, 16, Eigen::Dynamic> a_;
  Eigen::MatrixXd covariance_unscaled_;
  Eigen::VectorXd sigma_;
};

// The design matrix (N, P) of `data` in the scaled basis.
Eigen::MatrixXd DesignMatrix(const std::vector<double>& pressure_mm,
                             const std::vector<double>& inclination_deg, int order_d,
                             int order_theta, const VariableRange& pressure,
                             const VariableRange& inclination);

// The range of each variable over `data`.
VariableRange PressureRange(const FootprintData& data);
VariableRange InclinationRange(const FootprintData& data);

// Linear least squares by column-pivoted QR. Throws brushlab::Error when the
// data cannot support the orders: "rank r < p" with what to add (more
// distinct pressures or inclinations, more distinct (d, θ) pairs, or a lower
// order); also for empty or non-finite data. `summary` may be null.
FootprintModel FitFootprintModel(const FootprintData& data, const FitOptions& options,
                                 FitSummary* summary = nullptr);

// Residuals (measured - predicted) of `model` on `data`, (N, 16), mm.
CoordinateMatrix Residuals(const FootprintModel& model, const FootprintData& data);

}  // namespace brushlab
