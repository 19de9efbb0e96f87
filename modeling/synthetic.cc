#include "modeling/synthetic.h"

#include <random>

#include "datasets/error.h"

namespace brushlab {

void SyntheticGridOptions::Check() const {
  if (inclinations_deg.empty() || pressures_mm.empty()) throw Error("empty synthetic grid");
  if (sessions < 1) throw Error("synthetic grid: sessions must be >= 1");
}

FootprintData SynthesizeGrid(const SyntheticGridOptions& options) {
  options.Check();
  FootprintData data;
  for (int s = 0; s < options.sessions; ++s) {
    int stroke = 0;
    for (double theta : options.inclinations_deg) {
      for (double d : options.pressures_mm) {
        data.pressure_mm.push_back(d);
        data.inclination_deg.push_back(theta);
        data.session.push_back(s);
        data.stroke.push_back(stroke++);
      }
    }
  }
  data.coordinates_mm.setZero(static_cast<Eigen::Index>(data.size()), 16);
  return data;
}

void SyntheticModelOptions::Check() const {
  if (order_d < 0 || order_theta < 0) throw Error("synthetic model: orders must be >= 0");
}

FootprintModel SynthesizeModel(const SyntheticModelOptions& options) {
  options.Check();
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int nt = options.order_theta + 1;
  const int p = (options.order_d + 1) * nt;
  // Mean droplet (u, v) of vertices 1..8, mm: tip trailing at -v.
  const double base_u[8] = {0.0, -0.8, -1.2, -1.0, 0.0, 1.0, 1.2, 0.8};
  const double base_v[8] = {-3.0, -1.8, -0.8, 0.2, 1.0, 0.2, -0.8, -1.8};
  std::vector<double> a(static_cast<std::size_t>(16 * p), 0.0);
  for (int r = 0; r < 16; ++r) {
    const double base = (r % 2 == 0) ? base_u[r / 2] : base_v[r / 2];
    for (int i = 0; i <= options.order_d; ++i) {
      for (int j = 0; j < nt; ++j) {
        const double decay = 1.0 / (1.0 + i + j);
        double value = 0.5 * decay * normal(rng);
        if (i == 0 && j == 0) value += 2.0 * base;
        if ((i == 1 && j == 0) || (i == 0 && j == 1)) value += base;
        a[static_cast<std::size_t>(r * p + i * nt + j)] = value;
      }
    }
  }
  return FootprintModel(options.order_d, options.order_theta, options.pressure_mm,
                        options.inclination_deg, a);
}

void SynthesizeFootprints(const FootprintModel& model, FootprintData* data) {
  THROW_CHECK(data != nullptr);
  EvaluateOptions options;
  options.derivatives = false;
  data->coordinates_mm =
      model.Evaluate(data->pressure_mm, data->inclination_deg, options).coordinates_mm;
}

void SynthesizeNoise(double sigma_mm, std::uint64_t seed, FootprintData* data) {
  THROW_CHECK(data != nullptr);
  if (!(sigma_mm >= 0.0)) throw Error("synthetic noise: sigma must be >= 0");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sigma_mm);
  for (Eigen::Index k = 0; k < data->coordinates_mm.rows(); ++k) {
    for (int c = 0; c < 16; ++c) data->coordinates_mm(k, c) += normal(rng);
  }
}

}  // namespace brushlab
