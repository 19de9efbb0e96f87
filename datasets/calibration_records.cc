#include "datasets/calibration_records.h"

#include <utility>
#include <vector>

namespace brushlab {

namespace {

std::vector<RecordColumn<CornerResidualRecord>> CornerResidualColumns() {
  using R = CornerResidualRecord;
  return {
      MakeColumn("marker_id", &R::marker_id, "1", "Marker id."),
      MakeColumn("corner", &R::corner, "1",
                 "0 = the marker's (-x, +y) corner, 1 = (+x, +y), 2 = (+x, -y), 3 = (-x, -y)."),
      MakeColumn("image_x_px", &R::image_x_px, "px", "Detected corner, photo column."),
      MakeColumn("image_y_px", &R::image_y_px, "px", "Detected corner, photo row."),
      MakeColumn("sheet_x_mm", &R::sheet_x_mm, "mm", "The corner in the sheet frame (plan)."),
      MakeColumn("sheet_y_mm", &R::sheet_y_mm, "mm", "The corner in the sheet frame (plan)."),
      MakeColumn("residual_px", &R::residual_px, "px",
                 "Reprojection residual (homography and lens model), photo px."),
      MakeColumn("inlier", &R::inlier, "1", "1 if the corner was used (RANSAC inlier)."),
      MakeColumn("residual_x_px", &R::residual_x_px, "px",
                 "Detected minus predicted (homography and lens model), photo column. "
                 "Only where the sheet has a lens model (camera source not `none`).",
                 false),
      MakeColumn("residual_y_px", &R::residual_y_px, "px",
                 "Detected minus predicted, photo row. Optional, as residual_x_px.", false),
      MakeColumn("residual_before_distortion_px", &R::residual_before_distortion_px, "px",
                 "Distance from the prediction of a plain homography (no lens model) "
                 "fitted to the same inlier corners, photo px. Optional, as "
                 "residual_x_px.",
                 false),
  };
}

}  // namespace

const RecordTable<CornerResidualRecord>& CornerResidualTable() {
  static const RecordTable<CornerResidualRecord> table(CornerResidualColumns());
  return table;
}

// The lens model's columns are the optional ones: their presence is what
// tells a reader the sheet has a lens model (calibration/stored_calibration.h).
const RecordTable<CornerResidualRecord>& CornerResidualTableWithoutLens() {
  static const RecordTable<CornerResidualRecord> table([] {
    std::vector<RecordColumn<CornerResidualRecord>> columns;
    for (auto& column : CornerResidualColumns()) {
      if (column.spec.required) columns.push_back(std::move(column));
    }
    return columns;
  }());
  return table;
}

const RecordTable<MarkResidualRecord>& MarkResidualTable() {
  using R = MarkResidualRecord;
  static const RecordTable<R> table({
      MakeColumn("stroke", &R::stroke, "1", "The mark (row of /plan/strokes)."),
      MakeColumn("direction_deg", &R::direction_deg, "deg", "Its planned direction of travel."),
      MakeColumn("profiles", &R::profiles, "1", "Profiles across its body tried."),
      MakeColumn("found", &R::found, "1", "Profiles where its body was found."),
      MakeColumn("across_mm", &R::across_mm, "mm",
                 "Its body's centre line across from the planned path (the robot frame taken "
                 "as the sheet's), +u, median over its profiles; NaN if not found."),
      MakeColumn("residual_mm", &R::residual_mm, "mm",
                 "Its centre line less the transformed path and the brush's offset, median "
                 "over its profiles; NaN if not fitted."),
      MakeColumn("used", &R::used, "1", "1 if the transform was fitted to it."),
      MakeColumn("why", &R::why, "", "Why not used (\"\" if used): not found, or rejected."),
  });
  return table;
}

const RecordTable<StrokeFiguresRecord>& StrokeFiguresTable() {
  using R = StrokeFiguresRecord;
  static const RecordTable<R> table({
      MakeColumn("stroke", &R::stroke, "1", "Stroke number."),
      MakeColumn("sheet", &R::sheet, "1", "Sheet of the stroke."),
      MakeColumn("dwell_x_mm", &R::dwell_x_mm, "mm", "Measured dwell position, sheet frame."),
      MakeColumn("dwell_y_mm", &R::dwell_y_mm, "mm", "Measured dwell position, sheet frame."),
      MakeColumn("offset_along_mm", &R::offset_along_mm, "mm",
                 "Measured minus planned dwell position along the stroke (from the "
                 "reference line's centre)."),
      MakeColumn("offset_across_mm", &R::offset_across_mm, "mm",
                 "The same across the stroke, +u (from the stroke body's centre line; with "
                 "`registered`, the origin's move from the registered tool path towards the "
                 "body: the robot's shift across that the body shows)."),
      MakeColumn("reference_end_offset_across_mm", &R::reference_end_offset_across_mm, "mm",
                 "Across offset from the reference line's near end instead (a check)."),
      MakeColumn("contrast_snr", &R::contrast_snr, "1",
                 "(body - footprint) darkness over the photo's pixel noise in the body."),
      MakeColumn("edge_fraction", &R::edge_fraction, "1",
                 "Part of the outline whose edge was located."),
      MakeColumn("edge_width_mm", &R::edge_width_mm, "mm",
                 "Mean 10-90 % width of the footprint's edges (from the measured blur)."),
      MakeColumn("origin", &R::origin, "",
                 "Where the footprint frame's origin comes from: `registered` (the tool "
                 "point and direction through the sheet's sheet_from_robot; the reference "
                 "line and the body's centre line are checks), `centre_line` (across, the "
                 "body's centre line; along, the reference line: a sheet not registered, or "
                 "placed by its marks when the robot scatters more than the brush's offset), "
                 "`registered_across` (across, the registered tool path; along, the "
                 "reference line: a registered sheet whose robot scatters along), "
                 "`plan` (across, the planned path: --across-from-plan).",
                 false),
      MakeColumn("reference_along_mm", &R::reference_along_mm, "mm",
                 "The reference line's centre along the stroke from the footprint frame's "
                 "origin: with `registered`, the check along (the robot's placement along, "
                 "and the reference brush's own offset).",
                 false),
      MakeColumn("body_centre_across_mm", &R::body_centre_across_mm, "mm",
                 "The stroke body's centre line across from the footprint frame's origin, "
                 "+u: with `registered`, the brush's sideways offset at the stroke's "
                 "pressure and inclination.",
                 false),
  });
  return table;
}

}  // namespace brushlab
