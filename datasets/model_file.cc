#include "datasets/model_file.h"

#include <filesystem>
#include <limits>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/h5.h"
#include "datasets/provenance.h"

namespace brushlab {

const std::vector<std::string>& ModelCoordinateNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (int k = 1; k <= 8; ++k) {
      n.push_back("u" + std::to_string(k) + "_mm");
      n.push_back("v" + std::to_string(k) + "_mm");
    }
    return n;
  }();
  return names;
}

const RecordTable<TrainingSession>& TrainingSessionTable() {
  using T = TrainingSession;
  static const RecordTable<T> table({
      MakeColumn("session_id", &T::session_id, "", "The session's `session_id`."),
      MakeColumn("content_sha256", &T::content_sha256, "", "The session's `content_sha256`."),
      MakeColumn("file_name", &T::file_name, "", "The file it was read from."),
      MakeColumn("footprints", &T::footprints, "1", "Footprints used from it."),
  });
  return table;
}

const RecordTable<ModelFileData::CrossValidationRow>& CrossValidationTable() {
  using R = ModelFileData::CrossValidationRow;
  static const RecordTable<R> table({
      MakeColumn("order_d", &R::order_d, "1", "m."),
      MakeColumn("order_theta", &R::order_theta, "1", "n."),
      MakeColumn("rms_mm", &R::rms_mm, "mm", "sqrt of the mean held-out squared error."),
      MakeColumn("standard_error_mm", &R::standard_error_mm, "mm", "Its standard error over folds."),
  });
  return table;
}

const RecordTable<ModelFileData::OutlierRow>& OutlierTable() {
  using R = ModelFileData::OutlierRow;
  static const RecordTable<R> table({
      MakeColumn("session_id", &R::session_id, "", "The session."),
      MakeColumn("stroke", &R::stroke, "1", "The stroke of that session."),
      MakeColumn("rms_residual_mm", &R::rms_residual_mm, "mm", "RMS residual over 16 coordinates."),
      MakeColumn("standardized", &R::standardized, "1", "The same in robust sigmas."),
  });
  return table;
}

void WriteModelFile(const std::string& path, const ModelFileData& input, bool replace) {
  ModelFileData model = input;
  if (model.order_d < 0 || model.order_theta < 0) throw Error("model orders must be >= 0");
  THROW_CHECK(model.coefficients.size() == 16 * model.num_terms());
  THROW_CHECK(model.rms_mm.empty() || model.rms_mm.size() == 16);
  THROW_CHECK(model.sigma_mm.empty() || model.sigma_mm.size() == 16);
  THROW_CHECK(model.covariance_unscaled.empty() ||
              model.covariance_unscaled.size() == model.num_terms() * model.num_terms());
  THROW_CHECK(model.coefficient_standard_errors_mm.empty() ||
              model.coefficient_standard_errors_mm.size() == 16 * model.num_terms());
  if (model.model_id.empty()) model.model_id = NewUuid();
  if (model.created_utc.empty()) model.created_utc = UtcNowIso8601();

  if (replace && std::filesystem::exists(path)) RefuseToReplaceOtherKind(path, "brushlab.model");
  const WriteLock lock = WriteLock::Acquire(path);
  TransactionOptions options;
  options.create = !(replace && std::filesystem::exists(path));
  options.finalize = [](h5::File& file) {
    StampHeader(file, FileKind::kModel);
    return true;
  };
  WriteTransaction(
      path, lock,
      [&](h5::File& file) {
        for (const auto& child : file.Children()) file.Remove(child);
        file.SetAttribute("model_id", model.model_id);
        file.SetAttribute("created_utc", model.created_utc);
        file.SetAttribute("brush", model.brush);
        file.SetAttribute("notes", model.notes);
        if (!model.changed_content_accepted.empty()) {
          file.SetAttribute(kModelChangedContentAttribute, model.changed_content_accepted);
        } else if (file.HasAttribute(kModelChangedContentAttribute)) {
          file.DeleteAttribute(kModelChangedContentAttribute);
        }

        const h5::Group m = file.CreateGroup("/model");
        m.SetAttribute("order_d", static_cast<std::int64_t>(model.order_d));
        m.SetAttribute("order_theta", static_cast<std::int64_t>(model.order_theta));
        m.SetAttribute("basis",
                       "monomial s_d^i * s_theta^j; column i*(order_theta+1)+j; "
                       "s = 2*(x - min)/(max - min) - 1");
        m.Write<double>("coefficients", {16, model.num_terms()}, model.coefficients, "mm");
        m.WriteStrings("coordinates", ModelCoordinateNames());
        m.Write<double>("pressure_range_mm", {2}, {model.pressure_min_mm, model.pressure_max_mm},
                        "mm");
        m.Write<double>("inclination_range_deg", {2},
                        {model.inclination_min_deg, model.inclination_max_deg}, "deg");

        TrainingSessionTable().Write(file.CreateGroup("/training"), "sessions", model.training);

        const h5::Group fit = file.CreateGroup("/fit");
        fit.SetAttribute("rank", model.rank);
        fit.SetAttribute("condition_number", model.condition_number);
        fit.SetAttribute("footprints", model.footprints);
        std::vector<double> rms = model.rms_mm;
        if (rms.empty()) rms.assign(16, std::numeric_limits<double>::quiet_NaN());
        fit.Write<double>("rms_mm", {16}, rms, "mm");
        fit.SetAttribute("method", model.fit_method);
        if (!model.sigma_mm.empty()) fit.Write<double>("sigma_mm", {16}, model.sigma_mm, "mm");
        if (!model.covariance_unscaled.empty()) {
          fit.Write<double>("covariance_unscaled", {model.num_terms(), model.num_terms()},
                            model.covariance_unscaled, "1");
        }
        if (!model.coefficient_standard_errors_mm.empty()) {
          fit.Write<double>("coefficient_standard_errors_mm", {16, model.num_terms()},
                            model.coefficient_standard_errors_mm, "mm");
        }
        if (!model.cross_validation.empty()) {
          const h5::Dataset d =
              CrossValidationTable().Write(fit, "cross_validation", model.cross_validation);
          d.SetAttribute("method", model.cv_method);
          d.SetAttribute("folds", model.cv_folds);
        }
        if (!model.outliers.empty()) {
          OutlierTable().Write(fit, "outliers", model.outliers);
        }
      },
      options);
}

