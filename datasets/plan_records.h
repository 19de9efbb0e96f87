#pragma once

// The rows of a plan file's tables (schema brushlab.plan, docs/schema.md):
// the file format, here beside the session's and the model's so that the
// schema, `dataset validate` and `dataset info` know plan files. The planner
// (planner/plan_file.h) converts its own types to and from these.

#include <array>
#include <cstdint>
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

// The parts of a stroke the assessment tells apart, in the order of the
// planner's AssessedPart (planner/assessment.h), as its tables name them.
inline constexpr std::array<const char*, 6> kAssessedPartNames = {"start", "body", "end",
                                                                  "turn",  "hook", "crossing"};

// One region of the assessment from the photo: the sheet, a character or a
// planned stroke (/assessment/regions).
struct AssessmentRegionRecord {
  // `sheet`, `character` or `stroke`.
  std::string scope;
  // Row of /characters or /strokes; -1 for the sheet.
  std::int32_t index = -1;
  double target_mm2 = 0.0;
  double ink_mm2 = 0.0;
  double covered_mm2 = 0.0;
  double missed_mm2 = 0.0;
  double outlying_mm2 = 0.0;
  double coverage = 0.0;
  double outlying = 0.0;
  double iou = 0.0;
  // By part, in kAssessedPartNames' order, mm^2.
  std::array<double, kAssessedPartNames.size()> missed_by_part_mm2{};
  std::array<double, kAssessedPartNames.size()> outlying_by_part_mm2{};
};

// One planned sample of the assessment (/assessment/samples).
struct AssessmentSampleRecord {
  std::int32_t stroke = 0;
  std::int32_t sample = 0;
  // One of kAssessedPartNames.
  std::string part;
  double missed_left_mm2 = 0.0;
  double missed_right_mm2 = 0.0;
  double outlying_left_mm2 = 0.0;
  double outlying_right_mm2 = 0.0;
  // A stroke's first and last samples: the area beyond the stroke's end
  // (behind the first, ahead of the last; not in left or right).
  double missed_beyond_mm2 = 0.0;
  double outlying_beyond_mm2 = 0.0;
};

// The columns of /characters, /figures, /assessment/regions and
// /assessment/samples.
const RecordTable<PlanCharacterRecord>& PlanCharacterTable();
const RecordTable<PlanFiguresRecord>& PlanFiguresTable();
const RecordTable<AssessmentRegionRecord>& AssessmentRegionTable();
const RecordTable<AssessmentSampleRecord>& AssessmentSampleTable();

}  // namespace brushlab
