#include "modeling/sideways_offset.h"

#include <iomanip>
#include <limits>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

// Columns of u3 and u7 in the model's (u1, v1, ..., u8, v8).
constexpr int kU3 = 4;
constexpr int kU7 = 12;

}  // namespace

std::string SidewaysOffsetSummary::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "sideways offset (u of the centre of vertices 3 and 7) "
      << min_mm << " mm at d " << std::setprecision(1) << min_pressure_mm << ", theta "
      << min_inclination_deg << " to " << std::setprecision(3) << max_mm << " mm at d "
      << std::setprecision(1) << max_pressure_mm << ", theta " << max_inclination_deg << ", mean "
      << std::setprecision(3) << mean_mm << " mm over " << points << " points";
  return out.str();
}

double ModelSidewaysOffsetMm(const FootprintModel& model, double pressure_mm, double inclination_deg) {
  EvaluateOptions options;
  options.derivatives = false;
  const ModelPrediction p = model.Evaluate({pressure_mm}, {inclination_deg}, options);
  return 0.5 * (p.coordinates_mm(0, kU3) + p.coordinates_mm(0, kU7));
}

SidewaysOffsetSummary ModelSidewaysOffset(const FootprintModel& model, const std::vector<double>& pressures_mm,
                                          const std::vector<double>& inclinations_deg) {
  if (pressures_mm.empty() || inclinations_deg.empty()) {
    throw Error("sideways offset: no pressures or no inclinations to evaluate at");
  }
  std::vector<double> d, t;
  for (double pressure : pressures_mm) {
    for (double inclination : inclinations_deg) {
      d.push_back(pressure);
      t.push_back(inclination);
    }
  }
  EvaluateOptions options;
  options.derivatives = false;
  const ModelPrediction p = model.Evaluate(d, t, options);
  SidewaysOffsetSummary s;
  s.points = static_cast<int>(d.size());
  s.min_mm = std::numeric_limits<double>::infinity();
  s.max_mm = -std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double offset = 0.5 * (p.coordinates_mm(static_cast<Eigen::Index>(k), kU3) +
                                 p.coordinates_mm(static_cast<Eigen::Index>(k), kU7));
    sum += offset;
    if (offset < s.min_mm) {
      s.min_mm = offset;
      s.min_pressure_mm = d[k];
      s.min_inclination_deg = t[k];
    }
    if (offset > s.max_mm) {
      s.max_mm = offset;
      s.max_pressure_mm = d[k];
      s.max_inclination_deg = t[k];
    }
  }
  s.mean_mm = sum / static_cast<double>(d.size());
  return s;
}

SidewaysOffsetSummary ModelSidewaysOffsetOverRange(const FootprintModel& model, int steps) {
  if (steps < 2) throw Error("sideways offset: steps must be >= 2");
  const auto spread = [&](const VariableRange& r) {
    std::vector<double> v;
    for (int i = 0; i < steps; ++i) v.push_back(r.min + (r.max - r.min) * i / (steps - 1));
    return v;
  };
  return ModelSidewaysOffset(model, spread(model.pressure_range_mm()), spread(model.inclination_range_deg()));
}

}  // namespace brushlab
