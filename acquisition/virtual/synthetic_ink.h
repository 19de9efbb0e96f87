#pragma once

// Ink traces synthesised straight from a plan, without a robot program: what
// an ideal robot draws for each stroke of one sheet (touch down at the
// stroke's start, press down along it to the target insertion, continue at
// full pressure to the dwell position, dwell) and its reference line (a
// light touch beside the dwell position, drawn perpendicular to the stroke).
// For tests and benchmarks of the renderer and of calibration; the virtual
// controller produces the same kind of traces from G-code.

#include <vector>

#include "acquisition/virtual/sheet_renderer.h"
#include "datasets/session.h"

namespace brushlab {

struct SyntheticInkOptions {
  // Part of the stroke, from its start, over which the insertion ramps from
  // 0 to the target, in (0, 1].
  double pressure_ramp_fraction = 1.0 / 3.0;
  // Distance between samples along a stroke, mm.
  double sample_step_mm = 0.5;
  // Reference line: insertion and inclination of the brush drawing it; its
  // length and offset come from the plan's layout.
  double reference_pressure_mm = 1.0;
  double reference_inclination_deg = 0.0;
  bool reference_lines = true;
  // Dwell at the end of each stroke, s; < 0 = the plan's layout dwell_s.
  double dwell_s = -1.0;

  void Check() const;
};

// The traces of every stroke planned on `sheet`, in plan order (stroke body,
// then its reference line). Throws brushlab::Error for a sheet the plan does
// not have.
std::vector<InkTrace> SynthesizePlanInk(const Plan& plan, int sheet,
                                        const SyntheticInkOptions& options = {});

}  // namespace brushlab
