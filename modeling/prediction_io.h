#pragma once

// `brushlab model predict`'s input and output: (d, θ) points from a CSV
// file, and the predicted vertices as a table a person reads or as CSV.

#include <string>
#include <vector>

#include "modeling/footprint_model.h"

namespace brushlab {

struct PredictionPoints {
  std::vector<double> pressure_mm;
  std::vector<double> inclination_deg;
};

// A CSV file with a header naming the columns pressure_mm and
// inclination_deg (others ignored). Throws brushlab::Error naming the file
// and the line (a missing column, too few fields, a value that is not a
// finite number).
PredictionPoints ReadPredictionPointsCsv(const std::string& path);

// Per point: d, θ, whether it was extrapolated, and the 8 vertices (u, v)
// in mm, with their standard errors when `prediction` has them; lines
// ended by "\n".
std::string FormatPredictions(const PredictionPoints& points, const ModelPrediction& prediction,
                              bool standard_errors);

// Writes pressure_mm, inclination_deg, u1_mm, v1_mm, ..., u8_mm, v8_mm per
// point, atomically (never a half-written file). Throws brushlab::Error
// naming the file.
void WritePredictionsCsv(const std::string& path, const PredictionPoints& points,
                         const ModelPrediction& prediction);

}  // namespace brushlab
