#pragma once

// The footprint extraction measured against the virtual robot's ground truth
// on photos rendered for the purpose (`brushlab calibrate benchmark`).
//
// One photo is measured by MeasureSheetPhoto: the sheet's ink rendered by the
// virtual robot's renderer with a known brush, encoded as the camera stores
// it, decoded, its homography estimated from the markers, every footprint
// extracted and compared with ConstructVertices of the brush's true outline
// (truth_comparison.h). A named scenario (NamedBenchmarkScenarios) is one
// fixed look of the photos, run over the default grid's sheets with a seed.
//
// This library links the renderer (acquisition) and the extraction
// (calibration); the calibration library itself does not know the renderer.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "calibration/sheet_registration.h"
#include "calibration/truth_comparison.h"
#include "datasets/session.h"
#include "modeling/footprint_model.h"

namespace brushlab {

// One fixed look of the photos.
struct BenchmarkScenario {
  std::string name;
  // One line for --help.
  std::string what;
  // Shipped brush profile's name or a profile file.
  std::string brush = "fresh";
  // The camera; its seed is replaced per sheet (options seed + sheet).
  PhotoOptions photo;
  // Robot placement error along the stroke (the stroke and its reference
  // line move together), standard deviation, mm.
  double placement_sigma_mm = 0.0;
  // The footprint's darkening over the body; < 0 keeps the brush's own.
  double dwell_contrast = -1.0;
  // The robot's repeatability: an isotropic shift per stroke (stroke and
  // reference line together), standard deviation per axis, mm.
  double repeatability_sigma_mm = 0.0;
  // Where every sheet lies against the plan (sheet_placement.h): the
  // strokes are drawn in the robot frame and land through sheet_from_robot.
  SheetPlacement sheet_placement;
  // The brush's sideways offset (brush_profile.h BrushGeometry offset_u_*),
  // added to the brush's own: mm, mm per mm of insertion, mm per degree.
  double offset_u_mm = 0.0;
  double offset_u_per_pressure = 0.0;
  double offset_u_per_inclination = 0.0;
};

// default, hard, placement, worn, camera, lens, cockled, clean, registration,
// misplaced.
std::vector<BenchmarkScenario> NamedBenchmarkScenarios();
// Throws brushlab::Error naming the scenario and the names there are.
BenchmarkScenario FindNamedBenchmarkScenario(const std::string& name);
// The brush the scenario's robot holds: its profile with the scenario's
// dwell contrast and sideways offset. Throws brushlab::Error for an unknown
// profile or offsets out of the profile's range.
BrushProfile ScenarioBrushProfile(const BenchmarkScenario& scenario);

// One photo's measurement: what was extracted, its comparison with the
// truth, and the time each stage took.
struct SheetMeasurement {
  int sheet = 0;
  // The grid strokes planned on the sheet, in plan order (registration
  // marks apart), and their extractions.
  std::vector<PlannedStroke> strokes;
  // Where the robot drew against the sheet, from the plan's registration
  // marks; a registered sheet's footprints are extracted in the registered
  // frame (ExtractionOptions::origin_from_stroke).
  SheetRegistration registration;
  std::vector<FootprintExtraction> extracted;
  // Per stroke (same order), against the true vertices.
  std::vector<FootprintTruthError> errors;
  // The decoded grey photo and its homography (for close-ups).
  Image8 gray;
  SheetHomography homography;
  // The marker corners: planned, used in the fit (inliers), their RMS with
  // the lens model and of a plain homography, px.
  int corners_planned = 0;
  // The fitted mapping (homography and lens) against the photo's true
  // geometry over the sheet (every 10 mm): RMS and largest distance between
  // where it puts a sheet point and where the camera saw it, photo px.
  double mapping_rms_px = 0.0;
  double mapping_max_px = 0.0;
  // Wall time, s.
  double decode_s = 0.0;
  double markers_s = 0.0;  // marker detection and homography
  double extraction_s = 0.0;

  // "sheet 0: 10/10 markers, 40/40 corners, RMS 0.12 px ...; mapping ...;
  // 57/57 found, ...; decode 0.3 s, markers+homography 0.1 s, extraction
  // 1.2 s"
  std::string BriefReport() const;
};

// Renders sheet `sheet` of `plan` drawn with `traces` by the brush
// `profile`, photographed with `photo` and stored as its format says, then
// decodes, calibrates and extracts it (`extraction`) and compares every
// footprint planned on the sheet with `profile`'s truth. Throws
// brushlab::Error when the photo's markers are not found.
// `homography`: the marker detection and lens fit.
SheetMeasurement MeasureSheetPhoto(const Plan& plan, int sheet, const std::vector<InkTrace>& traces,
                                   const BrushProfile& profile, const PhotoOptions& photo,
                                   const ExtractionOptions& extraction = {},
                                   const HomographyOptions& homography = {},
                                   const RegistrationOptions& registration = {});

// One stroke's line of --per-stroke: its vertex errors and, for a found
// footprint, diagnostics: the tip's error along the stroke; the signed
// distance of the extracted outline's points to the true outline (> 0
// outside), median over its front half and its back half; the dwell
// position's error (less the robot's placement error along,
// `placement_along_mm`); the vertices' common shift and the largest error
// left once it is taken out; the extraction's reasons.
std::string BenchmarkStrokeLine(const PlannedStroke& s, const FootprintExtraction& e,
                                const FootprintTruthError& error, const BrushProfile& profile,
                                double placement_along_mm);

struct BenchmarkOptions {
  // The grid drawn (its registration marks laid out).
  GridOptions grid;
  // Only the first N sheets of the grid (0 = all).
  int sheets = 0;
  // A footprint with a vertex further off than this must be flagged, mm.
  double bad_mm = 0.5;
  // Seed of the photos (photo seed = seed + sheet) and the placement errors.
  std::uint64_t seed = 1;
  // Report every stroke's vertex errors and diagnostics.
  bool per_stroke = false;
  // Folder for a close-up per footprint, found or missing (BenchmarkOverlay);
  // "" = none.
  std::string dump_dir;
  ExtractionOptions extraction;
  // Marker detection and lens fit (e.g. lens.self_calibrate = false: a plain
  // homography, the figures before the lens model).
  HomographyOptions homography;
  RegistrationOptions registration;
  // Called with each line of progress (a sheet's figures, a stroke's
  // errors) as the run goes; may be empty.
  std::function<void(const std::string&)> progress;

