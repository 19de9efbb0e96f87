#pragma once

// Assessing a written sheet from its photo (`brushlab assess`): how well the
// ink a robot wrote covers the plan's target regions, measured from a photo
// of the sheet, not from any simulation.
//
// Stages (AssessPlanPhoto):
//  1. Registration: the sheet's fiducial markers and the homography photo ->
//     sheet with the lens model the calibration fits
//     (calibration/sheet_homography.h, calibration/marker_lens_fit.h: the
//     same code, nothing re-implemented). `PhotoRegistration` is the seam
//     for registration from marks the plan draws itself: a registration made
//     another way enters AssessRegisteredPhoto the same way.
//  2. Rectification: the photo sampled through the homography and lens onto
//     the plan's comparison raster (simulation.h RasterFrame: the targets'
//     box plus a margin), at px_per_mm (calibration/lens_resampling.h).
//  3. Ink segmentation (SegmentInk): the light's unevenness divided out (the
//     paper's level estimated locally by a grey closing of blocks of the
//     raster, which takes out every mark narrower than its radius, smoothed),
//     then a model of the two levels on the sheet's own
//     histogram: Otsu's split, then the paper's and the stroke body's levels
//     as the modes of the pixels well inside each class (beyond the blur),
//     and ink where the brightness is below half way between them. A
//     symmetric blur crosses the half level exactly at a straight edge, so
//     the blur does not move the outline (Otsu's threshold alone would: it
//     follows the classes' sizes). The dwell footprints are darker than the
//     body and count as ink all the same.
//  4. Comparison with the targets (regions with holes): coverage, outlying
//     area and IoU for the sheet, per character and per stroke; missed and
//     outlying area attributed to the nearest planned sample and named by
//     where it lies (start, body, end, turn, hook, crossing: simulation.h
//     ClassifySample, and a hook is a turn near a stroke's end or the short
//     last part of a stroke split at a sharp turn), left or right of travel,
//     for the refinement (plan_refinement.h).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "calibration/sheet_homography.h"
#include "planner/plan_file.h"
#include "planner/simulation.h"

namespace brushlab {

struct InkSegmentationOptions {
  // The paper's level is estimated on blocks of this side: coarse enough to
  // average the paper's texture and the noise, fine against the light's
  // change, mm.
  double background_block_mm = 1.0;
  // ... by a closing of this radius: more than half the widest stroke, so
  // that every mark is taken out, mm.
  double background_radius_mm = 10.0;
  // Gaussian smoothing of the noise before the threshold, raster px (a
  // symmetric blur: it does not move a straight edge).
  double smoothing_sigma_px = 0.7;
  // Pixels this far inside a class (from the first split's edge) give its
  // level, raster px: beyond the photo's blur.
  int interior_px = 3;
  // Least contrast between the two levels (1 - body / paper) for a sheet to
  // hold ink at all.
  double min_contrast = 0.1;

  void Check() const;
};

// The two levels of the normalised brightness (paper = 1 where the light
// estimate is right).
struct InkLevels {
  double paper = 1.0;
  double ink = 0.0;
  // Half way between them: ink below.
  double threshold = 0.5;
  // Otsu's split of the same histogram, for the record.
  double otsu_threshold = 0.5;
  // Fraction of the raster that is ink.
  double ink_fraction = 0.0;

  double Contrast() const { return paper > 0 ? 1.0 - ink / paper : 0.0; }
};

// Ink of a grey raster (row-major, frame.width_px x frame.height_px, 8-bit
// levels as floats; NaN where the photo has no pixel: taken as paper).
// Throws brushlab::Error naming `what` when the levels are not two (no ink,
// or no contrast).
Mask SegmentInk(const RasterFrame& frame, const std::vector<float>& grey,
                const InkSegmentationOptions& options, const std::string& what,
                InkLevels* levels);

// Where along a stroke area was lost (the parts of simulation.h, a hook and
// a crossing: missed target inside two or more strokes' regions).
enum class AssessedPart { kStart, kBody, kEnd, kTurn, kHook, kCrossing };
inline constexpr int kAssessedParts = 6;
std::string AssessedPartToString(AssessedPart part);
AssessedPart StringToAssessedPart(const std::string& text);

struct AssessmentOptions {
  // The comparison raster: px/mm and room around the targets, mm.
  double px_per_mm = 10.0;
  double margin_mm = 15.0;
  // Markers, homography and lens (the calibration's).
  HomographyOptions homography;
  InkSegmentationOptions ink;
  // Start, end and turn as `plan evaluate` names them.
  PartCostOptions parts;
  // A turn this close to a stroke's end, or the last part of a split stroke
  // when it is this short, is a hook, mm.
  double hook_length_mm = 8.0;
  // Largest fraction of the raster that may fall outside the photo.
  double max_outside_photo = 0.02;

