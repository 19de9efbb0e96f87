#pragma once

// The footprint's back along rays (internal to the calibration library).
// The footprint ends the stroke: ahead of its widest part (where the body,
// walking back from its front, first reaches its full width) it is the
// body. Behind, its back is found along rays from the widest part's
// centre, fanning backwards from one side to the other: on each ray the
// step from dark to lighter body (not to the paper: that is the body's
// side), chosen jointly over the rays by dynamic programming so that the
// back is one smooth curve. Edges, not levels: where the footprint barely
// stands out of the body the ink's slow unevenness is as deep as the
// footprint's darkening, and the dark region then stops short or leaks.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

struct BackRays {
  int r_wide = -1;           // the widest part's row (-1: the body never reaches its full width)
  cv::Mat back;              // CV_8U, the region ahead of the back; empty if no back stands out of the noise
  cv::Mat within;            // CV_8U, where the footprint may reach: ahead of the back where the rays found
                             // it (the whole ray on the others), widened by the step's blur
                             // (options.region_margin_*); empty with `back`
  double v_tip_mm = kNaN;    // the back's furthest point, frame mm; NaN if none
};

// One step of the rays' best path: for every radius j of the next ray,
// of the radii i within max_jump of j whose `previous` score was reached
// (above -1e17), the greatest previous[i] - penalty[i - j + max_jump] into
// best[j] and its i into best_i[j], the lowest i of equal ones; -1e18 and
// -1 where none was reached. `penalty` has 2 max_jump + 1 entries.
void BestPredecessors(const std::vector<double>& previous, const std::vector<double>& penalty, int max_jump,
                      std::vector<double>* best, std::vector<int>* best_i);

BackRays FindBackAlongRays(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                           const Levels& levels, const DwellPosition& dwell, const RayOptions& options);

// The region joined with what the rays found ahead of the back (the dark
// region reaches the sides where the rays stop short of the body's edges).
void JoinBack(const BackRays& rays, const StrokeBody& body, FootprintRegion* region);

// The region (not yet joined) cut where it runs on behind the rays' back by
// more than the step's own blur (rays.within), then joined with it: dark,
// uneven body behind a faded tip (the ink's slow unevenness, as deep as the
// footprint's darkening) is body, not footprint. Only for a footprint the
// whole region gave none (`refused_why`: its reasons), and flagged
// irregular_outline in `flags`: the rays alone then place the tip. The
// centre line's darkening step is no independent check of them (where the
// rays took a fold of the ink inside the footprint for its back, that step
// is often the same fold), and on blurred photos the region by level runs
// 0.3-1.5 mm past the rays' back on accurate footprints too. A model of
// the pixels that explains the whole outline is such a check where the
// tip is one it answers (a point, not split, placed by its pixels: on a
// split tip barely darker than the body the verdict explained an outline
// run along the body's side), and FinishFromRegion (finish.h) drops the
// flag there where the cut is the only doubt. False (nothing changed) if
// nothing was cut.
bool CutAtBack(const BackRays& rays, const StrokeBody& body, const Patch& patch, const std::string& refused_why,
               FootprintRegion* region, FlagCollector* flags);

}  // namespace brushlab::extraction
