#include "modeling/session_fit.h"

#include <vector>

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
  return (file.fit_method == "least_squares" ? summary.BriefReport() : robust.BriefReport()) + "; " +
         offset.BriefReport();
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
    model = FitFootprintModelWithOffsetOrder(set.data, fit, options.offset, &out.summary, &out.offset);
  } else {
    RobustFitOptions robust;
    robust.loss = options.loss;
    out.offset.order_d = fit.order_d;
    out.offset.order_theta = fit.order_theta;
    if (!options.offset.enabled) {
      model = RobustFitFootprintModel(set.data, fit, robust, &out.robust);
      out.summary = out.robust.robust;
    } else {
      // The shape robustly (its outliers are the footprints'), the offset
      // and the departures robustly at their orders, joined.
      const SplitOffset split =
          SplitSidewaysOffset(set.data, options.offset.centre, fit.order_d, fit.order_theta);
      const FootprintModel shape = RobustFitFootprintModel(split.shape, fit, robust, &out.robust);
      // Their orders chosen without the shape's outliers, which would hide
      // every order's difference under their own error.
      std::vector<bool> outlier(set.data.size(), false);
      for (const Outlier& o : out.robust.outliers) outlier[o.index] = true;
      std::vector<std::size_t> kept;
      for (std::size_t k = 0; k < set.data.size(); ++k) {
        if (!outlier[k]) kept.push_back(k);
      }
      OffsetOrderOptions offset = options.offset;
      offset.loss = options.loss;
      model = JoinOffsetToShape(split, shape, fit, offset, kept, &out.offset);
      out.offset.loss = out.offset.own_orders ? options.loss : RobustLoss::kNone;
      out.summary = JoinedFitSummary(model, set.data, out.robust.robust);
    }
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
