#include "modeling/prediction_io.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/model_file.h"

namespace brushlab {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    while (!field.empty() && field.front() == ' ') field.erase(field.begin());
    fields.push_back(field);
  }
  return fields;
}

}  // namespace

PredictionPoints ReadPredictionPointsCsv(const std::string& path) {
  PredictionPoints points;
  std::vector<double>* d = &points.pressure_mm;
  std::vector<double>* t = &points.inclination_deg;
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty; expected a header line");
  const std::vector<std::string> header = SplitCsv(line);
  int col_d = -1, col_t = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "pressure_mm") col_d = static_cast<int>(i);
    if (header[i] == "inclination_deg") col_t = static_cast<int>(i);
  }
  if (col_d < 0 || col_t < 0) {
    throw Error(path + ": line 1: needs columns pressure_mm and inclination_deg");
  }
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> fields = SplitCsv(line);
    auto value = [&](int col) {
      if (static_cast<std::size_t>(col) >= fields.size()) {
        throw Error(path + ": line " + std::to_string(number) + ": too few columns");
      }
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(fields[static_cast<std::size_t>(col)], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != fields[static_cast<std::size_t>(col)].size() || !std::isfinite(v)) {
        throw Error(path + ": line " + std::to_string(number) + ": '" +
                    fields[static_cast<std::size_t>(col)] + "' is not a finite number");
      }
      return v;
    };
    d->push_back(value(col_d));
    t->push_back(value(col_t));
  }
  return points;
}

std::string FormatPredictions(const PredictionPoints& points, const ModelPrediction& p,
                              bool standard_errors) {
  const std::vector<double>& d = points.pressure_mm;
  const std::vector<double>& t = points.inclination_deg;
  std::ostringstream out;
  out << std::fixed << std::setprecision(4);
  for (std::size_t k = 0; k < d.size(); ++k) {
    out << "d = " << d[k] << " mm, theta = " << t[k] << " deg"
        << (p.out_of_range[k] ? "  (outside the training range: extrapolated)" : "") << "\n";
    out << "  vertex    u_mm      v_mm" << (standard_errors ? "   se_u_mm  se_v_mm" : "") << "\n";
    for (int v = 0; v < 8; ++v) {
      const Eigen::Index row = static_cast<Eigen::Index>(k);
      out << "  " << v + 1 << "  " << std::setw(9) << p.coordinates_mm(row, 2 * v) << " "
          << std::setw(9) << p.coordinates_mm(row, 2 * v + 1);
      if (standard_errors) {
        out << "  " << std::setw(8) << p.standard_error_mm(row, 2 * v) << " " << std::setw(8)
            << p.standard_error_mm(row, 2 * v + 1);
      }
      out << "\n";
    }
  }
  return out.str();
}

void WritePredictionsCsv(const std::string& path, const PredictionPoints& points,
                         const ModelPrediction& p) {
  std::ostringstream out;
  out << "pressure_mm,inclination_deg";
  for (const std::string& name : ModelCoordinateNames()) out << "," << name;
  out << "\n" << std::setprecision(10);
  for (std::size_t k = 0; k < points.pressure_mm.size(); ++k) {
    out << points.pressure_mm[k] << "," << points.inclination_deg[k];
    for (int c = 0; c < 16; ++c) out << "," << p.coordinates_mm(static_cast<Eigen::Index>(k), c);
    out << "\n";
  }
  WriteTextFileAtomically(path, out.str());
}

}  // namespace brushlab
