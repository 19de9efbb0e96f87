#pragma once

// Automatic extraction of each stroke's dwell footprint from a calibrated
// photo (paper section III.B), in the footprint frame of docs/design.md.
//
// Per stroke, a patch around the planned stroke is resampled from the photo
// in footprint-frame coordinates (the homography maps coordinates: a patch
// pixel is an exact (u, v), bilinear in the photo, so edges keep sub-pixel
// precision). Then:
//  1. lighting: a plane fitted (robustly, to the paper pixels) to the
//     patch's brightness divides it out: reflectance R, paper ~ 1;
//  2. ink: Otsu on the patch's R; the stroke is the ink component on the
//     planned stroke's corridor. Ink running on from the footprint's front
//     (another stroke touching it: the front does not end within its own
//     width once under half of it) is cut off at the neck;
//  3. dwell position: v from the reference line's centre across its length
//     (it is drawn at the dwell point, perpendicular to the stroke, by a
//     vertical brush whose cross-section is symmetric); u from the stroke
//     body's centre line (the midpoint of its two sharp paper edges over its
//     full-pressure part: it follows the path the robot actually took;
//     `across_from_plan` takes the planned path instead). The reference line's near
//     end minus reference_offset_mm is measured too and a disagreement
//     beyond `reference_tolerance_mm` is flagged (an asymmetric brush, a
//     misplaced line);
//  4. footprint: the blur is measured on the body's paper edges (fitted
//     Gaussian-blurred steps). Along the body's centre line, walking back
//     from its front end, the tip is the first step darker-ahead as sharp
//     as a blurred step (the ink's slow unevenness can be as deep as the
//     footprint's darkening, but it is smooth); the footprint and body
//     levels are the medians on either side. Where no such step stands out
//     of the noise, the levels come from the run's best two-level
//     breakpoint. The footprint region is the
//     dark part bounded by such edges that holds the centre line's dark
//     run, joined with the region a search along rays finds: the footprint
//     ends the stroke, so ahead of its widest part (where the body first
//     has its full width) it is the body, and behind, its back is on each
//     ray from the widest part's centre the step from dark to lighter body,
//     chosen jointly over the rays by dynamic programming (one smooth
//     curve; edges, not levels);
//  5. outline: along the normal of the region's convex hull every ~0.06 mm,
//     then again along the brightness gradient where the edge was found,
//     the profile is fitted by a blurred step (the measured blur; the levels by least squares, so
//     the ink's slow unevenness does not bias it), re-centred until the
//     step sits in the profile's middle. Ahead of the footprint's widest
//     part the step goes to the paper; behind it a second step, at the
//     body's straight sides (measured on the body behind, extended), goes
//     from the body to the paper. Where that band of body is too narrow to
//     show its level, the level is the one the wide band gave on that side;
//  6. tip: blur rounds it. The sides beyond the rounding are fitted by
//     quadratics; near the tip the footprint is the region between them
//     cut off at v_a, blurred by the measured blur and compared with the
//     body's pixels there; v_a is fitted (a sharp wedge: where the sides
//     meet, taken unless the cut fits better by more than 4 residual
//     variances per blur area, and only along the wedge's axis; a blunt
//     tip: its extreme point). Bottom from a parabola on the front. Then
//     ConstructVertices (datasets/footprint.h).
// Flags: low_contrast from an edge point's predicted standard error;
// touches_other_ink for ink running out of the patch sideways or on from the
// front; multiple_footprints for another solid edge-bounded region as dark
// as a footprint on the stroke, or a concave outline (two overlapping; a
// split tip's notch, facing the tip, is the brush's shape and not flagged);
// irregular_outline for too few edges, a ragged outline, a gap whose chord
// may lie off it, a tip or bottom that disagrees with the rays' back or the
// body's end (in the bottom's own column), a tip far aside of the bottom
// whose sides do not meet at it (a bent tip's do), a footprint as wide at
// its 1/4 line as the body. `why` says which, with figures. A footprint that cannot
// be found, or whose checks fail far beyond their limits, is NaN with the
// `missing` flag and its reasons, never a guess.
//
// The stages, each a function with its inputs and outputs as structs, in
// calibration/extraction/ (internal to this library): patch (resampling,
// lighting), stroke_body (ink, neck, sides, blur), reference_line (and the
// dwell position), levels, dark_region, back_rays, outline, tip (and the
// bottom, the vertices), checks (and the quality), on the edge models of
// edge_models; flags raised through one FlagCollector (flags.h). Their
// tuned numbers are ExtractionOptions' groups (extraction_options.h).

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "calibration/extraction/extraction_options.h"
#include "calibration/extraction/refinement_options.h"
#include "calibration/sheet_homography.h"
#include "datasets/footprint.h"
#include "datasets/session.h"

