#pragma once

// Model-based refinement of a footprint's outline: the outline, the levels,
// the blur and a halo of feathered ink fitted to the patch's pixels at once,
// so that the edges come out right from sharp photos to soft ones, and the
// footprint's quality comes from how well it explains its pixels.
//
// The model. Near the footprint the patch shows three inks, blurred by the
// camera (one Gaussian, its sigma per patch axis, a common scale fitted):
//
//   R(x) = c_p (1 - B*1_I) + c_b(x) (B*1_I - B*1_F) + c_f(x) B*1_F - h B*E
//
// F is the footprint (its outline is what is fitted), I = F u S the
// stroke's ink, S the stroke body behind the footprint's widest row (the band
// between the body's two straight sides: the footprints swept before the
// dwell), B* the blur, c_p, c_b and c_f the paper's, the body's and the
// footprint's levels (local fields taken from the pixels well inside each,
// over ~`level_scale_mm`, plus a fitted offset each: the ink's unevenness and
// the paper's texture do not bend the edges), and E a halo of ink
// feathered into the paper, exp(-distance from I / lambda) beyond I (h and
// lambda fitted; h = 0 is no halo). A pixel's reflectance is the patch's
// (lighting divided out); every level is fitted, none assumed.
//
// The outline moves along its initial normals by a displacement interpolated
// linearly between knots every `knot_spacing_mm` (knot 0 at the tip, which
// moves along its bisector); a prior on the displacement's second difference
// keeps it smooth where the pixels say little (not at the tip: a corner).
// The body's two sides may shift (a prior keeps them near their measured
// lines). All parameters are fitted together by Levenberg-Marquardt on the
// Huber-weighted residuals of the pixels in a band around the outline (a
// blot, a fibre or mottled ink does not pull the fit). The outline's
// Jacobian is the region's shape derivative: the blur kernel integrated
// along the boundary, weighted by the step across it; the blur's by a finite
// difference.
//
// What it gives besides the outline: each outline point's standard error
// along its normal (from the fit's covariance, the residuals' scale and
// their correlation over a photo pixel), and each point's local misfit (the
// RMS residual of the pixels nearest it over the fit's robust scale: a model
// that does not explain the pixels there, e.g. another ink, a split tip or a
// wrong side).
//
// Frame: patch pixels, column = u, row = v (rows go up in v: the footprint's
// tip trails at the smallest row), pixel centres at integers.

#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/refinement_options.h"

namespace brushlab {

// A straight side of the stroke body in the patch: column = at0 + slope * row.
struct BodySide {
  double at0 = 0.0;
  double slope = 0.0;
  double ColumnAt(double row) const { return at0 + slope * row; }
};

struct RefinementProblem {
  // The patch's reflectance (CV_32F, lighting divided out: paper ~ 1).
  cv::Mat reflectance;
  // CV_8U, non-zero where a pixel may be used (not another stroke's ink or
  // its reference line); empty: every pixel.
  cv::Mat usable;
  // Patch resolution, px/mm.
  double px_per_mm = 16.0;
  // The outline to start from (closed polygon, patch px) and the index of
  // its tip (the point that moves along its bisector).
  std::vector<cv::Point2d> outline;
  std::size_t tip = 0;
  // The body's sides behind the footprint (has_body false: the stroke is
  // the footprint alone).
  bool has_body = true;
  BodySide left, right;
  // Gaussian blur sigma along the patch's columns and rows, patch px.
  double blur_col_px = 1.0;
  double blur_row_px = 1.0;
  // Photo pixels per patch pixel, linear (< 1 when the patch samples the
  // photo more finely): neighbouring patch pixels then share noise.
  double photo_px_per_patch_px = 1.0;
};

struct RefinementResult {
  bool ok = false;
  // Why not, in words, when !ok.
  std::string failure;
  // The fitted outline (closed, patch px), starting at the tip.
  std::vector<cv::Point2d> outline;
  // Per outline point: standard error along its normal, patch px, and the
  // local misfit (RMS residual of the pixels nearest it / the robust scale).
  std::vector<double> normal_se_px;
  std::vector<double> misfit;
  // Fitted blur over the given one.
  double blur_scale = 1.0;
  // Levels at the footprint's centre: paper, body, footprint (reflectance).
  double paper_level = 1.0;
  double body_level = 0.0;
  double footprint_level = 0.0;
  // Halo: its darkening at the ink's edge and its length scale, mm.
  double halo_amplitude = 0.0;
  double halo_length_mm = 0.0;
  // Robust RMS of the residuals (reflectance).
  double residual_scale = 0.0;
  // Body sides' fitted shifts, patch px.
  double left_shift_px = 0.0;
  double right_shift_px = 0.0;
  int iterations = 0;
  // Largest displacement of the outline from the one given, patch px.
  double moved_max_px = 0.0;
  int pixels = 0;
};

// Refines `problem.outline`. Never throws for bad pixels: a fit that cannot
// be made says why in `failure`.
RefinementResult RefineFootprintOutline(const RefinementProblem& problem,
                                        const RefinementOptions& options = {});

// How well a refined outline explains its pixels, all round.
struct RefinementVerdict {
  // Share of the outline's length explained, in [0, 1].
  double explained_fraction = 0.0;
  // Longest stretch of outline not explained, mm.
  double longest_unexplained_mm = 0.0;
  // Median standard error along the normal, mm, and the largest misfit.
  double median_normal_se_mm = 0.0;
  double max_misfit = 0.0;
  // The tip's (the outline's first point's) standard error along its
  // normal, mm, and its local misfit.
  double tip_normal_se_mm = 0.0;
  double tip_misfit = 0.0;
  // The tip explained on its own, and the whole outline with it
  // (RefinementVerdictOptions).
  bool explains_tip = false;
  bool explains_outline = false;
  // "explains 97 % of the outline (longest stretch not explained 0.3 mm,
  // median standard error 0.008 mm)"
  std::string BriefReport() const;
};

RefinementVerdict JudgeRefinement(const RefinementResult& result, double px_per_mm,
                                  const RefinementVerdictOptions& options = {});

}  // namespace brushlab
