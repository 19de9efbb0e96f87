#pragma once

// The reference line and the dwell position (internal to the calibration
// library). The line is drawn beside the stroke at the dwell point,
// perpendicular to it, by a vertical brush whose cross-section is
// symmetric: v of the dwell point is the line's centre across its length.
// u comes from the stroke body's centre line (or the plan's path).

#include "calibration/extraction/common.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"
#include "datasets/session.h"

namespace brushlab::extraction {

struct ReferenceLine {
  double v_mm = kNaN;                  // its centre, plan frame; NaN if not found
  double end_offset_across_mm = kNaN;  // its near end less reference_offset_mm; NaN if not found
};

// Per column of the line's middle part, the ink run near v = 0 outside the
// body, its centre from the two sub-pixel crossings; the median. The near
// end: along the line's centre row, where it first reaches half its
// darkness, searched from its middle towards the stroke.
ReferenceLine FindReferenceLine(const Patch& patch, const StrokeBody& body, double reference_offset_mm,
                                double reference_length_mm, const ReferenceOptions& options);

struct DwellPosition {
  double u_path_mm = 0;    // the body's centre line, plan frame
  double u_origin_mm = 0;  // the footprint frame's origin across, plan frame
  double v_mm = 0;         // its origin along (the reference line; 0 without it)
  double reference_end_offset_across_mm = kNaN;
  double x_mm = 0, y_mm = 0;  // sheet frame
};

// The footprint frame's origin from the body's centre line (or the plan's
// path, options.across_from_plan) and the reference line. Flags
// reference_not_found, reference_disagrees (its end vs the centre line)
// and far_from_plan. With options.origin_from_stroke the origin is the
// stroke's own dwell position (registered): the body's centre line and the
// reference line only checked (far_from_plan, reference_disagrees).
DwellPosition PlaceDwell(const PlannedStroke& stroke, const BodySides& sides, const ReferenceLine& line,
                         const ExtractionOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
