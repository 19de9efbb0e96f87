#pragma once

// A close-up of one footprint for the extraction benchmark: the photo
// resampled in the true footprint frame (60 px/mm, contrast stretched), the
// true outline and vertices in green, the extracted ones in red.

#include <string>

#include "acquisition/virtual/brush_profile.h"
#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "datasets/session.h"

namespace brushlab {

// `along_mm`: how far the robot placed the stroke ahead of the plan (the
// true dwell position). Writes a PNG to `path`; throws brushlab::Error when
// it cannot.
void WriteBenchmarkOverlay(const Image8& gray, const SheetHomography& homography,
                           const PlannedStroke& stroke, double along_mm, const BrushProfile& profile,
                           const FootprintExtraction& extracted, const std::string& path);

}  // namespace brushlab
