#pragma once

// Writing a plan's characters on the robot (`brushlab write PLAN.h5`): the
// plan's program (/program, made by `brushlab plan`) streamed by the
// acquisition link (acquisition/acquisition_run.h: character counting,
// strokes recorded started before their first byte and completed at the
// `ok` of their closing G4, the brush lifted at a stop), with the record of
// every run kept in the plan file itself at /writing, in the layout of a
// session's /acquisition (docs/schema.md), by the same crash-safe
// write. `--resume` after a lost connection or a stop homes, sends the
// preamble again and goes on with the first stroke not yet begun; a stroke
// that was under way is left interrupted (possibly half written), never
// written again.

#include <string>

#include "acquisition/acquisition_run.h"

namespace brushlab {

// Where the plan's sheet goes, for the operator: "sheet 420 x 297 mm,
// lower-left corner at x 40, y 50 mm of the machine"; empty when the plan
// file does not say.
std::string PlanSheetPlacement(const std::string& plan_path);

// Streams the plan at `plan_path` to options.robot. Throws brushlab::Error
// naming the file for a plan without a program, and as RunProgram does
// when the run cannot finish (everything done so far recorded in the plan
// file).
RunSummary WritePlan(const std::string& plan_path, const RunOptions& options);

}  // namespace brushlab
