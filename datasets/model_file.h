#pragma once

// Model files (schema brushlab.model): fitted footprint-model coefficients,
// their basis and variable scaling, the exact training set and fit figures.
// docs/schema.md documents every name. The fitting itself lives in
// modeling/; this is the file format.

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/record_table.h"

namespace brushlab {

// One session a model was trained on.
struct TrainingSession {
  std::string session_id;
  std::string content_sha256;
  std::string file_name;
  std::int64_t footprints = 0;
};

// Coefficients of f(d, θ) = Σ_{i<=order_d} Σ_{j<=order_theta} a_ij s_d^i s_θ^j
// for each of the 16 vertex coordinates (u1, v1, ..., u8, v8), where s_d and
// s_θ are d and θ scaled linearly from their training range to [-1, 1].
struct ModelFileData {
  std::string model_id;
  std::string created_utc;
  std::string software_version;
  std::string brush;
  std::string notes;
  int order_d = 3;
  int order_theta = 3;
  // Row-major (16, (order_d+1)*(order_theta+1)); column i*(order_theta+1)+j
  // holds a_ij, in mm.
  std::vector<double> coefficients;
  double pressure_min_mm = 0.0;
  double pressure_max_mm = 1.0;
  double inclination_min_deg = 0.0;
  double inclination_max_deg = 1.0;
  std::vector<TrainingSession> training;
  // One line per training session whose data did not match its
  // content_sha256 (changed outside brushlab) and was fitted on as it was
  // (`fit --accept-changed`), with both hashes; "" when none. The training
  // table holds the hash of the data fitted on.
  std::string changed_content_accepted;
  // Fit figures: RMS residual per coordinate (16), numerical rank of the
  // design matrix, its condition number, footprints used.
  std::vector<double> rms_mm;
  std::int64_t rank = 0;
  double condition_number = 0.0;
  std::int64_t footprints = 0;
  // How the coefficients were fitted: "least_squares", "huber", "cauchy".
  std::string fit_method = "least_squares";
  // Per coordinate (16): residual standard deviation sqrt(RSS / (N - P)) (for
  // a robust fit the robust scale), mm; empty if unknown.
  std::vector<double> sigma_mm;
  // (X^T X)^{-1} of the scaled design matrix, (P, P) row-major; the
  // covariance of coordinate r's coefficients is sigma_mm[r]^2 times it.
  // Empty if unknown.
  std::vector<double> covariance_unscaled;
  // Standard error of each coefficient, (16, P) row-major, mm; empty if
  // unknown.
  std::vector<double> coefficient_standard_errors_mm;

  // Cross-validation over orders, when run ("kfold", "loso"; empty: none).
  struct CrossValidationRow {
    std::int64_t order_d = 0;
    std::int64_t order_theta = 0;
    double rms_mm = 0.0;
    double standard_error_mm = 0.0;
  };
  std::string cv_method;
  std::int64_t cv_folds = 0;
  std::vector<CrossValidationRow> cross_validation;

  // Footprints whose residual stayed large in a robust fit.
  struct OutlierRow {
    std::string session_id;
    std::int64_t stroke = -1;
    double rms_residual_mm = 0.0;
    double standardized = 0.0;
  };
  std::vector<OutlierRow> outliers;

  std::size_t num_terms() const {
    return static_cast<std::size_t>((order_d + 1) * (order_theta + 1));
  }
};

// The columns of /training/sessions, /fit/cross_validation and /fit/outliers.
const RecordTable<TrainingSession>& TrainingSessionTable();
const RecordTable<ModelFileData::CrossValidationRow>& CrossValidationTable();
const RecordTable<ModelFileData::OutlierRow>& OutlierTable();

// Names of the 16 coordinates, in the order of the coefficient rows.
const std::vector<std::string>& ModelCoordinateNames();

// Root attribute of a model file holding changed_content_accepted.
inline constexpr char kModelChangedContentAttribute[] = "changed_content_accepted";

// Writes a new model file at `path` crash-safely; never replaces an existing
// file unless `replace` is set (then atomically, and only a model file: a
// session or any other file is refused).
void WriteModelFile(const std::string& path, const ModelFileData& model, bool replace = false);

// Reads and checks a model file (header, shapes, orders).
ModelFileData ReadModelFile(const std::string& path);

}  // namespace brushlab
