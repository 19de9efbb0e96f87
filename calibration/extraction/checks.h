#pragma once

// The final checks and the quality (internal to the calibration library):
// the footprint's vertices against what a brush's footprint is (narrower
// at its 1/4 line than the body it swept, its tip near its axis), against
// the other footprint-like regions, and against the centre line (the tip
// where its sharp step is, the bottom where the body ends) and the rays'
// back; and a split tip whose prongs end level (vertex 1 either).

#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/outline.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/extraction/tip.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

// Flags irregular_outline (and a split tip's prongs not told apart,
// FootprintShape::prongs_ambiguous) and multiple_footprints; doubts a footprint that
// took the body's sides for its back or whose tip or bottom lies far from
// where the rays and the body say.
void CheckFootprint(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Levels& levels,
                    const DwellPosition& dwell, const FootprintRegion& region, const Outline& outline,
                    const FootprintShape& shape, const CheckOptions& options, FlagCollector* flags);

// Quality in [0, 1]: contrast, edges found, agreement with the plan.
double FootprintQuality(const Levels& levels, const DwellPosition& dwell, const Outline& outline,
                        const ExtractionOptions& options);

}  // namespace brushlab::extraction
