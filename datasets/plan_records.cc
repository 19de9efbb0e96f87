#include "datasets/plan_records.h"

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

}  // namespace brushlab
