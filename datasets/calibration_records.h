#pragma once

// The rows of a session's calibration tables (schema brushlab.session,
// docs/schema.md): a sheet's marker corners and registration marks
// (/calibration/sheets/<k>/corner_residuals, mark_residuals) and the
// extraction's per-stroke figures (/footprints/auto/strokes). The file
// format, here beside the session's other tables so that the schema and
// `dataset validate` know them; the calibration (calibration/) writes and
// reads them.

#include <cstdint>
#include <limits>
#include <string>

#include "datasets/record_table.h"

namespace brushlab {

// One marker corner found on a sheet's photo. The last three are stored
// only where the sheet has a lens model; NaN where absent.
struct CornerResidualRecord {
  int marker_id = 0;
  // 0 = the marker's (-x, +y) corner, 1 = (+x, +y), 2 = (+x, -y), 3 = (-x, -y).
  int corner = 0;
  double image_x_px = 0.0;
  double image_y_px = 0.0;
  double sheet_x_mm = 0.0;
  double sheet_y_mm = 0.0;
  double residual_px = 0.0;
  bool inlier = true;
  double residual_x_px = std::numeric_limits<double>::quiet_NaN();
  double residual_y_px = std::numeric_limits<double>::quiet_NaN();
  double residual_before_distortion_px = std::numeric_limits<double>::quiet_NaN();
};

// One registration mark of a sheet: what was measured of it and how far
// the fitted transform leaves it.
struct MarkResidualRecord {
  // Row of /plan/strokes.
  int stroke = -1;
  double direction_deg = 0.0;
  // Profiles across its body tried and those where the body was found.
  int profiles = 0;
  int found = 0;
  // The body's centre line across from the planned path, mm; NaN if not found.
  double across_mm = 0.0;
  // Its residual after the fit, mm; NaN if not fitted.
  double residual_mm = 0.0;
  bool used = false;
  // Why it was not used ("" if used).
  std::string why;
};

// What the extraction measured of one stroke; NaN where not measured.
struct StrokeFiguresRecord {
  std::int32_t stroke = 0;
  std::int32_t sheet = 0;
  double dwell_x_mm = std::numeric_limits<double>::quiet_NaN();
  double dwell_y_mm = std::numeric_limits<double>::quiet_NaN();
  double offset_along_mm = std::numeric_limits<double>::quiet_NaN();
  double offset_across_mm = std::numeric_limits<double>::quiet_NaN();
  double reference_end_offset_across_mm = std::numeric_limits<double>::quiet_NaN();
  double contrast_snr = std::numeric_limits<double>::quiet_NaN();
  double edge_fraction = std::numeric_limits<double>::quiet_NaN();
  double edge_width_mm = std::numeric_limits<double>::quiet_NaN();
  // `registered`, `centre_line` or `plan`; "" in sessions calibrated before it was stored.
  std::string origin;
  double reference_along_mm = std::numeric_limits<double>::quiet_NaN();
  double body_centre_across_mm = std::numeric_limits<double>::quiet_NaN();
};

// The columns of corner_residuals (its optional columns are the lens
// model's), mark_residuals and /footprints/auto/strokes.
const RecordTable<CornerResidualRecord>& CornerResidualTable();
// The same without the lens model's columns: a sheet without one.
const RecordTable<CornerResidualRecord>& CornerResidualTableWithoutLens();
const RecordTable<MarkResidualRecord>& MarkResidualTable();
const RecordTable<StrokeFiguresRecord>& StrokeFiguresTable();

}  // namespace brushlab
