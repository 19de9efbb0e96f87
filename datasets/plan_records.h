#pragma once

// The rows of a plan file's tables (schema brushlab.plan, docs/schema.md):
// the file format, here beside the session's and the model's so that the
// schema, `dataset validate` and `dataset info` know plan files. The planner
// (planner/plan_file.h) converts its own types to and from these.

#include <string>

#include "datasets/record_table.h"

namespace brushlab {

// One character's em box, sheet frame.
struct PlanCharacterRecord {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double size_mm = 0.0;
};

// One check of the plan: the swept footprints (simulated) or the virtual
// robot's ink against the target.
struct PlanFiguresRecord {
  std::string kind;
  std::string brush;
  std::string method;
  double coverage = 0.0;
  double outlying = 0.0;
  double iou = 0.0;
  double target_area_mm2 = 0.0;
};

// The columns of /characters and /figures.
const RecordTable<PlanCharacterRecord>& PlanCharacterTable();
const RecordTable<PlanFiguresRecord>& PlanFiguresTable();

}  // namespace brushlab
