#pragma once

// Registration: where the robot drew, measured against the sheet's markers.
//
// A sheet laid by hand lies millimetres off and a little turned from where
// the plan puts it, so the robot's frame (the plan's coordinates as the
// robot draws them) is not the sheet's (the markers'). The plan's
// registration marks (acquisition/grid_plan.h) are ordinary straight strokes
// laid in pairs drawn in opposite directions, along x in some places and
// along y in others. In the photo, through the markers' homography, each
// mark's body has a centre line; it lies on the robot's path moved sideways
// by the brush's own offset, to the right of travel, which flips sign
// between the two marks of a pair. So, over every mark j and every profile
// k across its body (at distance s_k from its start),
//   (m_jk - T(p_j(s_k))) . n_j(T) = o
// where m_jk is the body's measured centre, p_j(s) the planned path in the
// robot frame, T = sheet_from_robot, n_j(T) the right-hand normal of the
// path's direction through T and o the brush's sideways offset at the
// marks' (d, θ). T is rigid (x, y, rotation about the sheet centre),
// optionally with a scale per axis; it and o are fitted by Ceres with a
// Cauchy loss, each mark weighing as one observation whatever its number of
// profiles; a mark whose residual is far beyond the others' is rejected and
// the fit repeated. The uncertainty is the covariance scaled by the marks'
// residual scatter.
//
// The robot's own scatter across a stroke (its repeatability, a placement
// error per stroke) is not known in advance: it is estimated from the marks'
// residuals, robustly (their median absolute residual, each mark's own
// measurement scatter taken out), pooled with the robot's repeatability
// when one is given (RegistrationOptions::repeatability_prior_mm). The
// marks' agreement and each mark's rejection are judged against it.
//
// Too few marks (by direction), marks that disagree beyond their
// uncertainty, or marks that fit a scale well beyond it (a sheet or machine
// that is not rigid) give no transform: status kFallback with the reason,
// and the calibration keeps today's footprint frame (the body's centre
// line). Marks that agree place the sheet's strokes; each footprint's
// origin across is then the registered tool path where that is the better
// of the two (kRegistered: its error is the robot's scatter and the
// transform's), else the body's centre line (kPlaced: its error is the
// brush's own offset, which the marks measure, and the centre line's
// measurement).

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "calibration/across_origin.h"
#include "calibration/sheet_homography.h"
#include "datasets/calibration_records.h"
#include "datasets/session.h"

