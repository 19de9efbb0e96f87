#pragma once

// The whole fit of a model file from a training set read from sessions
// (modeling/training_set.h): optional cross-validation over orders (and
// `auto` order by the one-standard-error rule), least squares or a robust
// fit, and the model file record with the training set, CV curve and
// outliers. Shared by `brushlab fit` and the demo.

#include <optional>
#include <string>

#include "datasets/model_file.h"
#include "modeling/model_selection.h"
#include "modeling/offset_order.h"
#include "modeling/robust_fit.h"
#include "modeling/training_set.h"

namespace brushlab {

struct SessionFitOptions {
  // Orders (m, n) when not auto_order, each in 0..20.
  int order_d = 3;
  int order_theta = 3;
  // Choose the order by cross-validation (implies cross_validate).
  bool auto_order = false;
  // Run cross-validation over orders and store its curve in the model.
  bool cross_validate = false;
  CrossValidationOptions cv;
  // kNone: least squares (column-pivoted QR); else a robust Ceres fit.
  RobustLoss loss = RobustLoss::kNone;
  // The sideways offset at the orders its centres support (modeling/
  // offset_order.h; enabled = false: at the model's orders). A robust fit
  // fits both with `loss`; its outliers are the shape's.
  OffsetOrderOptions offset;
  std::string notes;

  void Check() const;
};

struct SessionFit {
  // Ready to write: coefficients, figures, training set, brush, CV, outliers.
  ModelFileData file;
  FitSummary summary;
  // Filled for a robust fit.
  RobustFitSummary robust;
  std::optional<CrossValidationSummary> cv;
  // The orders the sideways offset was fitted at.
  OffsetOrderChoice offset;

  // The fit's one line (robust: with the outlier count), and the offset's orders.
  std::string BriefReport() const;
};

// Throws brushlab::Error as FitFootprintModel and CrossValidateOrders do,
// and when auto_order finds no feasible order.
SessionFit FitTrainingSet(const TrainingSet& set, const SessionFitOptions& options);

}  // namespace brushlab
