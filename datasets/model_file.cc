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

void WriteModelFile(const std::string& path, const ModelFileData& input, bool replace) {
  ModelFileData model = input;
  if (model.order_d < 0 || model.order_theta < 0) throw Error("model orders must be >= 0");
  THROW_CHECK(model.coefficients.size() == 16 * model.num_terms());
  THROW_CHECK(model.rms_mm.empty() || model.rms_mm.size() == 16);
  if (model.model_id.empty()) model.model_id = NewUuid();
  if (model.created_utc.empty()) model.created_utc = UtcNowIso8601();

  const WriteLock lock = WriteLock::Acquire(path);
  TransactionOptions options;
  options.create = !(replace && std::filesystem::exists(path));
  options.finalize = [](h5::File& file) { StampHeader(file, FileKind::kModel); };
  WriteTransaction(
      path, lock,
      [&](h5::File& file) {
        for (const auto& child : file.Children()) file.Remove(child);
        file.SetAttribute("model_id", model.model_id);
        file.SetAttribute("created_utc", model.created_utc);
        file.SetAttribute("brush", model.brush);
        file.SetAttribute("notes", model.notes);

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

        std::vector<std::string> ids, hashes, names;
        std::vector<std::int64_t> counts;
        for (const TrainingSession& s : model.training) {
          ids.push_back(s.session_id);
          hashes.push_back(s.content_sha256);
          names.push_back(s.file_name);
          counts.push_back(s.footprints);
        }
        h5::Table sessions;
        sessions.Add("session_id", ids)
            .Add("content_sha256", hashes)
            .Add("file_name", names)
            .Add("footprints", counts, "1");
        file.CreateGroup("/training").WriteTable("sessions", sessions);

        const h5::Group fit = file.CreateGroup("/fit");
        fit.SetAttribute("rank", model.rank);
        fit.SetAttribute("condition_number", model.condition_number);
        fit.SetAttribute("footprints", model.footprints);
        std::vector<double> rms = model.rms_mm;
        if (rms.empty()) rms.assign(16, std::numeric_limits<double>::quiet_NaN());
        fit.Write<double>("rms_mm", {16}, rms, "mm");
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
  const auto ids = sessions.ReadStringField("session_id");
  const auto hashes = sessions.ReadStringField("content_sha256");
  const auto names = sessions.ReadStringField("file_name");
  const auto counts = sessions.ReadIntField("footprints");
  for (std::size_t i = 0; i < ids.size(); ++i) {
    model.training.push_back({ids[i], hashes[i], names[i], counts[i]});
  }

  const h5::Group fit = file.OpenGroup("/fit");
  model.rank = fit.GetIntAttribute("rank");
  model.condition_number = fit.GetDoubleAttribute("condition_number");
  model.footprints = fit.GetIntAttribute("footprints");
  model.rms_mm = fit.OpenDataset("rms_mm").Read<double>();
  return model;
}

}  // namespace brushlab
