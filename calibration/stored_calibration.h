#pragma once

// What a calibration stored in a session, read back for those that show or
// check it (the calibration report): a sheet's homography and its marker
// corners (/calibration/sheets/<k>), and the extraction's per-stroke
// figures (/footprints/auto/strokes). calibrate_session.cc writes them;
// docs/schema.md documents every name.
//
// A session calibrated with a lens model also holds, per sheet, the
// attribute `rms_before_distortion_px` and, per corner, the residual as a
// vector after the distortion correction (`residual_x_px`, `residual_y_px`)
// and its length before it (`residual_before_distortion_px`). They are read
// where present; elsewhere NaN.

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "calibration/sheet_homography.h"
#include "datasets/calibration_records.h"
#include "datasets/h5.h"

namespace brushlab {

struct StoredCorner {
  // The corner as calibrate wrote it: detected in the photo, planned on
  // the sheet, the residual's length, RANSAC inlier.
  CornerResidual corner;
  // The residual as a vector, detected minus mapped corner, photo px
  // (column, row); NaN without a lens model.
  double residual_x_px = std::numeric_limits<double>::quiet_NaN();
  double residual_y_px = std::numeric_limits<double>::quiet_NaN();
  // The residual's length before the distortion correction, photo px; NaN
  // without a lens model.
  double residual_before_distortion_px = std::numeric_limits<double>::quiet_NaN();
};

struct StoredSheetCalibration {
  int sheet = 0;
  // The photo (child of /photos) the sheet was calibrated from.
  int photo = -1;
  // Row-major, (x_mm, y_mm, 1) ~ H (col, row, 1).
  std::array<double, 9> sheet_from_image{};
  // Reprojection RMS over the inlier corners, photo px.
  double rms_px = 0.0;
  // The same before the distortion correction; NaN without a lens model.
  double rms_before_distortion_px = std::numeric_limits<double>::quiet_NaN();
  std::vector<int> markers_found;
  std::string calibrated_utc;
  std::vector<StoredCorner> corners;
  bool has_top_view = false;

  // The session's calibration corrected the photo's lens distortion.
  bool HasLensModel() const;
};

// A corner as the corner_residuals table holds it, and back. The lens
// model's residuals are NaN in the record where the table has none.
CornerResidualRecord CornerRecord(const CornerResidual& corner);
StoredCorner StoredCornerFromRecord(const CornerResidualRecord& record);

// Sheet `sheet`'s calibration, or nullopt when that sheet was never
// calibrated. Throws brushlab::Error naming the HDF5 path when what is
// stored is malformed.
std::optional<StoredSheetCalibration> ReadSheetCalibration(const h5::Group& root, int sheet);

// /footprints/auto/strokes, one record per stroke of the plan (`n`), read
// through its one description (datasets/calibration_records.h); NaN where a
// figure was not measured, where a session calibrated before it lacks an
// optional column, or everywhere (record i for stroke i) when the table is
// absent. Throws brushlab::Error naming the dataset when its rows are not the
// plan's strokes or a required column is missing.
std::vector<StrokeFiguresRecord> ReadStoredStrokeFigures(const h5::Group& root, std::size_t n);

}  // namespace brushlab
