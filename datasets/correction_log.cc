#include "datasets/correction_log.h"

namespace brushlab {

const RecordTable<CorrectionRecord>& CorrectionLogTable() {
  using C = CorrectionRecord;
  static const RecordTable<C> table({
      MakeColumn("stroke", &C::stroke, "1", "Stroke number."),
      MakeColumn("vertex", &C::vertex, "1",
                 "Vertex 1..8 moved, or 0 = rejected, -1 = accepted as it is, -2 = flagged for a "
                 "second look (the note says why), -3 = verdict withdrawn."),
      MakeColumn("old_u_mm", &C::old_u_mm, "mm", "The vertex before (NaN for a rejection)."),
      MakeColumn("old_v_mm", &C::old_v_mm, "mm", "The vertex before."),
      MakeColumn("new_u_mm", &C::new_u_mm, "mm",
                 "The vertex as given by the operator; NaN = back to the automatic value (an "
                 "undo), or a verdict."),
      MakeColumn("new_v_mm", &C::new_v_mm, "mm", "The vertex as given by the operator."),
      MakeColumn("operator", &C::operator_name, "", "Who made the correction."),
      MakeColumn("time_utc", &C::time_utc, "", "ISO 8601 UTC time of the correction."),
      MakeColumn("note", &C::note, "", "The operator's note."),
  });
  return table;
}

const RecordTable<OutlinePointRecord>& OutlinePointTable() {
  using P = OutlinePointRecord;
  static const RecordTable<P> table({
      MakeColumn("stroke", &P::stroke, "1", "Stroke (row of /plan/strokes)."),
      MakeColumn("u_mm", &P::u_mm, "mm", "Outline point, footprint frame."),
      MakeColumn("v_mm", &P::v_mm, "mm", "Outline point, footprint frame."),
  });
  return table;
}

}  // namespace brushlab
