#pragma once

// Whether the footprint's ink goes on behind its tip (internal to the
// calibration library). A thin wedge's last part is narrower than the blur:
// its edges are not found, and an outline can end short of it with a blunt
// back that its own model then places precisely. The ink is still in the
// pixels: blur moves ink about, it does not remove it. So, row by row
// across the tip's axis, the ink's equivalent width is measured: the
// darkening over the local background, summed across a band that holds
// the footprint's width and the blur's reach, over the footprint's own
// contrast (background - footprint level). Along the axis that width is
// the footprint's width blurred along v; a width profile that fades to
// nothing at an apex (w = c1 x + c2 x^2, x from the apex) or ends at a cut
// (w = c0 + c1 x + c2 x^2), blurred by the measured blur, plus a constant
// (a streak of the body, the background's misfit), is fitted to it for
// every apex on a fine grid. The apex where the ink ends does not depend on
// the contrast's scale (a lighter tip is as wide), only on where ink is.
// A cut is taken only where it fits better by more than the residuals'
// variance allows (a thin wedge's end holds little ink: where the rows
// cannot tell a cut from the full wedge, the wedge). The fitted apex is
// then compared with the tip given (vertex 1): ink that goes on behind it
// is a tip the outline did not reach.

#include <string>
#include <vector>

#include "calibration/extraction/common.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

struct TipInk {
  bool measured = false;
  // Why not, when !measured.
  std::string failure;
  // Where the ink along the tip's axis ends (the apex of the fitted width
  // profile, or its cut), footprint frame v, mm, and its standard error
  // (the apexes that fit within one residual variance per blur length).
  double apex_v_mm = kNaN;
  double apex_se_mm = kNaN;
  // The ink ends at a cut (a blunt end) rather than fading to an apex.
  bool cut = false;
  // How far behind the given tip the ink goes on, mm (< 0: the tip lies
  // behind where the ink ends).
  double beyond_tip_mm = kNaN;
  // The rows' residual RMS over what the pixels' noise gives a row
  // (1: the width profile explains the rows as well as the noise allows).
  double misfit = kNaN;
  // Rows fitted.
  int rows = 0;
  // The rows' equivalent widths (mm) at their v (footprint frame, mm), for
  // tests and diagnostics.
  std::vector<double> row_v_mm, row_width_mm;
};

// Measures the ink along the axis of the tip `tip` (footprint frame mm) of
// `outline` (footprint frame, closed). Never flags: CheckTipInk judges.
TipInk MeasureTipInk(const Patch& patch, const StrokeBody& body, const Blur& blur, const Levels& levels,
                     const DwellPosition& dwell, const std::vector<Point2>& outline, const Point2& tip,
                     const TipInkOptions& options);

// Flags irregular_outline where the ink goes on behind the tip by more
// than options.max_beyond_tip_mm, beyond options.beyond_tip_ses standard
// errors: the tip (vertex 1), and the 1/4, 1/2, 3/4 lines with it, are then
// short of the footprint's.
void CheckTipInk(const TipInk& ink, const TipInkOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
