#pragma once

// Synthetic footprint data from a known polynomial model, shared by tests
// and benchmarks (COLMAP scene/synthetic.h style): known model -> footprints
// at a grid of (d, θ) -> Gaussian noise of known sigma. Deterministic for a
// given seed. The virtual brush's non-polynomial truth is in
// tests/synthetic_brush.h (it needs acquisition/).

#include <cstdint>
#include <vector>

#include "modeling/footprint_model.h"

namespace brushlab {

struct SyntheticGridOptions {
  // The grid, as a session plans it: every inclination × every pressure.
  std::vector<double> inclinations_deg = {5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  std::vector<double> pressures_mm = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  // Sessions: the grid is repeated once per session (session index 0, 1, ...).
  int sessions = 1;

  void Check() const;
};

// The (d, θ) of the grid, session by session, inclination-major like a
// session's plan; session and stroke filled, coordinates zero.
FootprintData SynthesizeGrid(const SyntheticGridOptions& options);

struct SyntheticModelOptions {
  int order_d = 3;
  int order_theta = 3;
  // Training range the model's variables are scaled over.
  VariableRange pressure_mm = {1.0, 15.0};
  VariableRange inclination_deg = {5.0, 50.0};
  std::uint64_t seed = 1;

  void Check() const;
};

// A plausible random model: a droplet-shaped mean footprint that grows with
// d and θ, plus random higher-order terms.
FootprintModel SynthesizeModel(const SyntheticModelOptions& options);

// Sets data.coordinates_mm to the model's prediction at data's (d, θ).
void SynthesizeFootprints(const FootprintModel& model, FootprintData* data);

// Adds independent N(0, sigma_mm^2) noise to every coordinate.
void SynthesizeNoise(double sigma_mm, std::uint64_t seed, FootprintData* data);

}  // namespace brushlab
