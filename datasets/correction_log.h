#pragma once

// The rows of a session's correction tables (docs/schema.md): the log of
// manual corrections (/footprints/corrections) and the footprint outlines
// they are recomputed from (/footprints/auto/outlines). The file format
// lives here, beside the schema; the correction logic is calibration's
// (calibration/corrections.h).

#include <cstdint>
#include <string>

#include "datasets/record_table.h"

namespace brushlab {

// One entry of the append-only correction log: a vertex moved (1..8), or a
// verdict (calibration/corrections.h CorrectionCode), by whom and when.
struct CorrectionRecord {
  std::int32_t stroke = 0;
  std::int32_t vertex = 0;
  double old_u_mm = 0.0;
  double old_v_mm = 0.0;
  double new_u_mm = 0.0;
  double new_v_mm = 0.0;
  std::string operator_name;
  std::string time_utc;
  std::string note;
};

// One point of a footprint's outline, footprint frame, mm.
struct OutlinePointRecord {
  std::int32_t stroke = 0;
  double u_mm = 0.0;
  double v_mm = 0.0;
};

// The columns of /footprints/corrections and /footprints/auto/outlines.
const RecordTable<CorrectionRecord>& CorrectionLogTable();
const RecordTable<OutlinePointRecord>& OutlinePointTable();

}  // namespace brushlab
