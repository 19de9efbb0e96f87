#pragma once

// The refinement's options on the command line, shared by `plan refine` and
// `assess loop` (planner/plan_refinement.h).

#include <CLI/CLI.hpp>

#include "planner/plan_refinement.h"

namespace brushlab::cli {

// Registers every field of `o` on `app` with its default shown.
void AddRefinementOptions(CLI::App* app, PlanRefinementOptions& o);

}  // namespace brushlab::cli
