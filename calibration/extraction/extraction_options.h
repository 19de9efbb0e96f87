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

// Stroke body: segmentation, sides and blur (extraction/stroke_body.h).
struct BodyOptions {
  // Otsu's ink threshold at most, reflectance: on a patch of faint ink
  // Otsu can split the paper's own shades.
  double max_ink_threshold = 0.8;
  // The corridor whose ink component is the stroke: half its width, mm
  // (on the body of any brush's stroke); from this far after the stroke's
  // start, mm (past the touch-down), to this fraction of its length before
  // the dwell point (behind any footprint).
  double corridor_half_width_mm = 2.0;
  double corridor_start_mm = 3.0;
  double corridor_end_fraction = 0.4;
  // Fewest ink pixels on the corridor for a stroke (a speck is not one).
  int min_corridor_pixels = 20;
  // The neck cut: the walk along the body starts this fraction of the
  // stroke's length before the dwell point (ahead of the ramp); the front
  // begins where the width falls under this fraction of the widest;
  // widths within max(tolerance_px, tolerance x the narrowest) of the
  // narrowest are the neck (the cut's row jitters by a pixel or two).
  double neck_start_fraction = 0.5;
  double neck_narrowing = 0.5;
  double neck_tolerance_px = 2.0;
  double neck_tolerance = 0.25;
  // The body's sides: on rows from this fraction of the stroke's length
  // before the dwell point (the full-pressure part), to this far behind
  // it, mm (clear of the footprint's widest part), every this many rows.
  double sides_start_fraction = 0.6;
  double sides_end_mm = 2.0;
  int sides_row_step_px = 2;
  // A row's hint, the darkest body pixel, within this of the planned
  // centre, mm (a misplaced stroke is still found).
  double hint_half_width_mm = 3.0;
  // A run is ink when its darkest pixel is under this fraction of paper
  // (clearly darker: its half-way crossings are then well defined).
  double max_ink_reflectance = 0.75;
  // The levels either side of a side edge are read this far from it, mm:
  // beyond the blur of any photo that is not out of focus.
  double side_level_depth_mm = 0.35;
  // Fewest rows with both sides for a body (its centre line and sides
  // are medians and fits over them).
  int min_side_rows = 10;
  // A row is at full width within tolerance x the median width plus
  // tolerance_px (the ramp at the start narrows it by far more).
  double full_width_tolerance = 0.05;
  double full_width_tolerance_px = 2.0;
  // Clear of the body's paper edges (the tip's step, another region's
  // surroundings): max(mm, blurs x hypot(blur, smoothing) + px), so that
  // the paper edges' own gradient does not count.
  double clear_of_edges_mm = 0.3;
  double clear_of_edges_blurs = 3.0;
  double clear_of_edges_px = 1.0;
  // The blur: steps fitted on profiles of max(mm, px) either side of a
  // side edge (several blurs), on up to blur_rows rows spread along the
  // sides, from this start, patch px; sigmas over max_blur_mm are not a
  // side's edge; the median of at least min_blur_fits.
  double blur_profile_half_mm = 0.6;
  int blur_profile_min_half_px = 6;
  int blur_rows = 24;
  double blur_start_px = 1.5;
  double max_blur_mm = 0.5;
  int min_blur_fits = 4;

  void Check() const;
};

// Reference line (extraction/reference_line.h).
struct ReferenceOptions {
  // Searched this far either side of the planned dwell point, mm (the
  // largest placement error along the stroke that is still found).
  double search_half_mm = 4.0;
  // This fraction of the line at each end is left out (its ends are
  // rounded by the brush).
  double end_skip = 0.25;
  // The level beside the line is read this far from its half-way
  // crossing, mm.
  double level_depth_mm = 0.6;
  // An ink run wider than this across the line is not the line, mm.
  double max_width_mm = 3.0;
  // Fewest columns whose crossings were found, of those in the middle part.
  double min_column_fraction = 0.5;
  // The near end is searched up to this far short of its planned place, mm.
  double end_search_mm = 2.0;

  void Check() const;
};