  void Check() const;
};

struct ScenarioSummary {
  std::string name;
  std::string what;
  int sheets = 0;
  TruthComparisonSummary figures;
  // Over all sheets: marker corners planned and used in the fit, their RMS
  // with the lens model and of a plain homography, px; the fitted mapping
  // against the true geometry (SheetMeasurement), RMS and largest, px.
  int corners_planned = 0;
  int corners_used = 0;
  double corner_rms_px = 0.0;
  double corner_rms_before_distortion_px = 0.0;
  double mapping_rms_px = 0.0;
  double mapping_max_px = 0.0;
  // The lens models the sheets got, e.g. "self 3" or "none 3".
  std::string lens_sources;
  // Registration against the virtual robot's true sheet_from_robot: the
  // sheets registered (of `sheets`), the largest distance between the
  // fitted and the true transform's image of the sheet centre and of its
  // corners, mm, the largest angle between them, deg, and the largest
  // fitted standard errors; the brush's sideways offset at the marks'
  // (d, θ), fitted (mean over the sheets registered) and true, mm.
  int sheets_registered = 0;
  // Of them, the sheets whose footprints' origin is the body's centre line
  // (kPlaced), and the largest robot's scatter the marks gave, mm.
  int sheets_placed = 0;
  double robot_scatter_mm = 0.0;
  double transform_centre_error_mm = 0.0;
  double transform_corner_error_mm = 0.0;
  double transform_angle_error_deg = 0.0;
  double transform_sigma_mm = 0.0;
  double transform_sigma_deg = 0.0;
  double mark_offset_mm = 0.0;
  double true_mark_offset_mm = 0.0;
  // The marks against the truth (registered sheets): sums over the marks of
  // the squared error of each one's measured centre line (median over its
  // profiles, the robot's repeatability and the brush's offset taken out),
  // mm^2, and of the repeatability's component across it, mm^2; the errors
  // summed and counted per direction of travel (0, 90, 180, 270 deg); and
  // the transform refitted with the repeatability taken out of the
  // measurements against the truth: the largest distance at the sheet
  // centre, mm, and angle, deg; and fitted to the marks' true centre lines
  // (the repeatability in, no measurement error), the same figures.
  int marks_compared = 0;
  double mark_error_sum_squares = 0.0;
  double mark_repeat_sum_squares = 0.0;
  std::array<double, 4> mark_error_by_direction{};
  std::array<int, 4> mark_count_by_direction{};
  double steady_centre_error_mm = 0.0;
  double steady_angle_error_deg = 0.0;
  double exact_centre_error_mm = 0.0;
  double exact_angle_error_deg = 0.0;
  // Why sheets were not registered, one per sheet ("" when all were).
  std::string registration_notes;
  // A bivariate cubic fitted to the unflagged footprints (all sheets run),
  // its offset at the orders the footprints support (modeling/
  // offset_order.h): its sideways offset (modeling/sideways_offset.h)
  // against the brush's true one (the centre of vertices 3 and 7 of the
  // brush's true footprint, as the model's) over the grid's (d, θ): the
  // largest difference, mm, and the
  // true range; NaN when too few footprints for the fit or when only some
  // of the sheets were run (--sheets). Also the RMS of
  // the difference over the grid, mm.
  double model_offset_error_mm = std::numeric_limits<double>::quiet_NaN();
  double model_offset_rms_mm = 0.0;
  // The same difference's median and 95th percentile over the grid, mm;
  // the largest difference of the same fit to the brush's true
  // footprints at the footprints' (d, θ) (the polynomial's own share), mm;
  // the measured footprints' own offset against the truth (the extraction
  // and the robot's scatter across), median, p95 and largest, mm.
  double model_offset_median_mm = 0.0;
  double model_offset_p95_mm = 0.0;
  double truth_fit_offset_error_mm = std::numeric_limits<double>::quiet_NaN();
  double footprint_offset_median_mm = 0.0;
  double footprint_offset_p95_mm = 0.0;
  double footprint_offset_max_mm = 0.0;
  double true_offset_min_mm = 0.0;
  double true_offset_max_mm = 0.0;
  std::string model_offset;
  // The orders its offset was fitted at (modeling/offset_order.h).
  std::string model_offset_order;
  // That model (none when too few footprints for the fit).
  std::optional<FootprintModel> model;
  // Mean wall time per sheet, s.
  double decode_s = 0.0;
  double markers_s = 0.0;
  double extraction_s = 0.0;

  // "57/57 found, 55 unflagged (96.5 %); vertex error median 0.027 mm, ..."
  std::string BriefReport() const;
  // The figures, the median signed error per vertex and the times, one
  // line each, indented as the benchmark prints them.
  std::string Report() const;
};

// Runs one scenario over the default grid's sheets.
ScenarioSummary RunBenchmarkScenario(const BenchmarkScenario& scenario,
                                     const BenchmarkOptions& options);

}  // namespace brushlab
