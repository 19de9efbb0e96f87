#pragma once

// A planned glyph for the planner's tests of what follows a plan (its
// assessment from a photo, the assessment's record, the refinement): a
// model fitted on the virtual robot's true fresh brush, a plan file of one
// glyph as `brushlab plan` writes it, and photo conditions small enough to
// keep the tests quick.

#include <string>
#include <vector>

#include "modeling/footprint_model.h"
#include "planner/assessment_evaluation.h"
#include "planner/plan_file.h"
#include "tests/synthetic_brush.h"

namespace brushlab::test {

// A plan of one glyph (国: a box with its hole, strokes crossing inside),
// centred on the default layout's sheet, written to `path` (replacing it)
// and read back.
PlanFileData PlanGlyphFile(const std::string& path, const std::string& glyph_text = "国");

// `robot sim`'s "all three" and lens conditions at 3000 x 2000 px (the
// sheet still seen at about 6 px/mm).
std::vector<PhotoCondition> SmallPhotoConditions();

}  // namespace brushlab::test