namespace brushlab {

// Bits of /footprints/auto/flags.
enum FootprintFlag : std::uint32_t {
  kFlagMissing = 1u << 0,             // no footprint found: vertices NaN
  kFlagLowContrast = 1u << 1,         // footprint barely darker than the body
  kFlagReferenceNotFound = 1u << 2,   // no reference line: v from the plan
  kFlagTouchesOtherInk = 1u << 3,     // the stroke's ink runs into another stroke
  kFlagFarFromPlan = 1u << 4,         // dwell position far from the planned one
  kFlagIrregularOutline = 1u << 5,    // edges not found all round the footprint
  kFlagReferenceDisagrees = 1u << 6,  // reference line end and body centre disagree
  kFlagMultipleFootprints = 1u << 7,  // more than one dark region (drawn twice?)
  kFlagNotPhotographed = 1u << 8,     // the stroke's sheet has no calibrated photo
};
// Names of the bits in bit order, as stored in the flags' `flag_names`.
std::vector<std::string> FootprintFlagNames();
// "low_contrast|touches_other_ink", "" for 0.
std::string FootprintFlagsToString(std::uint32_t flags);

struct ExtractionOptions {
  // Resolution of the resampled patch, px/mm.
  double patch_px_per_mm = 16.0;
  // Patch extent around the stroke: beyond its sides and its ends, mm.
  double side_margin_mm = 11.0;
  double end_margin_mm = 22.0;
  // Largest distance of the dwell position from the plan before it is
  // flagged far_from_plan, mm.
  double max_plan_offset_mm = 2.0;
  // Largest standard error of an edge point on the footprint/body step
  // (from the contrast, the pixel noise and the blur), mm; above it,
  // low_contrast. A vertex comes from many such points (a cross line's
  // crossing of the smoothed outline, the tip's fitted sides), so this
  // allows vertex errors well under the 0.05 mm a model needs.
  double max_edge_se_mm = 0.035;
  // Largest disagreement between the reference line's end and the body
  // centre, mm.
  double reference_tolerance_mm = 3.0;
  // Stretches of the outline without a located edge longer than this are
  // bridged by a chord, mm; flagged irregular_outline when the chord may
  // lie more than max_gap_sag_mm from the outline (from the outline's turn
  // across the gap), or when over 4 times this long.
  double max_outline_gap_mm = 0.6;
  double max_gap_sag_mm = 0.03;
  // Largest RMS distance of an outline point from the midpoint of its
  // second neighbours (~0.12 mm apart), beyond the edges' standard error,
  // mm; above it, irregular_outline.
  double max_outline_roughness_mm = 0.04;
  // Deepest point of the outline inside its convex hull, mm; beyond it,
  // multiple_footprints (a footprint is convex; two overlapping are not).
  double max_concavity_mm = 0.35;
  // Least fraction of the outline's points whose edge was found.
  double min_edge_fraction = 0.7;
  // Smoothing of the patch for the segmentation (not for the edges), mm.
  double smoothing_mm = 0.12;
  // Where the footprint frame's origin lies across the stroke: false, on
  // the stroke body's measured centre line (the path the robot took; an
  // asymmetric brush's offset from its tool point is taken out); true, on
  // the planned path (right for a robot placed exactly across: the
  // asymmetry is kept).
  bool across_from_plan = false;
  // Largest distance of the body's centre line from the planned path
  // before the footprint is flagged far_from_plan (its origin across is
  // then in doubt), mm.
  double max_across_offset_mm = 0.25;
  // The footprint frame's origin is the stroke's dwell position and
  // direction as given, along and across: the registered tool path
  // (calibration/sheet_registration.h), the strokes passed being where the
  // robot drew them on the sheet. The reference line is then a check
  // along and the body's centre line one across (the brush's sideways
  // offset); across_from_plan is ignored.
  bool origin_from_stroke = false;
  // With origin_from_stroke: the largest distance of the body's centre line
  // from the registered path (a brush's offset is well under it), and of
  // the reference line's centre from the registered dwell position, before
  // the footprint is flagged far_from_plan and reference_disagrees, mm.
  double max_registered_across_mm = 1.0;
  // ...the first plus this fraction of the body's width: an asymmetric
  // brush (half-widths (1 -+ a) w / 2 about its tool point) stands its
  // centre line a w / 2 aside, and its footprint keeps that offset; 0.2
  // admits a up to 0.4.
  double max_registered_across_widths = 0.2;
  double max_reference_along_mm = 0.5;
  // With origin_from_stroke: the origin along is the reference line's
  // centre where it is found (the registered dwell where not), for a robot
  // whose placement along scatters beyond the transform's error (the line
  // is drawn where the brush stopped); across it stays the registered path.
  bool registered_along_from_reference = false;
  // Refine each footprint's outline by fitting a model of its pixels
  // (calibration/extraction/footprint_refinement.h): the outline, levels,
  // blur and halo at once. Off until it beats the edge fits on every kind
  // of photo (calibrate benchmark --refine).
  bool refine = false;
  // Refine only the outlines whose tracing was flagged irregular_outline
  // (edges not found all round, gaps, a ragged outline, a region cut at
  // the back the rays found) and answer the flag from the pixels: the
  // refined outline is kept, and the flag dropped, where the model explains
  // the whole outline (`verdict`).
  bool refine_flagged = true;
  RefinementOptions refinement;
  RefinementVerdictOptions verdict;
  // Worker threads over strokes (0 = hardware concurrency).
  int threads = 0;

