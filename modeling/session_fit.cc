#include "modeling/session_fit.h"

#include "datasets/error.h"
#include "modeling/model_io.h"

namespace brushlab {

void SessionFitOptions::Check() const {
  if (!auto_order) {
    FitOptions fit;
    fit.order_d = order_d;
    fit.order_theta = order_theta;
    fit.Check();
  }
  if (auto_order || cross_validate) cv.Check();
}

std::string SessionFit::BriefReport() const {
  return file.fit_method == "least_squares" ? summary.BriefReport() : robust.BriefReport();
}

SessionFit FitTrainingSet(const TrainingSet& set, const SessionFitOptions& options) {
  options.Check();
  SessionFit out;
  FitOptions fit;
  fit.order_d = options.order_d;
  fit.order_theta = options.order_theta;
  if (options.auto_order || options.cross_validate) {
    out.cv = CrossValidateOrders(set.data, options.cv);
    if (options.auto_order) {
      if (!out.cv->IsUsable()) {
        throw Error("--order auto: no order from (" + std::to_string(options.cv.min_order) + ", " +
                    std::to_string(options.cv.min_order) + ") to (" +
                    std::to_string(options.cv.max_order) + ", " +
                    std::to_string(options.cv.max_order) + ") is feasible");
      }
      const OrderScore& chosen = out.cv->scores[static_cast<std::size_t>(out.cv->chosen)];
      fit.order_d = chosen.order_d;
      fit.order_theta = chosen.order_theta;
    }
  }
  FootprintModel model;
  if (options.loss == RobustLoss::kNone) {
    model = FitFootprintModel(set.data, fit, &out.summary);
  } else {
    RobustFitOptions robust;
    robust.loss = options.loss;
    model = RobustFitFootprintModel(set.data, fit, robust, &out.robust);
    out.summary = out.robust.robust;
  }
  out.file = MakeModelFileData(model, out.summary,
                               options.loss == RobustLoss::kNone
                                   ? "least_squares"
                                   : RobustLossToString(options.loss));
  out.file.training = set.sessions;
  for (const std::string& line : set.changed_content_accepted) {
    out.file.changed_content_accepted += (out.file.changed_content_accepted.empty() ? "" : "\n") + line;
  }
  out.file.brush = set.brush;
  out.file.notes = options.notes;
  if (out.cv) AddCrossValidation(*out.cv, &out.file);
  if (options.loss != RobustLoss::kNone) AddOutliers(out.robust.outliers, set.sessions, &out.file);
  return out;
}

}  // namespace brushlab
