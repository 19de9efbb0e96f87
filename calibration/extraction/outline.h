#pragma once

// The footprint's outline (internal to the calibration library): along
// the normal of the region's convex hull every ~0.06 mm, then again along
// the brightness gradient where the edge was found, the profile is fitted
// by the footprint-edge model (FitEdgeProfile: the measured blur, the
// levels by least squares), re-centred until the step sits in the
// profile's middle. Ahead of the footprint's widest part the step goes to
// the paper; behind it a second step, at the body's straight sides, goes
// from the body to the paper; where that band of body is too narrow to
// show its level, the level is the one the wide bands gave on that side.
// Then the clean-up (spikes, points off the outline), a light smoothing and
// the checks (edges found, roughness, gaps, concavity).

#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/edge_models.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

// A point of the region's hull and its outward unit normal, patch px.
struct HullSample {
  double x, y, nx, ny;
};

// The region's convex hull (a footprint is convex), every
// options.spacing_mm, each point with the hull's outward normal. The
// region's own boundary has notches where it stops short of a strong edge
// (beside the widest part, where the footprint meets the paper); there the
// brightness gradient inside the footprint points anywhere. Missing if the
// region has no outline.
std::vector<HullSample> SampleHull(const Patch& patch, const cv::Mat& region, const OutlineOptions& options,
                                   FlagCollector* flags);

// One hull point's edge: its normal, the outer step and the fit.
struct LocatedEdge {
  bool ok = false;
  Point2 at;  // frame mm
  double nx = 0, ny = 0, blur = 0, outer = kNaN;
  EdgeFit fit;
};

// Locates the footprint's edge along a hull point's normal, and again
// along the brightness gradient where it was found (the hull's normal can
// be off the edge's by several degrees, enough to put the outer step
// where there is none). It refers to the stage outputs it is given (they
// must outlive it) and keeps a copy of the options.
class EdgeLocator {
 public:
  EdgeLocator(const Patch& patch, const BodySides& sides, const Blur& blur, const Levels& levels,
              const DwellPosition& dwell, const OutlineOptions& options);
  // The body's level beside the footprint fitted (fixed_body NaN) or given.
  LocatedEdge Locate(const HullSample& q, double fixed_body) const;
  LocatedEdge LocateAlong(const HullSample& q, double fixed_body) const;

 private:
  const Patch& p_;
  const BodySides& sides_;
  const Blur& blur_;
  const Levels& levels_;
  const DwellPosition& dwell_;
  const OutlineOptions o_;
  double reach_px_ = 0;
  int reach_ = 0;  // samples each side of the hull point
};

struct Outline {
  std::vector<Point2> points;  // the smoothed outline, frame mm (closed)
  // The same before its narrow bands were bridged (the measured edges
  // alone, smoothed alike): where the refinement starts.
  std::vector<Point2> measured_points;
  double edge_width_mm = 0.0;  // mean 10-90 % width of the edges located
  double edge_fraction = 0.0;  // of the hull points outside the tip's zone, those whose edge was located
  double roughness_mm = 0.0;   // robust RMS distance from the midpoint of the second neighbours
  double v_tip_contour = kNaN; // the smoothed outline's rearmost v (before the tip model)
  // A split tip's notch deeper than max_concavity_mm, mm (0: none): not
  // flagged here; the checks accept it only where the tip is placed.
  double split_notch_mm = 0.0;
};

// The stage: hull samples, edges, clean-up, smoothing and checks. Flags
// irregular_outline (few edges, ragged, a gap whose chord may lie off it)
// and multiple_footprints (concave); doubts a footprint whose edges are
// mostly missing or whose gap's chord may lie far off. Missing with too
// few edges.
Outline TraceOutline(const Patch& patch, const BodySides& sides, const Blur& blur, const Levels& levels,
                     const DwellPosition& dwell, const FootprintRegion& region, const ExtractionOptions& options,
                     FlagCollector* flags);

// Spikes (a profile whose fit took another edge): points far from both
// neighbours, which are close to each other. Unchanged if fewer than
// min_points would be left.
std::vector<Point2> RemoveSpikes(std::vector<Point2> outline, const OutlineOptions& options);

// Points off the outline (fits that took another step, in a zigzag or a
// notch): far from the midpoint of their second neighbours compared with
// the outline's own roughness, removed a few times over; points behind
// `tip_zone_v` (the tip's corner) are kept.
std::vector<Point2> RemoveOffPoints(std::vector<Point2> outline, double tip_zone_v, const OutlineOptions& options);

// The deepest point of a closed outline inside its convex hull, mm (0 for
// a convex outline; two overlapping footprints leave a notch).
double DeepestConcavity(const std::vector<Point2>& outline);

// The outline's notches apart: `split_tip_mm` the deepest of those a split
// tip leaves (in the outline's back half, under a hull bridge that faces
// the tip, -v, within `max_tilt_deg`: its prongs part about the
// footprint's axis), `other_mm` the deepest of the rest (two footprints
// overlapping along or across the path notch their sides or their front).
struct Notches {
  double split_tip_mm = 0.0;
  double other_mm = 0.0;
};
Notches DeepestNotches(const std::vector<Point2>& outline, double max_tilt_deg);

// The closed outline with each run of `unresolved` points (their edge not
// measured by their own profile) replaced by a curve through the measured
// points either side: a cubic across the run's chord fitted by least
// squares to the measured points within reach_chords x the chord before
// and after it (at least min_anchor_points each side, going the chord's
// way), one point every `spacing_mm`. A smooth outline's run is matched to
// third order; a run whose neighbours turn back or turn more than a smooth
// side does across it (a corner, a run over most of the outline) keeps its
// points.
std::vector<Point2> BridgeUnresolved(const std::vector<Point2>& outline, const std::vector<bool>& unresolved,
                                     double spacing_mm, double reach_chords, std::size_t min_anchor_points);

// (1, 2, 1) / 4 along the closed outline, against pixel noise.
std::vector<Point2> SmoothOutline(const std::vector<Point2>& outline);

}  // namespace brushlab::extraction