// Levels along the centre line (extraction/levels.h).
struct LevelOptions {
  // The body eroded by this, mm: its pixels clear of the paper edges' blur.
  double interior_erosion_mm = 0.3;
  // The band read about the centre line: half of it this fraction of the
  // body's width, at most band_max_mm (wide enough to average the noise,
  // narrow enough to stay inside a narrow footprint).
  double band_fraction = 0.15;
  double band_max_mm = 1.0;
  // Rows left out at the run's ends and about the tip: mm + blurs (the
  // edges' blur).
  double run_clearance_mm = 0.2;
  double run_clearance_blurs = 3.0;
  // Fewest rows in the run.
  int min_run_rows = 8;
  // The footprint's first level from this much of the run's front, mm.
  double front_level_mm = 0.5;
  // The body's first level: this percentile of the run, % (the lighter
  // part: most of the run is body).
  int body_start_percent = 75;
  // The tip's gradient is read on a band of this half-width, mm.
  double tip_band_half_mm = 0.1;
  // The strongest darkening must stand out of the gradient's noise by
  // this many sigmas; the tip is the first peak at least this fraction of
  // it, walking back from the front.
  double tip_step_min_snr = 4.0;
  double tip_step_peak_fraction = 0.5;
  // Fewest pixels for the body's and the footprint's levels (the
  // footprint's run is short on a small footprint).
  int min_body_pixels = 20;
  int min_dwell_pixels = 4;
  // The breakpoint's sides at least max(rows, mm) long.
  int breakpoint_min_rows = 4;
  double breakpoint_min_mm = 0.5;
  // Fewest pixels for the pixel noise (else the body's spread).
  int min_noise_pixels = 20;

  void Check() const;
};

// Dark region and other footprint-like regions (extraction/dark_region.h).
struct DarkRegionOptions {
  // Edges bounding the region: gradient over this fraction of a blurred
  // step's peak as deep as the footprint's.
  double edge_gradient_fraction = 0.5;
  // The noise's edges: over this many of the gradient's own noise (each
  // component's sigma, measured on the body's inside; the magnitude on
  // flat noisy ink is Rayleigh, over k sigmas with probability
  // exp(-k^2 / 2), 0.2 % at 3.5). Where half the step's peak lies under
  // them, the edges it keeps are the noise's too and may cut the region
  // into pieces: where they cut it to under half of what the edges over
  // the noise bound, these bound it instead; and another region's ring
  // counts only edges over the noise. 0: the step's edges alone.
  double edge_noise_sigmas = 3.5;
  // Dark: under the body's level by this fraction of the step (lenient:
  // the edges, not the level, bound the region).
  double threshold_fraction = 0.2;
  // The region reaches at most mm + fraction x (front - tip) behind the
  // centre line's tip (a loose guard: the edges bound it).
  double behind_tip_mm = 2.0;
  double behind_tip_fraction = 0.3;
  // The smallest footprint region, mm^2.
  double min_area_mm2 = 0.25;
  // Another region looks like a footprint when: its area over this
  // fraction of the footprint's and over min_area_mm2 (not a speck)...
  double other_min_area_fraction = 0.25;
  double other_min_area_mm2 = 2.0;
  // ...its area this fraction of its convex hull's (solid, not mottled)...
  double other_min_solidity = 0.8;
  // ...its mean darker than the body by this fraction of the step...
  double other_min_darkness = 0.5;
  // ...this fraction of its ring on the body is strong edge...
  double other_min_edge_ring = 0.5;
  // ...and the body between near_mm and far_mm around it is lighter by
  // this fraction of the step (a step down, not a slope of uneven ink).
  double other_step_near_mm = 0.2;
  double other_step_far_mm = 0.5;
  double other_min_step = 0.6;

  void Check() const;
};

