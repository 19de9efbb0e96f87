#pragma once

// What `brushlab model show` and `brushlab fit` print about a model file:
// formats what the file holds, recomputes nothing.

#include <string>

#include "datasets/model_file.h"

namespace brushlab {

// The model file at `path` described in lines, each ended by "\n": id,
// provenance, brush, orders, training range, fit figures, RMS residual and
// sigma per coordinate, the training sessions, the cross-validation curve
// and the outliers.
std::string FormatModelFile(const std::string& path, const ModelFileData& model);

// One line per outlier of a robust fit ("  outlier: session S stroke K: RMS
// R mm (Z sigma)"), each ended by "\n"; empty without outliers.
std::string FormatOutliers(const ModelFileData& model);

}  // namespace brushlab
