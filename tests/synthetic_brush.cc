#include "tests/synthetic_brush.h"

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"

namespace brushlab::test {

Plan DefaultPlan() { return MakeGridPlan(GridOptions(), LayoutOptions()); }

FootprintData PlanPoints(const Plan& plan) {
  FootprintData data;
  for (const PlannedStroke& s : plan.strokes) {
    data.pressure_mm.push_back(s.pressure_mm);
    data.inclination_deg.push_back(s.inclination_deg);
    data.session.push_back(0);
    data.stroke.push_back(s.stroke);
  }
  data.coordinates_mm.setZero(static_cast<Eigen::Index>(data.size()), 16);
  return data;
}

void SynthesizeVirtualBrush(const std::string& brush, FootprintData* data) {
  const BrushProfile profile = ShippedBrushProfile(brush);
  for (std::size_t k = 0; k < data->size(); ++k) {
    const FootprintVertices v =
        TrueVertices(profile, data->pressure_mm[k], data->inclination_deg[k]);
    for (int i = 0; i < 8; ++i) {
      data->coordinates_mm(static_cast<Eigen::Index>(k), 2 * i) = v[static_cast<std::size_t>(i)].u;
      data->coordinates_mm(static_cast<Eigen::Index>(k), 2 * i + 1) =
          v[static_cast<std::size_t>(i)].v;
    }
  }
}

std::string WriteSyntheticSession(const std::string& path, const Plan& plan,
                                  const FootprintData& data, std::vector<FootprintSource> sources,
                                  const std::string& brush) {
  THROW_CHECK(data.size() == plan.strokes.size());
  if (sources.empty()) sources.assign(data.size(), FootprintSource::kAuto);
  SessionMetadata metadata;
  metadata.brush = brush;
  metadata.operator_name = "test";
  metadata = CreateSessionFile(path, metadata, plan);
  FinalFootprints final;
  final.source = sources;
  final.vertices_mm.assign(data.coordinates_mm.data(),
                           data.coordinates_mm.data() + data.coordinates_mm.size());
  SessionWriter writer(path);
  writer.Commit([&](h5::File& file) { WriteFinalFootprints(file, final); });
  return metadata.session_id;
}

const FootprintModel& FreshBrushModel() {
  static const FootprintModel model = [] {
    FootprintData data = PlanPoints(DefaultPlan());
    SynthesizeVirtualBrush("fresh", &data);
    return FitFootprintModel(data, FitOptions());
  }();
  return model;
}

}  // namespace brushlab::test