// The back along rays (extraction/back_rays.h).
struct RayOptions {
  // The widest part: the first row from the front whose width is within
  // max(px, fraction x the body's width) of the body's.
  double widest_tolerance_px = 2.0;
  double widest_tolerance = 0.03;
  // Each step is read as the difference of two windows this long, mm.
  double window_mm = 0.3;
  // Rays over the half-turn behind the widest part (1 degree apart).
  int count = 181;
  // Rays reach max(widths x the body's width, mm) (the longest footprint).
  double reach_widths = 3.0;
  double reach_mm = 3.0;
  // Steps nearer the centre than this fraction of the body's width are
  // not the back (the footprint's front part).
  double min_radius_widths = 0.15;
  // Ray samples count when clear of the body's edges by blurs x blur + px.
  double clearance_blurs = 3.0;
  double clearance_px = 1.0;
  // The back moves at most this far from one ray to the next, mm, and
  // each pixel of change costs this many pixel noises (one smooth curve).
  double max_jump_mm = 0.6;
  double smoothness = 0.05;
  // Its mean step on the middle rays at least this many noises of a step.
  double min_back_snr = 4.0;
  // The dark region reaches at most max(mm, blurs x blur) behind the back
  // the rays found (a blurred step's region by level runs on past its
  // middle by about a blur; the outline's edges, not the region, place it).
  double region_margin_mm = 0.2;
  double region_margin_blurs = 2.0;

  void Check() const;
};

// The outline (extraction/outline.h).
struct OutlineOptions {
  // Hull points this far apart, mm; the normal from the hull's direction
  // over this far either side, mm (a corner turns it over a few points).
  double spacing_mm = 0.06;
  double normal_span_mm = 0.15;
  // The profile along a normal: samples this far apart, px; reaching
  // max(mm, blurs) either side (the levels on both sides).
  double profile_step_px = 0.5;
  double profile_reach_mm = 0.5;
  double profile_reach_blurs = 5.0;
  // The edge is searched within min(fraction x the reach, max(px,
  // blurs)) of the profile's middle, re-centred up to this many times.
  double search_reach_fraction = 0.6;
  double search_px = 4.0;
  double search_blurs = 3.0;
  int recentring_passes = 4;
  // The dark region stops short of the footprint's strong edges (up to
  // ~0.75 mm at the front): an edge further than this from it is not
  // the footprint's, mm.
  double max_edge_offset_mm = 1.0;
  // The fit explains the profile: rms at most noises x the body's noise
  // plus extra (the model's own misfit), reflectance.
  double max_rms_noises = 3.0;
  double max_rms_extra = 0.02;
  // Its step at least this fraction of the footprint's.
  double min_step_fraction = 0.5;
  // Paper lies beyond this fraction of the way from the body's level to 1.
  double paper_fraction = 0.5;
  // A band of body at least this many blurs wide shows its level.
  double min_band_blurs = 3.0;
  // Where the band of body beside the footprint is narrower than that
  // (behind the widest part, where the footprint's side leaves the body's
  // tangentially), its profile does not show the footprint's own step:
  // the fit matches the band's darkness, and an error in the body's level
  // or side moves the edge by several times itself, mostly out onto the
  // body's side. Those points are bridged by the cubic through the
  // measured outline either side (BridgeUnresolved). Off by default: on
  // the benchmark's families it lowers the outward bias there (paper,
  // camera, soft), but one more footprint goes out silently wrong (mixed)
  // and the fitted model's sideways offset, from vertices 3 and 7, moves
  // (misplaced seed 13 within 0.035 mm of the brush's instead of 0.011).
  bool bridge_narrow_bands = false;
  // The refit along the gradient: where it turns from the hull's normal by
  // more than min_turn_deg (less is noise) and its cosine is at least
  // this (a turn over 60 degrees is another edge's); kept if the edge
  // moved at most max_refit_move_mm.
  double refit_min_turn_deg = 3.0;
  double refit_max_turn_cosine = 0.5;
  double max_refit_move_mm = 1.0;
  // A side's body level from at least this many wide-band fits.
  int min_side_level_fits = 3;
  // Fewest outline points (the construction and the tip's sides need them).
  int min_points = 16;
  // The tip's zone, left to the tip model: max(mm, blurs) from the
  // rearmost point.
  double tip_zone_mm = 0.3;
  double tip_zone_blurs = 4.0;
  // A footprint with edges on less than this fraction is a guess.
  double doubt_edge_fraction = 0.5;
  // A spike: a point further than spacings x the typical spacing + mm
  // from both neighbours, which are closer than this fraction of that.
  double spike_spacings = 3.0;
  double spike_mm = 0.05;
  double spike_return_fraction = 0.5;
  // Points off the outline: further from their second neighbours'
  // midpoint than max(mm, sigmas x the outline's robust deviation), up to
  // this many passes.
  int off_point_passes = 3;
  double off_point_min_mm = 0.03;
  double off_point_sigmas = 4.0;
  // A gap longer than this many max_outline_gap_mm is flagged whatever
  // its chord; one whose chord may lie more than doubt_gap_sag_mm off
  // makes the footprint a guess, mm.
  double max_gap_multiple = 4.0;
  double doubt_gap_sag_mm = 0.2;
  // A notch is a split tip's when its hull bridge faces the tip (-v)
  // within this, deg: the prongs part about the footprint's axis, tilted by
  // a bent tip; two footprints overlapping along the path notch their sides
  // (bridges facing +-u, 90 deg off), across it their front too.
  double split_notch_max_tilt_deg = 45.0;

