#pragma once

// A model's sideways offset: where the footprint stands across the stroke
// from the tool point. The footprint frame's origin is the tool point
// (docs/design.md), so a model fitted from registered footprints carries a
// brush's offset in the vertices' u, and the planner compensates it with no
// further code. Its figure is the u of the footprint's centre, the midpoint
// of vertices 3 and 7 (the paper's centre of its width line), evaluated
// over a grid of (d, θ).

#include <string>
#include <vector>

#include "modeling/footprint_model.h"

namespace brushlab {

struct SidewaysOffsetSummary {
  // Points of the grid evaluated.
  int points = 0;
  // Smallest, largest and mean offset over the grid, mm (+ = to the right
  // of travel), and where the extremes are.
  double min_mm = 0.0;
  double max_mm = 0.0;
  double mean_mm = 0.0;
  double min_pressure_mm = 0.0, min_inclination_deg = 0.0;
  double max_pressure_mm = 0.0, max_inclination_deg = 0.0;

  // "sideways offset (u of the centre of vertices 3 and 7) 0.021 mm at d 1,
  // θ 5 to 0.488 mm at d 15, θ 50, mean 0.25 mm over 25 points"
  std::string BriefReport() const;
};

// The offset at (d, θ): (u3 + u7) / 2 of the model's prediction, mm.
double ModelSidewaysOffsetMm(const FootprintModel& model, double pressure_mm, double inclination_deg);

// Over every (pressure, inclination) of the two lists. Throws
// brushlab::Error for an empty list.
SidewaysOffsetSummary ModelSidewaysOffset(const FootprintModel& model, const std::vector<double>& pressures_mm,
                                          const std::vector<double>& inclinations_deg);

// Over `steps` x `steps` points spanning the model's training range.
SidewaysOffsetSummary ModelSidewaysOffsetOverRange(const FootprintModel& model, int steps = 5);

}  // namespace brushlab