namespace brushlab {

struct RegistrationOptions {
  // How far from where the plan puts them the marks' ink is searched for
  // (the shift of the coarse placement that comes first, turned up to 1.6
  // deg), mm: a sheet 3 mm off and turned 1 deg moves a mark at its corner
  // by 7 mm.
  double search_half_width_mm = 10.0;
  // Where along each mark its body is profiled: from this fraction of its
  // length from the start (past the pressure ramp) to that fraction (short
  // of the dwell footprint's widening), and every this many mm.
  double profile_start_fraction = 0.4;
  double profile_end_fraction = 0.75;
  double profile_step_mm = 0.5;
  // Samples per mm along a profile (bilinear in the photo).
  double profile_samples_per_mm = 20.0;
  // Narrowest and widest body a mark may have, mm (else the run is not it).
  double min_body_width_mm = 0.4;
  double max_body_width_mm = 8.0;
  // The second pass searches this far across the line the first pass's
  // transform predicts, mm: the body and paper on both sides of it (the
  // paper's level is the profile's bright part).
  double refine_half_width_mm = 5.0;
  // Least fraction of a mark's profiles where the body was found.
  double min_profile_fraction = 0.5;
  // Scale of the Cauchy loss on the marks' residuals, mm.
  double loss_scale_mm = 0.03;
  // What a mark's residual may be: its own profiles' scatter (1.4826 MAD
  // over the square root of their number) combined with the robot's scatter
  // across a stroke. That scatter is estimated from the marks' residuals;
  // the robot's repeatability, when known (the session's or the operator's
  // figure, mm; NaN = unknown), is pooled with the estimate as
  // `prior_weight_marks` marks' worth of evidence, and stands alone when
  // the marks are too few to estimate it (fewer than `min_scatter_dof`
  // marks beyond the fitted parameters). A coarse photo measures each mark
  // less well, and the limits below widen with it.
  double repeatability_prior_mm = std::numeric_limits<double>::quiet_NaN();
  double prior_weight_marks = 8.0;
  int min_scatter_dof = 4;
  // The largest scatter across a robot may have, mm, by the robust estimate
  // and by the residuals' RMS: marks scattering more disagree (a smudged
  // sheet, marks not the robot's, each wrong by its own amount). A robot
  // scattering more is better measured by each stroke's own centre line.
  double max_scatter_mm = 0.15;
  // A mark whose residual (its profiles' median) is over this, or over
  // `rejection_factor` times what its measurement explains, whichever is
  // larger, is rejected, mm (a smudge, a mark drawn elsewhere).
  double max_mark_residual_mm = 0.15;
  double rejection_factor = 5.0;
  // The kept marks agree on a rigid transform when their residuals' RMS is
  // at most this, or at most `agreement_factor` times the RMS their
  // measurement explains, whichever is larger, mm (for 10 or more marks an
  // RMS twice the expected one has a chance well under 1e-4); and the most
  // marks that may be rejected, as a fraction of those found.
  double max_rms_mm = 0.06;
  double agreement_factor = 2.0;
  double max_rejected_fraction = 0.34;
  // Least marks kept per direction of travel (0, 90, 180, 270 deg); any
  // direction of the plan's marks below it: no transform.
  int min_marks_per_direction = 1;
  // Fit a scale per axis as well (a machine whose steps are off); needs
  // marks spread over both axes.
  bool estimate_scale = false;
  // Without estimate_scale, the marks are also fitted with scales: a scale
  // this many standard errors from 1 that moves the sheet's edge by more
  // than `max_scale_effect_mm` says the sheet or the machine is not rigid
  // (a sheet cockled or stretched, steps off): no transform.
  double scale_sigmas = 4.0;
  double max_scale_effect_mm = 0.03;
  // How well a grid stroke's body gives its centre line on a photo, mm: its
  // body is wider than a mark's and measured over fewer rows (the dwell
  // position's error across, median, is about 0.01 mm on the benchmark's
  // and the demo's photos). Part of the centre line's error when choosing
  // the origin.
  double centre_line_sigma_mm = 0.015;
  // A registered sheet's origin along is its reference lines instead of
  // the registered dwell when their positions along scatter (1.4826 MAD
  // about their median) by more than this many times the path's error and
  // more than `min_along_scatter_mm`: the robot's placement along is then
  // its own (the marks, straight lines, cannot show it), mm. Needs at
  // least `min_along_lines` lines found.
  double along_scatter_factor = 3.0;
  double min_along_scatter_mm = 0.05;
  int min_along_lines = 8;
  // A registered sheet's origin across: the registered path moved towards
  // each stroke's body by the robot's scatter (calibration/across_origin.h).
  AcrossOriginOptions across_origin;

  void Check() const;
};

enum class RegistrationStatus {
  kNoMarks = 0,     // the plan has no marks on the sheet: today's frame
  kRegistered = 1,  // the transform is used, the origin is the registered tool point
  kFallback = 2,    // marks too few or disagreeing: today's frame, `reason`
  kPlaced = 3,      // the transform places the strokes; the origin across is the
                    // body's centre line (the robot scatters more than the brush's
                    // offset), `reason`
};
// "no_marks", "registered", "fallback", "placed".
std::string RegistrationStatusToString(RegistrationStatus status);
RegistrationStatus StringToRegistrationStatus(const std::string& text);

// One mark as measured.
// What is stored of it (mark_residuals) is the MarkResidualRecord: the
// stroke, its direction, the profiles tried and found, the body's centre
// across from the planned path (robot frame taken as the sheet's) and its
// residual after the fit (medians over its profiles, mm; NaN if not found
// or not fitted), used, and why not.
struct MarkMeasurement : MarkResidualRecord {
  // Per profile found: its distance from the mark's start, and the body's
  // centre in the sheet frame, mm.
  std::vector<double> along_mm;
  std::vector<double> centre_x_mm, centre_y_mm;
};

// sheet_from_robot: p_sheet = c + t + R(angle) diag(scale_x, scale_y)
// (p_robot - c), c the sheet's centre.
struct SheetRegistration {
  RegistrationStatus status = RegistrationStatus::kNoMarks;
  std::string reason;
  double centre_x_mm = 0.0, centre_y_mm = 0.0;
  double tx_mm = 0.0, ty_mm = 0.0, angle_deg = 0.0, scale_x = 1.0, scale_y = 1.0;
  // Standard errors, same units; the scales' 0 when not fitted.
  double sigma_tx_mm = 0.0, sigma_ty_mm = 0.0, sigma_angle_deg = 0.0;
  double sigma_scale_x = 0.0, sigma_scale_y = 0.0;
  // The brush's sideways offset at the marks' (d, θ), to the right of
  // travel, and its standard error, mm.
  double mark_offset_mm = 0.0;
  double sigma_mark_offset_mm = 0.0;
  // RMS of the used marks' residuals, and the RMS their measurement and
  // the robot's scatter explain, mm.
  double rms_mm = 0.0;
  double expected_rms_mm = 0.0;
  // The robot's scatter across a stroke the marks were judged with, mm, and
  // where it came from: "marks" (their residuals), "marks and prior",
  // "prior" (RegistrationOptions::repeatability_prior_mm); its estimate
  // from the marks alone (NaN when too few); the typical measurement
  // scatter of a mark's centre line on this photo (median over the marks),
  // mm.
  double robot_scatter_mm = 0.0;
  std::string robot_scatter_source;
  double marks_scatter_mm = std::numeric_limits<double>::quiet_NaN();
  double measurement_scatter_mm = 0.0;
  // A footprint's origin error across expected from the registered path
  // (the robot's scatter and the transform's), and from the body's centre
  // line (the brush's offset at the marks and the measurement), mm: the
  // smaller decides kRegistered against kPlaced.
  double path_error_mm = std::numeric_limits<double>::quiet_NaN();
  double centre_line_error_mm = std::numeric_limits<double>::quiet_NaN();
  // kRegistered: the robot's scatter along its strokes, from the grid
  // footprints' reference lines (ChooseAlongOrigin; NaN until chosen), mm,
  // and whether the origin along is each footprint's reference line
  // instead of the registered dwell.
  double along_scatter_mm = std::numeric_limits<double>::quiet_NaN();
  bool along_from_reference = false;
  int marks_planned = 0;
  int marks_found = 0;
  int marks_used = 0;
  std::vector<MarkMeasurement> marks;