  void Check() const;
};

// The tip and the bottom (extraction/tip.h).
// The tip's fit to its pixels (extraction/tip_fit.h).
struct TipFitOptions {
  // Levenberg-Marquardt iterations at most, and the largest change of a
  // side or the cut at which it stops, mm.
  int max_iterations = 20;
  double convergence_mm = 0.0005;
  // The wedge's rows this many blur sigmas apart along v: a Gaussian
  // sampled every half sigma sums to its integral (the cut's row is
  // taken in part, so the model stays continuous in the cut).
  double row_step_blurs = 0.5;
  // A Gaussian's reach, sigmas: beyond it its weight is negligible.
  double support_blurs = 4.0;
  // Residuals beyond this many robust sigmas count linearly (Huber): a
  // fibre or a blot does not pull the sides.
  double huber_sigmas = 2.0;
  // A split tip's prongs' exponents (split_tip_fit.h) are kept within
  // these: 0.2 is a flat, cut end (a hundredth of a millimetre from its
  // end two fifths as wide as a millimetre on), below it the blurred
  // pixels change no more; 1 a wedge, the sharpest end a brush's hairs
  // make, beyond it a needle whose last part is too thin for any blurred
  // pixel to place (on drawn split tips the fit ran out along one, its end
  // 0.24 mm off).
  double prong_min_exponent = 0.2;
  double prong_max_exponent = 1.0;

  void Check() const;
};

// A split tip's two prongs (extraction/tip_prongs.h).
struct TipProngOptions {
  // A notch facing the tip parts two prongs where it is deeper, seen from
  // the shallower prong's end, than this many edge standard errors (the
  // traced outline's own noise: a rounded tip's noise leaves dips of one or
  // two) plus this many blur sigmas (a notch the blur fills less than that
  // deep is no notch the outline resolves).
  double notch_sigmas = 3.0;
  double notch_blurs = 1.0;
  // The prongs are looked for in the outline's back, up to this fraction of
  // the way from the rearmost point to the foremost (a split tip's notch
  // is at most 0.4 of the contact's length; two footprints overlapping
  // notch the sides further ahead).
  double back_fraction = 0.5;
  // The prongs' ends are told apart when the rear one leads by more than
  // this many standard errors of their difference (two edge standard
  // errors, independent) plus this many blur sigmas (prongs of different
  // widths are rounded by the blur differently, by a part of a sigma).
  double lead_sigmas = 3.0;
  double lead_blurs = 0.5;
  // Prongs whose ends are not told apart are flagged when they lie further
  // apart than this, mm: vertex 1 may be either, and so wrong by that much
  // (the p95 of 0.12 mm is the vertices' tolerance).
  double ambiguous_apart_mm = 0.12;

  void Check() const;
};

