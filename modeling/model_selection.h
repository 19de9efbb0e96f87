#pragma once

// Choosing the orders (m, n) of the footprint model by cross-validation:
// k-fold over footprints, or leave-one-session-out (each session a fold, the
// honest test of a model meant for the next session). The chosen order is
// the smallest (fewest terms) whose CV error lies within one standard error
// of the best (the one-standard-error rule, Hastie, Tibshirani & Friedman,
// The Elements of Statistical Learning, 7.10): richer models must earn
// their terms.

#include <cstdint>
#include <string>
#include <vector>

#include "modeling/footprint_model.h"

namespace brushlab {

enum class CrossValidationMethod { kKFold, kLeaveOneSessionOut };
std::string CrossValidationMethodToString(CrossValidationMethod method);  // "kfold", "loso"
CrossValidationMethod StringToCrossValidationMethod(const std::string& text);

struct CrossValidationOptions {
  CrossValidationMethod method = CrossValidationMethod::kKFold;
  // Folds of k-fold, >= 2 (ignored for leave-one-session-out).
  int folds = 5;
  // Orders tried: every (m, n) with min <= m, n <= max.
  int min_order = 1;
  int max_order = 5;
  // Seed of the fold assignment (k-fold).
  std::uint64_t seed = 1;
  // As FitOptions::rank_tolerance.
  double rank_tolerance = 1e-10;

  void Check() const;
};

// One order's cross-validation figures. The error of a fold is the mean
// squared error over its held-out footprints and 16 coordinates.
struct OrderScore {
  int order_d = 0;
  int order_theta = 0;
  // False when a training fold could not determine the coefficients.
  bool feasible = false;
  // sqrt of the mean fold error, mm.
  double rms_mm = 0.0;
  // Standard error of rms_mm over the folds, mm.
  double standard_error_mm = 0.0;
};

struct CrossValidationSummary {
  CrossValidationMethod method = CrossValidationMethod::kKFold;
  int folds = 0;
  std::vector<OrderScore> scores;
  // Indices into scores; -1 when no order was feasible.
  int best = -1;
  int chosen = -1;

  bool IsUsable() const { return chosen >= 0; }
  std::string BriefReport() const;
};

// Sets summary's best (the feasible score of least rms_mm) and chosen (the
// fewest terms within one standard error of it) over its scores; -1 when
// none is feasible.
void ChooseByOneStandardError(CrossValidationSummary* summary);

// Throws brushlab::Error for too few footprints or sessions for the folds.
CrossValidationSummary CrossValidateOrders(const FootprintData& data,
                                           const CrossValidationOptions& options);

}  // namespace brushlab
