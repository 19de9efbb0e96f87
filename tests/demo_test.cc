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
#include "calibration/registration_storage.h"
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

// One column of truth.csv per stroke that dwelt.
std::map<int, double> ReadTruthColumn(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream header(line);
    for (std::string n; std::getline(header, n, ',');) names.push_back(n);
  }
  const auto column = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  std::map<int, double> out;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    if (fields.size() != names.size() || fields[column("dwelt")] != "1") continue;
    out[std::stoi(fields[column("stroke")])] = std::stod(fields[column(name)]);
  }
  return out;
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
  // The robot leaves each stroke off across by its own placement error
  // (truth.csv error_across_mm) and the fresh brush prints on its axis
  // (offset_u_mm): each sheet's marks must show that scatter, and the
  // strokes' own centre lines, which follow where the robot drew, are then
  // the better origin across (status placed), the transform placing them.
  {
    const std::string truth_csv = out + "/photos/truth.csv";
    const std::map<int, double> across = ReadTruthColumn(truth_csv, "error_across_mm");
    const std::map<int, double> offset = ReadTruthColumn(truth_csv, "offset_u_mm");
    for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
      double squares = 0.0, largest_offset = 0.0;
      int marks = 0;
      for (const PlannedStroke& p : plan.strokes) {
        if (p.role != StrokeRole::kRegistration || p.sheet != static_cast<int>(k)) continue;
        squares += std::pow(across.at(p.stroke), 2);
        largest_offset = std::max(largest_offset, std::abs(offset.at(p.stroke)));
        ++marks;
      }
      const double true_scatter = std::sqrt(squares / marks);
      ASSERT_GT(true_scatter, 0.03) << "the demo's robot scatters (brush profile placement.sigma_across_mm)";
      ASSERT_LT(largest_offset, 0.01) << "the demo's fresh brush prints on its axis";
      const auto stored = ReadSheetRegistration(session.OpenGroup("/calibration/sheets/" + std::to_string(k)));
      ASSERT_TRUE(stored) << "sheet " << k;
      EXPECT_EQ(stored->status, RegistrationStatus::kPlaced) << "sheet " << k << ": " << stored->BriefReport();
      EXPECT_GT(stored->robot_scatter_mm, 0.4 * true_scatter) << "sheet " << k << ": true " << true_scatter;
      EXPECT_LT(stored->robot_scatter_mm, 1.8 * true_scatter) << "sheet " << k << ": true " << true_scatter;
    }
  }
  EXPECT_NE(output.find("placed from"), std::string::npos) << output;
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
  // The demo's photos are coarse (3200 x 2400 px, about 0.13 mm per px):
  // the body's centre line on them gives a median of about 0.065 mm.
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