// The ink along the tip's axis, behind and ahead of the tip
// (extraction/tip_ink.h).
struct TipInkOptions {
  // Measure it, and flag a tip the ink goes on behind. Off: on the
  // virtual robot's soft photos (tune split, one photo) it flagged 13
  // accurate footprints (under 0.3 mm) for ink 0.4-1.3 mm behind the tip
  // and none over 0.5 mm: the ink's uneven density (~4 %, over ~1.7 mm)
  // beside the tip, summed across the band, weighs as much as a faint
  // tip's last millimetre; the rows' misfit (3-8 noises) says so.
  bool enabled = false;
  // Rows from mm + blurs behind the tip (a continuation the outline did not
  // reach, ~0.5-0.9 mm on soft photos, and the blur's reach beyond it)...
  double behind_mm = 1.0;
  double behind_blurs = 4.0;
  // ...to where the footprint is max_width_mm wide, at least ahead_min_mm
  // and at most ahead_max_mm ahead of it (the width profile's slope and
  // curvature need rows where the wedge is clear; a narrow band keeps the
  // noise of the sum low).
  double ahead_min_mm = 0.5;
  double ahead_max_mm = 1.0;
  double max_width_mm = 0.8;
  // The band summed across the axis: half the footprint's width (behind
  // the tip, its width just ahead of it) plus blurs x the blur + mm (the
  // blurred ink's reach: 2.5 sigma leave 0.6 % of it out each side).
  double band_blurs = 2.5;
  double band_mm = 0.05;
  // The background beside the band: from blurs beyond it (clear of the
  // blurred ink's last tail), this wide each side, mm; each side's level
  // per row, averaged over rows within smoothing_mm (the ink's unevenness
  // varies over longer distances, a row's noise does not).
  double background_gap_blurs = 1.0;
  double background_mm = 0.2;
  double background_smoothing_mm = 0.2;
  // Pixels clear of the body's paper edges by blurs x blur + px (the
  // paper's step is 0.6 % of itself 2.5 sigma inside: under the noise).
  double clearance_blurs = 2.5;
  double clearance_px = 1.0;
  // The axis's slope behind the tip at most (tan 15 deg, as
  // TipOptions::axis_slope).
  double axis_slope = 0.27;
  // Apexes tried from the rows' back to this far ahead of the tip, mm, on
  // a grid this fine, patch px.
  double apex_ahead_mm = 0.5;
  double apex_step_px = 0.25;
  // Fewest rows fitted (four parameters and their noise).
  int min_rows = 12;
  // A cut is taken over the sharp apex where it fits better by more than
  // this many residual variances per blur length (2 sigma for one
  // parameter, as TipOptions::apex_variances).
  double cut_variances = 4.0;
  // Flagged where the ink goes on behind the tip by more than this, mm
  // (half of what a footprint may be off before it is wrong, 0.5 mm: the
  // tip's error moves the 1/4, 1/2, 3/4 lines too), and by more than this
  // many standard errors (2: one-sided, 2.3 % of accurate tips at most).
  double max_beyond_tip_mm = 0.25;
  double beyond_tip_ses = 2.0;

  void Check() const;
};

