// `brushlab demo`, the whole job on the virtual robot, run as a user runs it
// and checked against the robot's truth, not against its own figures: the
// calibrated footprints against the true vertices the robot wrote in
// truth.csv, the fitted model's predictions against the true brush
// (acquisition/virtual/virtual_brush.h) over the grid, and the plan of 永 written by
// the virtual robot against its target. Smaller photos than the default
// keep it to about a minute.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/model_file.h"
#include "datasets/session.h"
#include "modeling/model_io.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

// truth.csv of the virtual robot: per stroke that dwelt, its 8 true
// vertices (u1, v1, ..., u8, v8) in the footprint frame, mm.
std::map<int, std::vector<double>> ReadTruth(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream header(line);
    for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  }
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  std::map<int, std::vector<double>> truth;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    if (fields.size() != names.size() || fields[column("dwelt")] != "1") continue;
    std::vector<double> vertices;
    for (int k = 1; k <= 8; ++k) {
      vertices.push_back(std::stod(fields[column("u" + std::to_string(k) + "_mm")]));
      vertices.push_back(std::stod(fields[column("v" + std::to_string(k) + "_mm")]));
    }
    truth[std::stoi(fields[column("stroke")])] = vertices;
  }
  return truth;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

// The figure `name` on the output line starting with `line_start`.
double Figure(const std::string& output, const std::string& line_start, const std::string& name) {
  const std::size_t at = output.find(line_start);
  if (at == std::string::npos) return -1;
  const std::string line = output.substr(at, output.find('\n', at) - at);
  std::smatch m;
  if (!std::regex_search(line, m, std::regex(name + " ([0-9.]+)"))) return -1;
  return std::stod(m[1].str());
}

TEST(Demo, TheWholeJobMatchesTheVirtualRobotsTruth) {
  test::TempDir dir;
  const std::string out = dir.File("demo");
  std::string output;
  const int status = test::RunCommand(
      std::string(BRUSHLAB_EXE) + " demo --out '" + out + "' --width-px 3200 --height-px 2400", &output);
  ASSERT_EQ(status, 0) << output;

  // The calibrated footprints against the true vertices.
  // The robot dwelt on every row of the plan: the grid's strokes and the
  // registration marks; the footprints measured are the grid's.
  const std::map<int, std::vector<double>> truth = ReadTruth(out + "/photos/truth.csv");
  const h5::File session = OpenSessionFile(out + "/demo-session.h5");
  const FinalFootprints final_footprints = *ReadFinalFootprints(session);
  const Plan plan = ReadPlan(session);
  ASSERT_EQ(truth.size(), plan.strokes.size());
  ASSERT_TRUE(PlanHasRegistrationMarks(plan));
  EXPECT_NE(output.find("registered from"), std::string::npos) << output;
  std::vector<double> errors;
  int measured = 0;
  for (const auto& [stroke, vertices] : truth) {
    const std::size_t s = static_cast<std::size_t>(stroke);
    if (plan.strokes[s].role != StrokeRole::kGrid) continue;
    if (final_footprints.source[s] != FootprintSource::kAuto) continue;
    ++measured;
    for (int k = 0; k < 8; ++k) {
      errors.push_back(std::hypot(final_footprints.vertices_mm[s * 16 + 2 * k] - vertices[2 * k],
                                  final_footprints.vertices_mm[s * 16 + 2 * k + 1] - vertices[2 * k + 1]));
    }
  }
  EXPECT_GE(measured, 140) << output;
  // The demo's photos are coarse (3200 x 2400 px, about 0.13 mm per px): a
  // registered sheet's origins carry its transform's uncertainty (about
  // 0.02 mm), where the fresh, centred brush on an exactly placed sheet gave
  // a median of about 0.07 mm from the body's centre line.
  EXPECT_LT(Median(errors), 0.09) << output;

  // The model's predictions against the true brush over the grid.
  const FootprintModel model = ModelFromFileData(ReadModelFile(out + "/demo-model.h5"));
  std::vector<double> pressure, inclination;
  for (const PlannedStroke& p : plan.strokes) {
    if (p.role != StrokeRole::kGrid) continue;
    pressure.push_back(p.pressure_mm);
    inclination.push_back(p.inclination_deg);
  }
  const ModelPrediction prediction = model.Evaluate(pressure, inclination);
  const BrushProfile brush = LoadBrushProfile("fresh");
  double squares = 0.0;
  for (std::size_t s = 0; s < pressure.size(); ++s) {
    const FootprintVertices true_vertices = TrueVertices(brush, pressure[s], inclination[s]);
    for (int k = 0; k < 8; ++k) {
      const Point2& t = true_vertices[static_cast<std::size_t>(k)];
      squares += std::pow(prediction.coordinates_mm(static_cast<Eigen::Index>(s), 2 * k) - t.u, 2) +
                 std::pow(prediction.coordinates_mm(static_cast<Eigen::Index>(s), 2 * k + 1) - t.v, 2);
    }
  }
  const double rms_mm = std::sqrt(squares / (8.0 * static_cast<double>(pressure.size())));
  EXPECT_LT(rms_mm, 0.25) << output;
  std::cout << "model against the true brush over the grid: RMS vertex error " << rms_mm << " mm\n";

  // The plan of 永, written by the virtual robot, against its target.
  EXPECT_TRUE(fs::exists(out + "/yong-plan.h5"));
  const double iou = Figure(output, "      written by the virtual robot", "IoU");
  EXPECT_GT(iou, 0.7) << output;
}

}  // namespace
}  // namespace brushlab
