#pragma once

// The page a person reads about a plan (`brushlab report plan`): the
// target, the simulated and the robot-written character overlaid (covered
// grey, outlying red, missed blue), the figures of the width-only, the
// paper's and the default method side by side (the paper's Fig. 10), and
// per stroke plots of d and θ along the stroke. Formats what the plan file
// holds; recomputes nothing.

#include <string>
#include <vector>

#include "planner/plan_file.h"

namespace brushlab {

// Writes DIR/index.html, DIR/<image>.png and DIR/summary.csv; returns the
// files written. Throws brushlab::Error naming the folder or file.
std::vector<std::string> WritePlanReport(const PlanFileData& plan, const std::string& plan_path,
                                         const std::string& dir);

// What `brushlab report plan` prints beside the page, each line ended by
// "\n": the figures the plan file holds, one line each, and its samples
// outside the model's training range.
std::string FormatPlanFigures(const PlanFileData& plan);

}  // namespace brushlab
