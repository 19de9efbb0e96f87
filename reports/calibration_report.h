#pragma once

// The calibration report of a session (issue "calibration that holds",
// item 5): what the calibration of its sheet photos found, as one
// self-contained HTML page (inline SVG figures, thumbnails as data: URIs,
// no script, nothing from the network) and a machine-readable summary.json.
//
// The page shows, so that an operator sees at a glance what to look at:
// - the yield: strokes found, unflagged, flagged, missing, per flag;
// - the plan's grid (inclination x pressure, whatever grid the plan has)
//   coloured by quality, the flags marked, each cell naming its stroke, its
//   flags and their reasons and linking to its thumbnail;
// - a thumbnail of every flagged or missing footprint with its reasons: a
//   crop of the sheet's stored top view around the stroke's measured dwell
//   position (the planned one where none was measured), in the footprint
//   frame (travel up), with the automatic vertices and, where the operator
//   corrected them, the final ones drawn over it;
// - the dwell-position corrections along and across the strokes;
// - per sheet, the marker corners' residuals as vectors drawn on the sheet
//   (magnified, the scale given) and their RMS. A residual is the detected
//   corner minus the sheet corner mapped into the photo by the stored
//   homography, photo px; a session with a lens model stores the vectors
//   after the distortion correction and their lengths before it, and the
//   page then shows both.
//
// Strokes on a sheet that has no calibrated photo are missing (flag
// not_photographed) and have no thumbnail: there is nothing to crop.

#include <string>
#include <utility>
#include <vector>

#include "calibration/footprint_crop.h"
#include "datasets/calibration_records.h"

namespace brushlab {

struct CalibrationReportOptions {
  // Folder for index.html and summary.json (and report.pdf); made if
  // missing. A folder that exists may hold only those files (a previous
  // report, replaced): anything else in it is an error.
  std::string output_dir;
  // Also print the page to report.pdf with a headless Chromium.
  bool pdf = false;
  // The Chromium to print with (see PrintHtmlToPdf); empty: found.
  std::string chromium;
  // Thumbnails of the flagged and missing footprints. Without them a sheet
  // without a stored top view is no error.
  bool thumbnails = true;
  // What a thumbnail shows around its footprint and at what resolution
  // (never finer than the top view's).
  FootprintCropOptions thumbnail = {.margin_mm = 1.5, .px_per_mm = 20.0, .max_pixels = 2.5e5};
  // Width of a thumbnail on the page, px.
  double thumbnail_width_px = 190.0;
  // Length on the page of the longest marker-corner residual, px (the
  // arrows' magnification is the round number nearest below it).
  double longest_residual_arrow_px = 36.0;

  void Check() const;
};

// One sheet's figures, as summary.json holds them.
struct SheetReportFigures {
  int sheet = 0;
  bool calibrated = false;
  int markers_planned = 0;
  int markers_found = 0;
  int corners = 0;
  int inlier_corners = 0;
  // Stored reprojection RMS over the inlier corners, photo px (NaN when
  // not calibrated), and before the distortion correction (NaN without a
  // lens model).
  double rms_px = 0.0;
  double rms_before_distortion_px = 0.0;
  bool lens_model = false;
  // Longest residual of an inlier corner, photo px.
  double max_residual_px = 0.0;
  int strokes = 0;
  int found = 0;
  int unflagged = 0;
  int missing = 0;
  // The robot-to-sheet registration (calibration/sheet_registration.h):
  // `registered`, `placed`, `fallback`, `no_marks`, or "" for a sheet calibrated
  // before registration; its one line (the transform, or the reason).
  std::string registration_status;
  std::string registration;
  // The sheet's registration marks as the calibration measured them
  // (/calibration/sheets/<k>/mark_residuals): shown here, not as footprints.
  std::vector<MarkResidualRecord> registration_marks;
};

struct CalibrationReportSummary {
  std::string html_path;
  std::string summary_path;
  // Empty unless a PDF was asked for.
  std::string pdf_path;
  int strokes = 0;
  // With automatic vertices (flagged or not), without a flag, with a flag,
  // without vertices (missing, including the strokes of sheets with no
  // calibrated photo).
  int found = 0;
  int unflagged = 0;
  int flagged = 0;
  int missing = 0;
  // Strokes whose final footprint the operator corrected or rejected.
  int corrected = 0;
  int rejected = 0;
  // Per flag name (bit order), the strokes that have it.
  std::vector<std::pair<std::string, int>> per_flag;
  std::vector<SheetReportFigures> sheets;
  int thumbnails = 0;
  // Things a reader should know (sheets not calibrated, no lens model).
  std::vector<std::string> warnings;

  double UnflaggedPercent() const { return strokes > 0 ? 100.0 * unflagged / strokes : 0.0; }
  // "calibration report: 150 strokes, 148 found, 140 unflagged (93.3 %),
  // 8 flagged, 2 missing; 3/3 sheets calibrated, homography RMS 0.11..0.21
  // px; 10 thumbnails"
  std::string BriefReport() const;
};

// Reads the session and writes the report. Throws brushlab::Error, before
// writing anything, for a session that is not calibrated (no sheet with a
// stored homography, or no automatic footprints), a calibrated sheet
// without a top view (unless !options.thumbnails), or an output folder that
// holds other files; and for a PDF that could not be printed (the page and
// the summary are written first, each replaced atomically).
CalibrationReportSummary WriteCalibrationReport(const std::string& session_path,
                                                const CalibrationReportOptions& options);

}  // namespace brushlab
