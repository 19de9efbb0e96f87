#pragma once

// The stages from the dark region on (internal to the calibration
// library): the outline, the tip and the bottom, the refinement of a
// flagged outline by a model of its pixels (footprint_refinement.h), the
// checks and the quality. The region is first joined with the back the
// rays found; where that footprint is refused (a dark, uneven body behind a
// faded tip lets the region run on), the region is cut at that back. The
// cut is a doubt about the tip (nothing but the rays says their back is
// the footprint's): flagged irregular_outline unless it is the only doubt
// (the outline traced on the cut region and the tip model doubt nothing)
// and a model of the pixels explains the whole outline and its tip.

#include "calibration/extraction/back_rays.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

// The calling thread's CPU time, s.
double ThreadCpuSeconds();

// What the refinement of flagged outlines cost: CPU s and outlines refined.
struct FinishTiming {
  double refinement_s = 0.0;
  int refined = 0;
};

// The footprint from `region`: `flags` are the earlier stages', `answerable`
// doubts of irregular_outline raised before the tracing that a model which
// explains the pixels all round, its tip with them, may answer where they
// are the only doubts (the traced shape then kept); `e` what the earlier
// stages measured.
FootprintExtraction FinishFootprint(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                                    const Levels& levels, const DwellPosition& dwell, const FootprintRegion& region,
                                    const ExtractionOptions& o, FlagCollector flags, const FlagCollector& answerable,
                                    FootprintExtraction e, FinishTiming* timing);

// The footprint from the dark region and the back the rays found: joined,
// or where that is refused, cut at the back (a doubt FinishFootprint's
// refinement may answer).
FootprintExtraction FinishFromRegion(const Patch& patch, const StrokeBody& body, const BodySides& sides,
                                     const Blur& blur, const Levels& levels, const DwellPosition& dwell,
                                     FootprintRegion region, const BackRays& rays, const ExtractionOptions& o,
                                     const FlagCollector& flags, const FootprintExtraction& e, FinishTiming* timing);

}  // namespace brushlab::extraction