struct TipOptions {
  // The sides are fitted from this many blurs ahead of the rounded tip
  // (beyond the rounding), over max(mm, fraction x the footprint's
  // length); their start moves forward by up to this fraction of that
  // until the wedge is this many blurs wide.
  double rounding_blurs = 3.0;
  double sides_span_mm = 1.2;
  double sides_span_fraction = 0.4;
  double sides_max_shift_fraction = 0.5;
  double sides_min_width_blurs = 5.0;
  // The region's rows are this far apart, px.
  double row_step_px = 0.25;
  // They start blurs + mm behind the tip (the blur's reach beyond the
  // window).
  double rows_below_blurs = 6.0;
  double rows_below_mm = 0.3;
  // The window of pixels compared: from blurs + mm behind the tip to mm
  // beyond the sides' start, and blurs + mm either side of them.
  double window_below_blurs = 4.0;
  double window_below_mm = 0.2;
  double window_above_mm = 0.1;
  double window_side_blurs = 3.0;
  double window_side_mm = 0.1;
  // Pixels clear of the body's edges by blurs x blur + px.
  double clearance_blurs = 3.0;
  double clearance_px = 1.0;
  // Fewest pixels in the window.
  int min_pixels = 30;
  // Cuts are tried up to this many blurs ahead of the rounded tip.
  double cut_ahead_blurs = 2.0;
  // Where the tip's pixels do not place it (TipEstimate::unseen: the sides
  // meet at or ahead of the outline's tip, or a cut where the wedge is
  // narrower than sides_min_width_blurs blurs), its standard error holds
  // the sides' extrapolation to where they meet, the tip is flagged over
  // max_apex_se_mm, and a narrow cut's apex is taken halfway to where the
  // sides meet. Off: as before.
  bool unseen_tips = true;
  // The apex is taken unless the best cut fits better by more than this
  // many residual variances per blur area (2 sigma for one parameter).
  double apex_variances = 4.0;
  // A cut further ahead of the outline's own tip than this is flagged, mm.
  double cut_ahead_flag_mm = 0.1;
  // The apex counts when it lies aside of the outline's tip by at most
  // blurs + slope x its distance behind + mm (the axis tilted 15 degrees
  // at most: tan 15 = 0.27).
  double axis_blurs = 2.0;
  double axis_slope = 0.27;
  double axis_mm = 0.05;
  // A back is flat across the wedge (the tip no point: flagged) where the
  // sides, at the outline's tip, are wider apart than this many blurs (a
  // sharp tip's rounding leaves them 1-3 blurs apart) and the tip lies
  // aside of their middle by more than this fraction of that width (a
  // round end's extreme point lies near the middle, a flat back's anywhere
  // along it).
  double flat_back_min_width_blurs = 4.0;
  double flat_back_min_aside = 0.25;
  // The bottom's parabola: on the front's points within max(mm, a blur)
  // of the highest, at least this many, its top at most this fraction of
  // max(the footprint's length, mm) aside of the highest point.
  double bottom_depth_mm = 0.04;
  int bottom_min_points = 5;
  double bottom_max_shift_fraction = 0.5;
  double bottom_min_length_mm = 0.1;
  // Place the tip by the fit of its pixels (tip_fit.h), and flag it by
  // the fit's standard error. Off: on the virtual robot's soft photos it
  // placed the tips no better than the cut along the outline's sides
  // (median |error along v| 0.088 against 0.081 mm, soft family, 3 photos
  // a split), their tips not a blurred uniform wedge.
  bool fit_to_pixels = false;
  // The window reaches this fraction
  // of the sides' span beyond their start (the sides' slopes are fitted
  // too and need the pixels where they are clear of each other's blur).
  double fit_window_span_fraction = 0.5;
  TipFitOptions fit;
  // With fit_to_pixels, the tip is flagged irregular_outline where its
  // pixels do not place it: the apex's standard error along the axis over
  // this, mm (three of them stay within a vertex's tolerance of 0.3 mm: an
  // unflagged tip must be trustworthy).
  double max_apex_se_mm = 0.1;
  // The whole split tip's model (split_tip_fit.h) places vertex 1 only
  // where its two prongs explain their edges about as well as the pixels
  // explain themselves where the model is flat (misfit at most this; drawn
  // sharp and blunt split tips fit within 1.5, wedges fitted to blunt
  // prongs leave 2 or more and misplace their end by more than its
  // standard error says).
  double split_tip_max_misfit = 1.5;
  // The ink along the tip's axis.
  TipInkOptions ink;
  // A split tip's prongs.
  TipProngOptions prongs;

  void Check() const;
};

// The final checks and the quality (extraction/checks.h).
struct CheckOptions {
  // The footprint at its 1/4 line at most this fraction of the body's width.
  double max_quarter_width = 0.95;
  // Its tip aside of its bottom by at most this fraction of its width.
  double max_tip_aside = 0.3;
  // A split tip's notch (OutlineOptions::split_notch_max_tilt_deg) is
  // accepted where the tip's standard error along its axis is at most
  // this, mm (a vertex's tolerance); a notch behind a tip that is not
  // placed is flagged multiple_footprints.
  double split_tip_max_se_mm = 0.3;
  // Another footprint-like region is flagged when the footprint covers
  // less than this fraction of it.
  double other_max_overlap = 0.2;
  // The tip within this of the rays' back, mm (beyond doubt_tip_mm a
  // guess), and of the centre line's step, mm.
  double tip_rays_tolerance_mm = 0.3;
  double doubt_tip_mm = 1.0;
  double tip_line_tolerance_mm = 0.3;
  // The bottom within this of the body's front end, mm (beyond
  // doubt_bottom_mm a guess).
  double bottom_tolerance_mm = 0.2;
  double doubt_bottom_mm = 1.0;
  // Quality: full marks for contrast at this fraction of max_edge_se_mm;
  // the agreement with the plan weighs this much.
  double quality_contrast_fraction = 0.5;
  double quality_plan_weight = 0.5;

  void Check() const;
};

}  // namespace brushlab
