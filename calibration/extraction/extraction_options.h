#pragma once

// The tuned numbers of the footprint extraction's stages, one group per
// stage (calibration/extraction/), held by ExtractionOptions
// (calibration/footprint_extraction.h). Each field: its unit and why it has
// its value. Fractions of "the step" are of the footprint's contrast,
// body level - footprint level; "blurs" count the measured blur's sigma.

#include <string>

namespace brushlab {

// Patch sampling (extraction/patch.h).
struct PatchOptions {
  // Beyond the reference line's far end, mm: the line's end inside the patch.
  double reference_margin_mm = 3.0;
  // Before the stroke's start, mm: the touch-down inside the patch.
  double start_margin_mm = 4.0;
  // The lighting plane's first level: this percentile of the patch, %
  // (most of a patch is paper, the brightest part).
  int lighting_start_percent = 70;
  // Pixels within this fraction of the plane are paper in the next pass
  // (ink is darker by far more; paper's texture and a gradient's residue
  // less).
  double lighting_inlier_band = 0.12;
  // Plane fits: the first from the percentile, each next from the last
  // one's inliers.
  int lighting_passes = 3;

  void Check() const;
};

}  // namespace brushlab
