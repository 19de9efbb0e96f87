#include "modeling/model_summary.h"

#include <iomanip>
#include <sstream>

#include "modeling/footprint_model.h"
#include "modeling/model_io.h"
#include "modeling/sideways_offset.h"

namespace brushlab {

std::string FormatModelFile(const std::string& path, const ModelFileData& m) {
  std::ostringstream out;
  out << std::fixed;
  out << path << ": brushlab model " << m.model_id << "\n";
  out << "  created " << m.created_utc << " by " << m.software_version << "\n";
  out << "  brush: " << (m.brush.empty() ? "(not given)" : m.brush) << "\n";
  out << "  orders (d, theta): (" << m.order_d << ", " << m.order_theta << "), " << m.num_terms()
      << " terms, fitted by " << m.fit_method << "\n";
  out << std::setprecision(3) << "  training range: pressure " << m.pressure_min_mm << ".."
      << m.pressure_max_mm << " mm, inclination " << m.inclination_min_deg << ".."
      << m.inclination_max_deg << " deg\n";
  out << "  fit: " << m.footprints << " footprints, rank " << m.rank << ", condition "
      << std::setprecision(1) << m.condition_number << "\n";
  // The sideways offset over the grid, for a file that holds its model.
  if (!m.coefficients.empty()) {
    out << "  " << ModelSidewaysOffsetOverRange(ModelFromFileData(m)).BriefReport() << "\n";
  }
  const auto& names = ModelCoordinateNames();
  out << std::setprecision(4) << "  RMS residual (mm):";
  for (std::size_t c = 0; c < m.rms_mm.size(); ++c) {
    out << (c % 8 == 0 ? "\n    " : " ") << names[c] << "=" << m.rms_mm[c];
  }
  out << "\n";
  if (!m.sigma_mm.empty()) {
    out << "  residual sigma (mm):";
    for (std::size_t c = 0; c < m.sigma_mm.size(); ++c) {
      out << (c % 8 == 0 ? "\n    " : " ") << names[c] << "=" << m.sigma_mm[c];
    }
    out << "\n";
  }
  out << "  training set: " << m.training.size() << " session(s)\n";
  if (!m.changed_content_accepted.empty()) {
    out << "  fitted on sessions changed outside brushlab (--accept-changed):\n    " << m.changed_content_accepted
        << "\n";
  }
  for (const TrainingSession& s : m.training) {
    out << "    " << s.session_id << "  " << s.file_name << "  " << s.footprints
        << " footprints  sha256 " << s.content_sha256.substr(0, 16) << "\n";
  }
  if (!m.cross_validation.empty()) {
    out << "  cross-validation (" << m.cv_method << ", " << m.cv_folds
        << " folds): RMS held-out error, mm\n";
    for (const auto& row : m.cross_validation) {
      out << "    (" << row.order_d << ", " << row.order_theta << ")  " << row.rms_mm << " ± "
          << row.standard_error_mm
          << ((row.order_d == m.order_d && row.order_theta == m.order_theta) ? "  <- fitted" : "")
          << "\n";
    }
  }
  if (!m.outliers.empty()) {
    out << "  outliers: " << m.outliers.size() << "\n";
    for (const auto& o : m.outliers) {
      out << "    session " << o.session_id << " stroke " << o.stroke << ": RMS "
          << o.rms_residual_mm << " mm (" << std::setprecision(1) << o.standardized
          << " sigma)\n" << std::setprecision(4);
    }
  }
  return out.str();
}

std::string FormatOutliers(const ModelFileData& model) {
  std::ostringstream out;
  out << std::setprecision(3);
  for (const auto& o : model.outliers) {
    out << "  outlier: session " << o.session_id << " stroke " << o.stroke << ": RMS "
        << o.rms_residual_mm << " mm (" << o.standardized << " sigma)\n";
  }
  return out.str();
}

}  // namespace brushlab