  void Check() const;
};

// How the photo maps onto the sheet: the seam between registration and the
// rest. Today from the sheet's printed markers; registration from marks
// the plan draws would fill the same fields.
struct PhotoRegistration {
  // Sheet mm -> undistorted photo px (row-major), and the lens from
  // undistorted to photo px.
  std::array<double, 9> image_from_sheet{};
  CameraModel camera;
  // "markers" (today's only method).
  std::string method = "markers";
  int markers_found = 0;
  int markers_planned = 0;
  double rms_px = 0.0;
  // The calibration's one-line summary.
  std::string summary;
};

// The markers' registration (EstimateSheetHomography). Throws
// brushlab::Error naming `what`: too few of the sheet's markers (a photo
// without markers), markers of another sheet, a bad fit.
PhotoRegistration RegisterByMarkers(const Image8& grey, const SheetPlan& sheet,
                                    const std::string& what, const HomographyOptions& options);

// Figures of one planned sample's neighbourhood: the target missed and the
// ink outside it nearest to this sample, left and right of travel, mm^2.
struct SampleAssessment {
  int stroke = 0;  // row of the plan's strokes
  int sample = 0;
  AssessedPart part = AssessedPart::kBody;
  double missed_left_mm2 = 0.0;
  double missed_right_mm2 = 0.0;
  double outlying_left_mm2 = 0.0;
  double outlying_right_mm2 = 0.0;
  // A stroke's first and last samples: the part of their area beyond the
  // stroke's end (behind the first sample's centre along its heading, ahead
  // of the last's), counted here and not left or right: how far the ink
  // falls short of the target's end or runs past it.
  double missed_beyond_mm2 = 0.0;
  double outlying_beyond_mm2 = 0.0;
};

// One stroke (or character): its region against the ink.
struct RegionAssessment {
  // covered: region and ink; missed: region without ink; outlying: ink
  // outside every target attributed to it; IoU = covered / (region +
  // outlying).
  CoverageMetrics metrics;
  // By part (AssessedPart), mm^2.
  std::array<double, kAssessedParts> missed_mm2{};
  std::array<double, kAssessedParts> outlying_mm2{};
};

struct Assessment {
  // The photo's file name and SHA-256 of its bytes, the plan's id.
  std::string photo_file;
  std::string photo_sha256;
  std::string plan_id;
  std::string created_utc;
  PhotoRegistration registration;
  InkLevels levels;
  RasterFrame frame;
  Mask target;
  Mask ink;
  // The sheet: every target against every ink pixel of the raster.
  RegionAssessment sheet;
  // Per character (in /characters order) and per row of the plan's strokes.
  std::vector<RegionAssessment> characters;
  std::vector<RegionAssessment> strokes;
  std::vector<SampleAssessment> samples;
  // Wall-clock and CPU time (all threads) of the assessment, decoding the
  // photo included, s: on a loaded machine the wall-clock time is the
  // machine's, the CPU time the assessment's own.
  double seconds = 0.0;
  double cpu_seconds = 0.0;

  // "coverage 0.95, outlying 0.04, IoU 0.91; missed most at end (..), ..."
  std::string BriefReport() const;
  // The registration, the ink levels, the sheet, each character and a
  // table of the strokes (coverage, outlying, IoU, missed and outlying area
  // by part), one line each, as `brushlab assess` prints them.
  std::string Report() const;
  // covered grey, outlying red, missed blue (simulation.h OverlayImage).
  std::vector<std::uint8_t> OverlayRgb() const;
};

// The sheet the plan was written on, with its markers: the default layout's
// first sheet (acquisition/grid_plan.h), as the virtual robot and a printed
// sheet carry them, at the plan's sheet size. Throws brushlab::Error naming
// `plan_path` for a plan that does not say where its sheet lies.
SheetPlan PlanSheet(const PlanFileData& plan, const std::string& plan_path);

// Compares a registered photo with the plan's targets (stages 2-4).
// Throws brushlab::Error naming `what` for a plan without targets, a raster
// outside the photo, a photo without ink.
Assessment AssessRegisteredPhoto(const PlanFileData& plan, const Image8& grey,
                                 const PhotoRegistration& registration, const std::string& what,
                                 const AssessmentOptions& options = {});

// The whole assessment of a photo file's bytes (decoded to grey).
Assessment AssessPlanPhoto(const PlanFileData& plan, const SheetPlan& sheet,
                           const std::vector<std::uint8_t>& photo_bytes, const std::string& what,
                           const AssessmentOptions& options = {});

// The comparison alone, for an ink mask on the targets' raster (the
// virtual robot's true ink, a simulation): the same figures.
void CompareWithTargets(const std::vector<StrokeTrajectory>& strokes, int characters,
                        const AssessmentOptions& options, Assessment* assessment);

}  // namespace brushlab