  // The transform places the sheet's strokes (kRegistered or kPlaced).
  bool IsUsable() const {
    return status == RegistrationStatus::kRegistered || status == RegistrationStatus::kPlaced;
  }
  // The footprints' origin is the registered tool point (kRegistered).
  bool OriginFromPath() const { return status == RegistrationStatus::kRegistered; }
  // Row-major 3x3, (x_sheet, y_sheet, 1) = M (x_robot, y_robot, 1); the
  // identity unless usable.
  std::array<double, 9> Matrix() const;
  void Apply(double x_robot, double y_robot, double* x_sheet, double* y_sheet) const;
  // A direction of travel (0 = +x, counter-clockwise, deg) through it.
  double ApplyToHeading(double heading_deg) const;
  // The stroke where the robot drew it, in the sheet frame: dwell position
  // and direction through the transform (the identity unless registered).
  PlannedStroke Register(const PlannedStroke& stroke) const;
  // "registered from 16/16 marks: 1.203, -0.798 mm, 0.401 deg (+-0.004 mm,
  // 0.001 deg), RMS 0.008 mm, brush offset 0.142 mm; the robot's scatter
  // ...; origin at ..." ("placed from" for kPlaced), or why not.
  std::string BriefReport() const;
};

// Measures the sheet's registration marks (the strokes of role
// kRegistration among `strokes`) in the photo through `homography`, and
// estimates sheet_from_robot. Never throws for a bad photo: too few or
// disagreeing marks give kFallback with the reason; no marks, kNoMarks.
SheetRegistration RegisterSheet(const Image8& gray, const SheetHomography& homography,
                                const SheetPlan& sheet, const std::vector<PlannedStroke>& strokes,
                                const RegistrationOptions& options = {});

// For a registered sheet (kRegistered), from the reference lines' positions
// along the grid's strokes (FootprintExtraction::reference_along_mm, NaN
// where none was found) measured from the registered dwell: sets
// along_scatter_mm and along_from_reference (RegistrationOptions::
// along_scatter_factor) and appends the reason. Returns
// along_from_reference. A sheet not registered is left as it is.
bool ChooseAlongOrigin(const std::vector<double>& reference_along_mm, const RegistrationOptions& options,
                       SheetRegistration* registration);

// Fits sheet_from_robot to marks already measured (their along_mm and
// centres; `strokes` gives their planned paths). The second half of
// RegisterSheet, for tests: marks with no profiles count as not found.
SheetRegistration FitSheetRegistration(const SheetPlan& sheet, const std::vector<PlannedStroke>& strokes,
                                       std::vector<MarkMeasurement> marks,
                                       const RegistrationOptions& options = {});

}  // namespace brushlab
