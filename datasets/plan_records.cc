#include "datasets/plan_records.h"

#include <cstddef>
#include <vector>

namespace brushlab {

const RecordTable<PlanCharacterRecord>& PlanCharacterTable() {
  using C = PlanCharacterRecord;
  static const RecordTable<C> table({
      MakeColumn("x_mm", &C::x_mm, "mm", "Centre of the character's em box, sheet frame."),
      MakeColumn("y_mm", &C::y_mm, "mm", "Centre of the character's em box, sheet frame."),
      MakeColumn("size_mm", &C::size_mm, "mm", "Side of the em box."),
  });
  return table;
}

const RecordTable<PlanFiguresRecord>& PlanFiguresTable() {
  using F = PlanFiguresRecord;
  static const RecordTable<F> table({
      MakeColumn("kind", &F::kind, "",
                 "`simulated` (the model's footprints swept) or `robot` (written by the virtual "
                 "robot)."),
      MakeColumn("brush", &F::brush, "", "The virtual robot's brush."),
      MakeColumn("method", &F::method, "",
                 "The plan's own method, or `width` / `paper` planned beside it for comparison. "
                 "Absent in files written before it was stored.",
                 false),
      MakeColumn("coverage", &F::coverage, "1", "Covered / target area."),
      MakeColumn("outlying", &F::outlying, "1", "Ink outside the target / target area."),
      MakeColumn("iou", &F::iou, "1", "Covered / (target ∪ ink) area."),
      MakeColumn("target_area_mm2", &F::target_area_mm2, "mm^2",
                 "Target area, rastered at the plan's `px_per_mm` option."),
  });
  return table;
}

const RecordTable<AssessmentRegionRecord>& AssessmentRegionTable() {
  using R = AssessmentRegionRecord;
  static const RecordTable<R> table([] {
    std::vector<RecordColumn<R>> columns = {
        MakeColumn("scope", &R::scope, "", "`sheet`, `character` or `stroke`."),
        MakeColumn("index", &R::index, "1", "Row of `/characters` or `/strokes`; -1 for the sheet."),
        MakeColumn("target_mm2", &R::target_mm2, "mm^2", "Target area."),
        MakeColumn("ink_mm2", &R::ink_mm2, "mm^2", "Ink area."),
        MakeColumn("covered_mm2", &R::covered_mm2, "mm^2", "Target covered by ink."),
        MakeColumn("missed_mm2", &R::missed_mm2, "mm^2", "Target not covered."),
        MakeColumn("outlying_mm2", &R::outlying_mm2, "mm^2", "Ink outside the target."),
        MakeColumn("coverage", &R::coverage, "1", "covered / target."),
        MakeColumn("outlying", &R::outlying, "1", "outlying / target."),
        MakeColumn("iou", &R::iou, "1", "covered / (target + outlying)."),
    };
    for (std::size_t p = 0; p < kAssessedPartNames.size(); ++p) {
      const std::string part = kAssessedPartNames[p];
      columns.push_back(MakeColumn<double, R>(
          "missed_" + part + "_mm2", "mm^2", "Target missed in its `" + part + "` parts.",
          [p](const R& r) { return r.missed_by_part_mm2[p]; },
          [p](R& r, double v) { r.missed_by_part_mm2[p] = v; }));
      columns.push_back(MakeColumn<double, R>(
          "outlying_" + part + "_mm2", "mm^2", "Ink outside the target by its `" + part + "` parts.",
          [p](const R& r) { return r.outlying_by_part_mm2[p]; },
          [p](R& r, double v) { r.outlying_by_part_mm2[p] = v; }));
    }
    return columns;
  }());
  return table;
}

const RecordTable<AssessmentSampleRecord>& AssessmentSampleTable() {
  using S = AssessmentSampleRecord;
  static const RecordTable<S> table({
      MakeColumn("stroke", &S::stroke, "1", "Row of `/strokes`."),
      MakeColumn("sample", &S::sample, "1", "Sample of the stroke."),
      MakeColumn("part", &S::part, "", "As in `/assessment/regions`."),
      MakeColumn("missed_left_mm2", &S::missed_left_mm2, "mm^2", "Missed, left."),
      MakeColumn("missed_right_mm2", &S::missed_right_mm2, "mm^2", "Missed, right."),
      MakeColumn("outlying_left_mm2", &S::outlying_left_mm2, "mm^2", "Outlying, left."),
      MakeColumn("outlying_right_mm2", &S::outlying_right_mm2, "mm^2", "Outlying, right."),
      MakeColumn("missed_beyond_mm2", &S::missed_beyond_mm2, "mm^2",
                 "A stroke's first and last samples: missed beyond the stroke's end (behind the "
                 "first sample, ahead of the last; not in left or right). Optional (0).",
                 false),
      MakeColumn("outlying_beyond_mm2", &S::outlying_beyond_mm2, "mm^2",
                 "Outlying beyond the stroke's end, as missed_beyond_mm2. Optional (0).", false),
  });
  return table;
}

}  // namespace brushlab
