#pragma once

// Test data that crosses modules: the virtual robot's true brush
// (acquisition/virtual/virtual_brush.h, not a polynomial) sampled over a grid, and
// session files holding synthetic final footprints, so that `brushlab fit`
// can be run as a user runs it. Shared by tests/ and bench/.

#include <string>
#include <vector>

#include "datasets/session.h"
#include "modeling/footprint_model.h"

namespace brushlab::test {

// The default grid plan (acquisition/grid_plan.h), 150 strokes.
Plan DefaultPlan();

// The plan's (d, θ) per stroke, coordinates zero, one session.
FootprintData PlanPoints(const Plan& plan);

// The true vertices of a shipped brush ("fresh", "worn") at data's (d, θ).
void SynthesizeVirtualBrush(const std::string& brush, FootprintData* data);

// A model fitted on the fresh brush's truth over the default grid (no
// noise; the truth is no polynomial, so the model errs a little). Fitted
// once per test program.
const FootprintModel& FreshBrushModel();

// A new session file for `plan` whose final footprints are
// data.coordinates_mm (one row per planned stroke) with `sources` (all
// `auto` when empty). Returns the session id.
std::string WriteSyntheticSession(const std::string& path, const Plan& plan,
                                  const FootprintData& data,
                                  std::vector<FootprintSource> sources = {},
                                  const std::string& brush = "fresh");

}  // namespace brushlab::test
