#pragma once

// Options of the model-based refinement of a footprint's outline
// (calibration/extraction/footprint_refinement.h), apart from it so that
// ExtractionOptions can hold them without OpenCV's headers.

namespace brushlab {

struct RefinementOptions {
  // Spacing of the displacement's knots along the outline, mm; at least 1.5
  // blur sigmas (detail finer than the blur is not in the pixels).
  double knot_spacing_mm = 0.25;
  // Most knots on one outline (bounds the work on a long footprint).
  int max_knots = 192;
  // Half-width of the band of pixels around the outline that the model is
  // fitted to, mm, and at least this many blur sigmas: it must hold both
  // levels beside each edge and the halo's tail.
  double band_mm = 0.5;
  double band_blur_sigmas = 5.0;
  // Prior standard deviation of the displacement's second difference
  // between neighbouring knots, mm (a footprint's outline bends smoothly).
  double smoothness_mm = 0.005;
  // Prior standard deviation of the body sides' shifts from their measured
  // lines, mm (they are measured well on the body behind).
  double side_shift_sd_mm = 0.1;
  // Levenberg-Marquardt iterations at most, and the largest displacement
  // change at which it stops, mm.
  int max_iterations = 15;
  double convergence_mm = 0.0005;
  // Residuals beyond this many robust sigmas count linearly (Huber).
  double huber_sigmas = 2.0;
  // Scale over which the inks' levels are taken as constant, mm: the ink's
  // slow unevenness and the paper's texture vary over longer distances, an
  // edge's blur over far shorter ones.
  double level_scale_mm = 0.8;
  // Fit a halo of feathered ink beyond the stroke's ink; its length scale
  // to start from, mm.
  bool fit_halo = true;
  double initial_halo_mm = 0.15;
  // Smallest blur sigma the model may take, patch px (a sharp photo is
  // still sampled through its pixels and the resampling).
  double min_blur_px = 0.35;

  void Check() const;
};

// What counts as explained in a refined outline (JudgeRefinement).
struct RefinementVerdictOptions {
  // An outline point is explained where its local misfit (RMS residual over
  // the fit's robust scale) is under this: the model accounts for its
  // pixels about as well as for the rest (residuals correlated over the
  // blur make a local RMS of ~1.5 common where nothing is wrong).
  double max_misfit = 2.5;
  // And its standard error along its normal under this, mm.
  double max_normal_se_mm = 0.035;
  // The model explains the whole outline where at least this share of it
  // is explained and no stretch longer than `max_unexplained_mm` is not
  // (a stretch about as long as a vertex's neighbourhood on a small
  // footprint could move a vertex).
  double min_explained_fraction = 0.9;
  double max_unexplained_mm = 0.3;
  // And its tip explained on its own: the tip's misfit under `max_misfit`
  // and its standard error along its normal under this, mm (a share of the
  // outline's length does not judge the one point vertex 1 is; as
  // TipOptions::max_apex_se_mm).
  double max_tip_se_mm = 0.1;
  void Check() const;
};

}  // namespace brushlab