  // Each stage's tuned numbers (calibration/extraction/extraction_options.h).
  PatchOptions patch;
  BodyOptions body;
  ReferenceOptions reference;
  LevelOptions levels;
  DarkRegionOptions dark;
  RayOptions rays;
  OutlineOptions outline;
  TipOptions tip;
  CheckOptions checks;

  void Check() const;
};

struct FootprintExtraction {
  int stroke = -1;
  bool found = false;
  // Footprint frame, origin at the measured dwell position; NaN if !found.
  FootprintVertices vertices{};
  // The sub-pixel outline (closed polygon), same frame.
  std::vector<Point2> outline;
  std::uint32_t flags = 0;
  // Why each flag was raised, in words and figures ("" if none).
  std::string why;
  double quality = 0.0;
  // Measured dwell position, sheet frame, mm, and its offset from the plan
  // along the stroke (v) and across it (u).
  double dwell_x_mm = 0.0;
  double dwell_y_mm = 0.0;
  double offset_along_mm = 0.0;
  double offset_across_mm = 0.0;
  // The stroke body's centre line across, from the plan, mm (an asymmetric
  // brush's offset from its tool path, or a misplaced stroke).
  double body_centre_offset_mm = 0.0;
  // u origin from the reference line's near end (NaN if not found), plan frame, mm.
  double reference_end_offset_across_mm = 0.0;
  // The reference line's centre along the stroke from the stroke's dwell
  // position, mm (with origin_from_stroke: the check along; NaN if not found).
  double reference_along_mm = 0.0;
  // (body - footprint) / the pixel noise.
  double contrast_snr = 0.0;
  // Fraction of outline points whose edge was located.
  double edge_fraction = 0.0;
  // RMS distance of an outline point from the midpoint of its second
  // neighbours, mm (a smooth outline: a few thousandths).
  double outline_roughness_mm = 0.0;
  // Mean 10-90 % edge width, mm.
  double edge_width_mm = 0.0;
  // The tip's standard error along the footprint's axis from the model that
  // placed it (the fit of the tip's pixels, with tip.fit_to_pixels, or the
  // refinement), mm; NaN where neither did.
  double tip_se_mm = std::numeric_limits<double>::quiet_NaN();
  // The tip's pixels' RMS residual about the blurred wedge fitted to them,
  // over their noise (1: explained as well as the noise allows); NaN where
  // no fit placed the tip.
  double tip_misfit = std::numeric_limits<double>::quiet_NaN();
  // How far behind the tip the ink along its axis goes on, mm (< 0: the
  // tip lies behind where it ends), and that end's standard error, mm
  // (extraction/tip_ink.h); NaN where not measured.
  double tip_ink_beyond_mm = std::numeric_limits<double>::quiet_NaN();
  double tip_ink_se_mm = std::numeric_limits<double>::quiet_NaN();
};

// Where an extraction's time went: CPU time of each part, summed over the
// strokes and the worker threads (so with two threads busy the parts add up
// to about twice the wall time), s.
struct ExtractionTiming {
  // Resampling each stroke's patch from the photo, lighting, smoothing.
  double patches_cpu_s = 0.0;
  // The stages from the stroke body to the checks, the refinement apart.
  double stages_cpu_s = 0.0;
  // The model-based refinement of outlines flagged irregular_outline.
  double refinement_cpu_s = 0.0;
  // Strokes whose outline was refined (kept or not).
  int refined = 0;
  int threads = 0;
  double wall_s = 0.0;
  // Each worker's CPU time over its strokes, s: how evenly the strokes
  // were shared out.
  std::vector<double> worker_cpu_s;

  // "2 threads, wall 0.61 s; CPU: patches 0.20 s, stages 0.85 s,
  // refinement 0.12 s (3 strokes); per thread 0.59, 0.58 s"
  std::string BriefReport() const;
};

// Extracts every stroke of `strokes` (all on the photographed sheet).
// `reference_offset_mm` and `reference_length_mm` come from the plan's
// layout. Never throws for a bad photo: what cannot be found is flagged.
// The results are in the order of `strokes` whatever the threads; `timing`
// (optional) receives where the time went.
std::vector<FootprintExtraction> ExtractFootprints(const Image8& gray,
                                                   const SheetHomography& homography,
                                                   const std::vector<PlannedStroke>& strokes,
                                                   double reference_offset_mm,
                                                   double reference_length_mm,
                                                   const ExtractionOptions& options = {},
                                                   ExtractionTiming* timing = nullptr);

// "47/50 found, 46 unflagged, median quality 0.93"
std::string ExtractionBriefReport(const std::vector<FootprintExtraction>& extractions);

}  // namespace brushlab
