#pragma once

// Requests to review footprints, kept in the session beside the footprints
// (/footprints/review_requests): a model fit that found a footprint whose
// residual stayed large (a robust fit's outlier) asks for it to be looked at
// again. An append-only log: a request never changes or removes a
// footprint (/footprints/auto and /footprints/final are untouched); the
// operator decides (corrects, rejects or keeps it).

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/h5.h"
#include "datasets/record_table.h"

namespace brushlab {

struct ReviewRequest {
  // Stroke (row of /plan/strokes).
  std::int32_t stroke = 0;
  // Why: "model_outlier".
  std::string reason;
  // Who asks: for a model outlier, the model's model_id.
  std::string requested_by;
  // RMS residual of the footprint over its 16 coordinates, mm, and the same
  // in robust sigmas (NaN when not applicable).
  double rms_residual_mm = 0.0;
  double standardized = 0.0;
  // ISO 8601 UTC.
  std::string time_utc;
};

// The columns of /footprints/review_requests.
const RecordTable<ReviewRequest>& ReviewRequestTable();

// The log, in the order made; empty when the session has none.
std::vector<ReviewRequest> ReadReviewRequests(const h5::Group& root);

// Appends the requests not already logged (same stroke, reason and
// requested_by), stamping time_utc where empty. Returns how many were new.
// Throws brushlab::Error for a stroke outside the plan.
int AppendReviewRequests(const h5::Group& root, const std::vector<ReviewRequest>& requests);

}  // namespace brushlab
