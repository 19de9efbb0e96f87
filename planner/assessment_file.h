#pragma once

// The assessment of a written sheet (planner/assessment.h) kept in the plan
// file itself, at /assessment (docs/schema.md), by a new version of the
// whole file (datasets/file_transaction.h): a crash leaves the previous
// version, and nothing else in the file changes. A later assessment
// replaces it; `brushlab plan --force` (a new plan) drops it.

#include <optional>
#include <string>

#include "planner/assessment.h"

namespace brushlab {

inline constexpr const char* kAssessmentGroup = "/assessment";

// Writes `assessment` into the plan file at `plan_path`. Throws
// brushlab::Error naming the file when it is not a plan, another process
// writes it, or the assessment is of another plan (its plan_id differs).
void WriteAssessment(const std::string& plan_path, const Assessment& assessment);

// The stored assessment: everything but the target mask (the plan's
// outlines give it again: RasteriseTarget on `frame`) and the per-part
// areas of the characters. Empty when the plan has none. Throws
// brushlab::Error naming the file and the HDF5 path of a broken record.
std::optional<Assessment> ReadAssessment(const std::string& plan_path);

}  // namespace brushlab
