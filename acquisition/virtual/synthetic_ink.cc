#include "acquisition/virtual/synthetic_ink.h"

#include <cmath>
#include <numbers>

#include "acquisition/grid_plan.h"
#include "datasets/error.h"

namespace brushlab {
namespace {
constexpr double kRad = std::numbers::pi / 180.0;
}  // namespace

void SyntheticInkOptions::Check() const {
  if (!(pressure_ramp_fraction > 0.0 && pressure_ramp_fraction <= 1.0)) {
    throw Error("synthetic ink: pressure_ramp_fraction must be in (0, 1]");
  }
  if (!(sample_step_mm > 0.0)) throw Error("synthetic ink: sample_step_mm must be > 0");
  if (!(reference_pressure_mm >= 0.0)) {
    throw Error("synthetic ink: reference_pressure_mm must be >= 0");
  }
  if (!(reference_inclination_deg >= 0.0 && reference_inclination_deg < 90.0)) {
    throw Error("synthetic ink: reference_inclination_deg must be in [0, 90)");
  }
}

std::vector<InkTrace> SynthesizePlanInk(const Plan& plan, int sheet,
                                        const SyntheticInkOptions& options) {
  options.Check();
  if (sheet < 0 || sheet >= static_cast<int>(plan.sheets.size())) {
    throw Error("synthetic ink: the plan has no sheet " + std::to_string(sheet) + " (it has " +
                std::to_string(plan.sheets.size()) + ")");
  }
  const LayoutOptions layout = LayoutOptions::FromNamedValues(plan.layout);
  const double dwell_s = options.dwell_s >= 0.0 ? options.dwell_s : layout.dwell_s;
  std::vector<InkTrace> traces;
  for (const PlannedStroke& stroke : plan.strokes) {
    if (stroke.sheet != sheet) continue;
    const double cx = std::cos(stroke.direction_deg * kRad);
    const double cy = std::sin(stroke.direction_deg * kRad);
    const int n = std::max(1, static_cast<int>(std::ceil(stroke.length_mm / options.sample_step_mm)));
    InkTrace body{stroke.stroke, {}};
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      const double back = (1.0 - t) * stroke.length_mm;
      ContactSample s;
      s.x_mm = stroke.x_mm - back * cx;
      s.y_mm = stroke.y_mm - back * cy;
      s.pressure_mm = stroke.pressure_mm * std::min(1.0, t / options.pressure_ramp_fraction);
      s.inclination_deg = stroke.inclination_deg;
      s.heading_deg = stroke.direction_deg;
      s.dwell_s = i == n ? dwell_s : 0.0;
      body.samples.push_back(s);
    }
    traces.push_back(std::move(body));
    if (!options.reference_lines) continue;
    // To the right of travel, from its near end outwards.
    const double rx = cy, ry = -cx;
    InkTrace reference{stroke.stroke, {}};
    for (double offset : {layout.reference_offset_mm,
                          layout.reference_offset_mm + layout.reference_length_mm}) {
      ContactSample s;
      s.x_mm = stroke.x_mm + offset * rx;
      s.y_mm = stroke.y_mm + offset * ry;
      s.pressure_mm = options.reference_pressure_mm;
      s.inclination_deg = options.reference_inclination_deg;
      s.heading_deg = stroke.direction_deg - 90.0;
      reference.samples.push_back(s);
    }
    traces.push_back(std::move(reference));
  }
  return traces;
}

}  // namespace brushlab
