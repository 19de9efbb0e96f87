#include "calibration/extraction/extraction_options.h"

#include "datasets/error.h"

namespace brushlab {
namespace {

// Throws naming the option and the constraint it violates.
void Require(bool ok, const std::string& option, const std::string& constraint) {
  if (!ok) throw Error("ExtractionOptions: " + option + " must be " + constraint);
}
void Positive(double x, const std::string& option) { Require(x > 0, option, "> 0"); }
void NonNegative(double x, const std::string& option) { Require(x >= 0, option, ">= 0"); }
// In (0, 1].
void Fraction(double x, const std::string& option) { Require(x > 0 && x <= 1, option, "in (0, 1]"); }
void AtLeast(int x, int least, const std::string& option) {
  Require(x >= least, option, ">= " + std::to_string(least));
}

}  // namespace

void PatchOptions::Check() const {
  NonNegative(reference_margin_mm, "patch.reference_margin_mm");
  NonNegative(start_margin_mm, "patch.start_margin_mm");
  Require(lighting_start_percent >= 0 && lighting_start_percent < 100, "patch.lighting_start_percent",
          "in [0, 100)");
  Require(lighting_inlier_band > 0 && lighting_inlier_band < 1, "patch.lighting_inlier_band", "in (0, 1)");
  AtLeast(lighting_passes, 1, "patch.lighting_passes");
}

void BodyOptions::Check() const {
  Require(max_ink_threshold > 0 && max_ink_threshold < 1, "body.max_ink_threshold", "in (0, 1)");
  Positive(corridor_half_width_mm, "body.corridor_half_width_mm");
  NonNegative(corridor_start_mm, "body.corridor_start_mm");
  Fraction(corridor_end_fraction, "body.corridor_end_fraction");
  AtLeast(min_corridor_pixels, 1, "body.min_corridor_pixels");
  Fraction(neck_start_fraction, "body.neck_start_fraction");
  Require(neck_narrowing > 0 && neck_narrowing < 1, "body.neck_narrowing", "in (0, 1)");
  NonNegative(neck_tolerance_px, "body.neck_tolerance_px");
  NonNegative(neck_tolerance, "body.neck_tolerance");
  Fraction(sides_start_fraction, "body.sides_start_fraction");
  NonNegative(sides_end_mm, "body.sides_end_mm");
  AtLeast(sides_row_step_px, 1, "body.sides_row_step_px");
  Positive(hint_half_width_mm, "body.hint_half_width_mm");
  Require(max_ink_reflectance > 0 && max_ink_reflectance < 1, "body.max_ink_reflectance", "in (0, 1)");
  Positive(side_level_depth_mm, "body.side_level_depth_mm");
  AtLeast(min_side_rows, 2, "body.min_side_rows");
  NonNegative(full_width_tolerance, "body.full_width_tolerance");
  NonNegative(full_width_tolerance_px, "body.full_width_tolerance_px");
  NonNegative(clear_of_edges_mm, "body.clear_of_edges_mm");
  NonNegative(clear_of_edges_blurs, "body.clear_of_edges_blurs");
  NonNegative(clear_of_edges_px, "body.clear_of_edges_px");
  Positive(blur_profile_half_mm, "body.blur_profile_half_mm");
  AtLeast(blur_profile_min_half_px, 3, "body.blur_profile_min_half_px");
  AtLeast(blur_rows, 1, "body.blur_rows");
  Positive(blur_start_px, "body.blur_start_px");
  Positive(max_blur_mm, "body.max_blur_mm");
  AtLeast(min_blur_fits, 1, "body.min_blur_fits");
}

void ReferenceOptions::Check() const {
  Positive(search_half_mm, "reference.search_half_mm");
  Require(end_skip >= 0 && end_skip < 0.5, "reference.end_skip", "in [0, 0.5)");
  Positive(level_depth_mm, "reference.level_depth_mm");
  Positive(max_width_mm, "reference.max_width_mm");
  Fraction(min_column_fraction, "reference.min_column_fraction");
  Positive(end_search_mm, "reference.end_search_mm");
}

void LevelOptions::Check() const {
  Positive(interior_erosion_mm, "levels.interior_erosion_mm");
  Fraction(band_fraction, "levels.band_fraction");
  Positive(band_max_mm, "levels.band_max_mm");
  NonNegative(run_clearance_mm, "levels.run_clearance_mm");
  NonNegative(run_clearance_blurs, "levels.run_clearance_blurs");
  AtLeast(min_run_rows, 3, "levels.min_run_rows");
  Positive(front_level_mm, "levels.front_level_mm");
  Require(body_start_percent >= 0 && body_start_percent < 100, "levels.body_start_percent", "in [0, 100)");
  Positive(tip_band_half_mm, "levels.tip_band_half_mm");
  Positive(tip_step_min_snr, "levels.tip_step_min_snr");
  Fraction(tip_step_peak_fraction, "levels.tip_step_peak_fraction");
  AtLeast(min_body_pixels, 1, "levels.min_body_pixels");
  AtLeast(min_dwell_pixels, 1, "levels.min_dwell_pixels");
  AtLeast(breakpoint_min_rows, 1, "levels.breakpoint_min_rows");
  NonNegative(breakpoint_min_mm, "levels.breakpoint_min_mm");
  AtLeast(min_noise_pixels, 1, "levels.min_noise_pixels");
}

void DarkRegionOptions::Check() const {
  Positive(edge_gradient_fraction, "dark.edge_gradient_fraction");
  NonNegative(edge_noise_sigmas, "dark.edge_noise_sigmas");
  Require(threshold_fraction >= 0 && threshold_fraction < 1, "dark.threshold_fraction", "in [0, 1)");
  NonNegative(behind_tip_mm, "dark.behind_tip_mm");
  NonNegative(behind_tip_fraction, "dark.behind_tip_fraction");
  Positive(min_area_mm2, "dark.min_area_mm2");
  NonNegative(other_min_area_fraction, "dark.other_min_area_fraction");
  NonNegative(other_min_area_mm2, "dark.other_min_area_mm2");
  Fraction(other_min_solidity, "dark.other_min_solidity");
  Fraction(other_min_darkness, "dark.other_min_darkness");
  Fraction(other_min_edge_ring, "dark.other_min_edge_ring");
  Positive(other_step_near_mm, "dark.other_step_near_mm");
  Require(other_step_far_mm > other_step_near_mm, "dark.other_step_far_mm", "> dark.other_step_near_mm");
  Positive(other_min_step, "dark.other_min_step");
}

void RayOptions::Check() const {
  NonNegative(widest_tolerance_px, "rays.widest_tolerance_px");
  NonNegative(widest_tolerance, "rays.widest_tolerance");
  Positive(window_mm, "rays.window_mm");
  AtLeast(count, 5, "rays.count");
  Positive(reach_widths, "rays.reach_widths");
  Positive(reach_mm, "rays.reach_mm");
  NonNegative(min_radius_widths, "rays.min_radius_widths");
  NonNegative(clearance_blurs, "rays.clearance_blurs");
  NonNegative(clearance_px, "rays.clearance_px");
  Positive(max_jump_mm, "rays.max_jump_mm");
  NonNegative(smoothness, "rays.smoothness");
  Positive(min_back_snr, "rays.min_back_snr");
  NonNegative(region_margin_mm, "rays.region_margin_mm");
  NonNegative(region_margin_blurs, "rays.region_margin_blurs");
}

void OutlineOptions::Check() const {
  Positive(spacing_mm, "outline.spacing_mm");
  Positive(normal_span_mm, "outline.normal_span_mm");
  Positive(profile_step_px, "outline.profile_step_px");
  Positive(profile_reach_mm, "outline.profile_reach_mm");
  Positive(profile_reach_blurs, "outline.profile_reach_blurs");
  Fraction(search_reach_fraction, "outline.search_reach_fraction");
  Positive(search_px, "outline.search_px");
  Positive(search_blurs, "outline.search_blurs");
  AtLeast(recentring_passes, 1, "outline.recentring_passes");
  Positive(max_edge_offset_mm, "outline.max_edge_offset_mm");
  Positive(max_rms_noises, "outline.max_rms_noises");
  NonNegative(max_rms_extra, "outline.max_rms_extra");
  Fraction(min_step_fraction, "outline.min_step_fraction");
  Require(paper_fraction > 0 && paper_fraction < 1, "outline.paper_fraction", "in (0, 1)");
  Positive(min_band_blurs, "outline.min_band_blurs");
  Require(refit_min_turn_deg >= 0 && refit_min_turn_deg < 90, "outline.refit_min_turn_deg", "in [0, 90)");
  Require(refit_max_turn_cosine >= 0 && refit_max_turn_cosine < 1, "outline.refit_max_turn_cosine", "in [0, 1)");
  Positive(max_refit_move_mm, "outline.max_refit_move_mm");
  AtLeast(min_side_level_fits, 1, "outline.min_side_level_fits");
  AtLeast(min_points, 8, "outline.min_points");
  NonNegative(tip_zone_mm, "outline.tip_zone_mm");
  NonNegative(tip_zone_blurs, "outline.tip_zone_blurs");
  Require(doubt_edge_fraction >= 0 && doubt_edge_fraction <= 1, "outline.doubt_edge_fraction", "in [0, 1]");
  Positive(spike_spacings, "outline.spike_spacings");
  NonNegative(spike_mm, "outline.spike_mm");
  Fraction(spike_return_fraction, "outline.spike_return_fraction");
  AtLeast(off_point_passes, 0, "outline.off_point_passes");
  NonNegative(off_point_min_mm, "outline.off_point_min_mm");
  Positive(off_point_sigmas, "outline.off_point_sigmas");
  Require(max_gap_multiple >= 1, "outline.max_gap_multiple", ">= 1");
  Positive(doubt_gap_sag_mm, "outline.doubt_gap_sag_mm");
  Require(split_notch_max_tilt_deg >= 0 && split_notch_max_tilt_deg < 90, "outline.split_notch_max_tilt_deg",
          "in [0, 90)");
}

void TipOptions::Check() const {
  NonNegative(rounding_blurs, "tip.rounding_blurs");
  Positive(sides_span_mm, "tip.sides_span_mm");
  NonNegative(sides_span_fraction, "tip.sides_span_fraction");
  Require(sides_max_shift_fraction >= 0 && sides_max_shift_fraction < 1, "tip.sides_max_shift_fraction", "in [0, 1)");
  NonNegative(sides_min_width_blurs, "tip.sides_min_width_blurs");
  Positive(row_step_px, "tip.row_step_px");
  NonNegative(rows_below_blurs, "tip.rows_below_blurs");
  NonNegative(rows_below_mm, "tip.rows_below_mm");
  NonNegative(window_below_blurs, "tip.window_below_blurs");
  NonNegative(window_below_mm, "tip.window_below_mm");
  NonNegative(window_above_mm, "tip.window_above_mm");
  NonNegative(window_side_blurs, "tip.window_side_blurs");
  NonNegative(window_side_mm, "tip.window_side_mm");
  NonNegative(clearance_blurs, "tip.clearance_blurs");
  NonNegative(clearance_px, "tip.clearance_px");
  AtLeast(min_pixels, 4, "tip.min_pixels");
  Positive(cut_ahead_blurs, "tip.cut_ahead_blurs");
  NonNegative(apex_variances, "tip.apex_variances");
  NonNegative(cut_ahead_flag_mm, "tip.cut_ahead_flag_mm");
  NonNegative(axis_blurs, "tip.axis_blurs");
  NonNegative(axis_slope, "tip.axis_slope");
  NonNegative(axis_mm, "tip.axis_mm");
  Positive(flat_back_min_width_blurs, "tip.flat_back_min_width_blurs");
  Require(flat_back_min_aside >= 0 && flat_back_min_aside <= 0.5, "tip.flat_back_min_aside", "in [0, 0.5]");
  Positive(bottom_depth_mm, "tip.bottom_depth_mm");
  AtLeast(bottom_min_points, 3, "tip.bottom_min_points");
  Positive(bottom_max_shift_fraction, "tip.bottom_max_shift_fraction");
  Positive(bottom_min_length_mm, "tip.bottom_min_length_mm");
  Require(fit_window_span_fraction >= 0 && fit_window_span_fraction <= 1, "tip.fit_window_span_fraction",
          "in [0, 1]");
  fit.Check();
  Positive(max_apex_se_mm, "tip.max_apex_se_mm");
  Positive(split_tip_max_misfit, "tip.split_tip_max_misfit");
  ink.Check();
  prongs.Check();
}

void TipProngOptions::Check() const {
  NonNegative(notch_sigmas, "tip.prongs.notch_sigmas");
  NonNegative(notch_blurs, "tip.prongs.notch_blurs");
  Require(notch_sigmas + notch_blurs > 0, "tip.prongs.notch_sigmas + notch_blurs", "> 0");
  Fraction(back_fraction, "tip.prongs.back_fraction");
  NonNegative(lead_sigmas, "tip.prongs.lead_sigmas");
  NonNegative(lead_blurs, "tip.prongs.lead_blurs");
  NonNegative(ambiguous_apart_mm, "tip.prongs.ambiguous_apart_mm");
}

void TipInkOptions::Check() const {
  NonNegative(behind_mm, "tip.ink.behind_mm");
  NonNegative(behind_blurs, "tip.ink.behind_blurs");
  Positive(ahead_min_mm, "tip.ink.ahead_min_mm");
  Require(ahead_max_mm >= ahead_min_mm, "tip.ink.ahead_max_mm", ">= tip.ink.ahead_min_mm");
  Positive(max_width_mm, "tip.ink.max_width_mm");
  NonNegative(band_blurs, "tip.ink.band_blurs");
  NonNegative(band_mm, "tip.ink.band_mm");
  Positive(background_mm, "tip.ink.background_mm");
  NonNegative(clearance_blurs, "tip.ink.clearance_blurs");
  NonNegative(clearance_px, "tip.ink.clearance_px");
  NonNegative(background_gap_blurs, "tip.ink.background_gap_blurs");
  NonNegative(background_smoothing_mm, "tip.ink.background_smoothing_mm");
  NonNegative(axis_slope, "tip.ink.axis_slope");
  NonNegative(apex_ahead_mm, "tip.ink.apex_ahead_mm");
  Positive(apex_step_px, "tip.ink.apex_step_px");
  AtLeast(min_rows, 6, "tip.ink.min_rows");
  NonNegative(cut_variances, "tip.ink.cut_variances");
  NonNegative(max_beyond_tip_mm, "tip.ink.max_beyond_tip_mm");
  NonNegative(beyond_tip_ses, "tip.ink.beyond_tip_ses");
}

void TipFitOptions::Check() const {
  AtLeast(max_iterations, 1, "tip.fit.max_iterations");
  Positive(convergence_mm, "tip.fit.convergence_mm");
  Require(row_step_blurs > 0 && row_step_blurs <= 1, "tip.fit.row_step_blurs", "in (0, 1]");
  Require(support_blurs >= 2, "tip.fit.support_blurs", ">= 2");
  Positive(huber_sigmas, "tip.fit.huber_sigmas");
  Positive(prong_min_exponent, "tip.fit.prong_min_exponent");
  Require(prong_max_exponent > prong_min_exponent, "tip.fit.prong_max_exponent", "> tip.fit.prong_min_exponent");
}

void CheckOptions::Check() const {
  Positive(max_quarter_width, "checks.max_quarter_width");
  Positive(max_tip_aside, "checks.max_tip_aside");
  Positive(split_tip_max_se_mm, "checks.split_tip_max_se_mm");
  Fraction(other_max_overlap, "checks.other_max_overlap");
  Positive(tip_rays_tolerance_mm, "checks.tip_rays_tolerance_mm");
  Require(doubt_tip_mm >= tip_rays_tolerance_mm, "checks.doubt_tip_mm", ">= checks.tip_rays_tolerance_mm");
  Positive(tip_line_tolerance_mm, "checks.tip_line_tolerance_mm");
  Positive(bottom_tolerance_mm, "checks.bottom_tolerance_mm");
  Require(doubt_bottom_mm >= bottom_tolerance_mm, "checks.doubt_bottom_mm", ">= checks.bottom_tolerance_mm");
  Fraction(quality_contrast_fraction, "checks.quality_contrast_fraction");
  Require(quality_plan_weight >= 0 && quality_plan_weight <= 1, "checks.quality_plan_weight", "in [0, 1]");
}

}  // namespace brushlab