ModelFileData ReadModelFile(const std::string& path) {
  const h5::File file = OpenBrushlabFile(path, FileKind::kModel);
  ModelFileData model;
  auto text = [&](const char* name) {
    return file.HasAttribute(name) ? file.GetStringAttribute(name) : std::string();
  };
  model.model_id = text("model_id");
  model.created_utc = text("created_utc");
  model.software_version = text("software_version");
  model.brush = text("brush");
  model.notes = text("notes");
  if (file.HasAttribute(kModelChangedContentAttribute)) {
    model.changed_content_accepted = file.GetStringAttribute(kModelChangedContentAttribute);
  }

  const h5::Group m = file.OpenGroup("/model");
  model.order_d = static_cast<int>(m.GetIntAttribute("order_d"));
  model.order_theta = static_cast<int>(m.GetIntAttribute("order_theta"));
  if (model.order_d < 0 || model.order_theta < 0 || model.order_d > 20 ||
      model.order_theta > 20) {
    throw Error(m.Where() + ": orders (" + std::to_string(model.order_d) + ", " +
                std::to_string(model.order_theta) + ") out of range 0..20");
  }
  const h5::Dataset coefficients = m.OpenDataset("coefficients");
  if (coefficients.shape() != h5::Shape{16, model.num_terms()}) {
    throw Error(coefficients.Where() + ": shape does not match orders (" +
                std::to_string(model.order_d) + ", " + std::to_string(model.order_theta) +
                "): expected (16, " + std::to_string(model.num_terms()) + ")");
  }
  model.coefficients = coefficients.Read<double>();
  const auto pressure = m.OpenDataset("pressure_range_mm").Read<double>();
  const auto inclination = m.OpenDataset("inclination_range_deg").Read<double>();
  if (pressure.size() != 2 || inclination.size() != 2) {
    throw Error(m.Where() + ": pressure_range_mm and inclination_range_deg must hold 2 values");
  }
  model.pressure_min_mm = pressure[0];
  model.pressure_max_mm = pressure[1];
  model.inclination_min_deg = inclination[0];
  model.inclination_max_deg = inclination[1];

  const h5::Dataset sessions = file.OpenDataset("/training/sessions");
  model.training = TrainingSessionTable().Read(sessions);

  const h5::Group fit = file.OpenGroup("/fit");
  model.rank = fit.GetIntAttribute("rank");
  model.condition_number = fit.GetDoubleAttribute("condition_number");
  model.footprints = fit.GetIntAttribute("footprints");
  model.rms_mm = fit.OpenDataset("rms_mm").Read<double>();
  if (fit.HasAttribute("method")) model.fit_method = fit.GetStringAttribute("method");
  const std::size_t p = model.num_terms();
  auto read_checked = [&](const char* name, const h5::Shape& shape) {
    const h5::Dataset d = fit.OpenDataset(name);
    if (d.shape() != shape) throw Error(d.Where() + ": shape does not match the orders");
    return d.Read<double>();
  };
  if (fit.IsDataset("sigma_mm")) model.sigma_mm = read_checked("sigma_mm", {16});
  if (fit.IsDataset("covariance_unscaled")) {
    model.covariance_unscaled = read_checked("covariance_unscaled", {p, p});
  }
  if (fit.IsDataset("coefficient_standard_errors_mm")) {
    model.coefficient_standard_errors_mm =
        read_checked("coefficient_standard_errors_mm", {16, p});
  }
  if (fit.IsDataset("cross_validation")) {
    const h5::Dataset d = fit.OpenDataset("cross_validation");
    model.cv_method = d.HasAttribute("method") ? d.GetStringAttribute("method") : "";
    model.cv_folds = d.HasAttribute("folds") ? d.GetIntAttribute("folds") : 0;
    model.cross_validation = CrossValidationTable().Read(d);
  }
  if (fit.IsDataset("outliers")) {
    const h5::Dataset d = fit.OpenDataset("outliers");
    model.outliers = OutlierTable().Read(d);
  }
  return model;
}

}  // namespace brushlab
