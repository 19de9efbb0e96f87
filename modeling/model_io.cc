#include "modeling/model_io.h"

namespace brushlab {

ModelFileData MakeModelFileData(const FootprintModel& model, const FitSummary& summary,
                                const std::string& fit_method) {
  ModelFileData file;
  file.order_d = model.order_d();
  file.order_theta = model.order_theta();
  file.coefficients = model.CoefficientsRowMajor();
  file.pressure_min_mm = model.pressure_range_mm().min;
  file.pressure_max_mm = model.pressure_range_mm().max;
  file.inclination_min_deg = model.inclination_range_deg().min;
  file.inclination_max_deg = model.inclination_range_deg().max;
  file.rms_mm = summary.rms_mm;
  file.rank = summary.rank;
  file.condition_number = summary.condition_number;
  file.footprints = summary.footprints;
  file.fit_method = fit_method;
  if (model.HasStandardErrors()) {
    file.sigma_mm.assign(model.sigma_mm().data(), model.sigma_mm().data() + 16);
    file.covariance_unscaled = model.CovarianceRowMajor();
    const Eigen::Matrix<double, 16, Eigen::Dynamic> se = model.CoefficientStandardErrors();
    file.coefficient_standard_errors_mm.resize(static_cast<std::size_t>(se.size()));
    Eigen::Map<Eigen::Matrix<double, 16, Eigen::Dynamic, Eigen::RowMajor>>(
        file.coefficient_standard_errors_mm.data(), 16, se.cols()) = se;
  }
  return file;
}

void AddCrossValidation(const CrossValidationSummary& cv, ModelFileData* file) {
  file->cv_method = CrossValidationMethodToString(cv.method);
  file->cv_folds = cv.folds;
  file->cross_validation.clear();
  for (const OrderScore& s : cv.scores) {
    file->cross_validation.push_back({s.order_d, s.order_theta, s.rms_mm, s.standard_error_mm});
  }
}

void AddOutliers(const std::vector<Outlier>& outliers,
                 const std::vector<TrainingSession>& sessions, ModelFileData* file) {
  file->outliers.clear();
  for (const Outlier& o : outliers) {
    ModelFileData::OutlierRow row;
    if (o.session >= 0 && static_cast<std::size_t>(o.session) < sessions.size()) {
      row.session_id = sessions[static_cast<std::size_t>(o.session)].session_id;
    }
    row.stroke = o.stroke;
    row.rms_residual_mm = o.rms_residual_mm;
    row.standardized = o.standardized;
    file->outliers.push_back(row);
  }
}

FootprintModel ModelFromFileData(const ModelFileData& file) {
  return FootprintModel(file.order_d, file.order_theta,
                        {file.pressure_min_mm, file.pressure_max_mm},
                        {file.inclination_min_deg, file.inclination_max_deg}, file.coefficients,
                        file.covariance_unscaled, file.sigma_mm);
}

}  // namespace brushlab
