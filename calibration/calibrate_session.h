#pragma once

// Calibrating a session's photos, evaluating the result against the virtual
// robot's ground truth, and the calibration report.
//
// CalibrateSheetPhoto is one crash-safe commit per sheet: the raw photo
// (bytes, file name, SHA-256), /calibration/sheets/<k> (homography, camera
// model, corner residuals, markers, top view), that sheet's rows of /footprints/auto and
// its outlines, and /footprints/final rebuilt (corrections kept). Nothing is
// written when the photo fails (bad file, markers missing, residual over
// the limit).

#include <functional>
#include <string>
#include <vector>

#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "calibration/sheet_registration.h"
#include "calibration/truth_comparison.h"
#include "datasets/session.h"
#include "imaging/photo_io.h"

namespace brushlab {

struct CalibrateOptions {
  DecodeOptions decode;
  HomographyOptions homography;
  TopViewRenderOptions top_view;
  ExtractionOptions extraction;
  // Where the robot drew against the sheet, from the plan's registration
  // marks; a registered sheet's footprints have their origin at the
  // registered tool point (extraction.origin_from_stroke).
  RegistrationOptions registration;
  // Store the rectified top view.
  bool write_top_view = true;

  void Check() const;
};

struct SheetCalibrationSummary {
  int sheet = 0;
  int photo_index = -1;
  std::string photo;
  SheetHomography homography;
  // The robot-to-sheet transform from the registration marks, or why none.
  SheetRegistration registration;
  int markers_planned = 0;
  // The grid's strokes on the sheet (registration marks not counted), of
  // them found and found without a flag.
  int strokes = 0;
  int found = 0;
  int unflagged = 0;
  // Wall time of each stage, s: reading and decoding the photo, finding the
  // markers and their corners, fitting the homography and lens, the top
  // view (rendered on its own thread during the registration and the
  // extraction, whose wall time includes it), the footprints, the session's
  // commit.
  double decode_s = 0.0;
  double markers_s = 0.0;
  double homography_s = 0.0;
  double top_view_s = 0.0;
  double extraction_s = 0.0;
  double write_s = 0.0;
  double total_s = 0.0;
  // The process's CPU time over the same stages (every thread's), s; the
  // markers' includes the homography's, the extraction's the top view's.
  double decode_cpu_s = 0.0;
  double markers_cpu_s = 0.0;
  double extraction_cpu_s = 0.0;
  double write_cpu_s = 0.0;
  double total_cpu_s = 0.0;
  // The process's peak resident set at the end of each stage, bytes (where
  // the peak is reached).
  double decode_peak_bytes = 0.0;
  double markers_peak_bytes = 0.0;
  double extraction_peak_bytes = 0.0;
  double write_peak_bytes = 0.0;
  // The extraction's parts (patches, stages, refinement) in CPU time.
  ExtractionTiming extraction_timing;
  // The photo's size, px, and what it takes decoded as 8-bit RGB, bytes (the
  // yardstick of the calibration's peak memory).
  int width_px = 0;
  int height_px = 0;
  double decoded_rgb_bytes = 0.0;
  // False when the session already held exactly this calibration (the same
  // photo, the same results): the file was left as it was.
  bool written = true;

  // "sheet 0: 6/6 markers, 24/24 corners, RMS 0.11 px; 50 strokes, 50 found,
  // 49 unflagged; decode 0.31 s, markers 0.12 s, ..."
  std::string BriefReport() const;
};

// Calibrates sheet `sheet` of the session from the photo file at
// `photo_path`, through `writer`.
SheetCalibrationSummary CalibrateSheetPhoto(SessionWriter& writer, int sheet,
                                            const std::string& photo_path,
                                            const CalibrateOptions& options = {});

// Calibrates each (sheet, photo) in turn, one commit per sheet, calling
// `done` after each. When one fails, the error says which sheets were
// calibrated and saved and which were not (missing photo files are found
// before any work).
std::vector<SheetCalibrationSummary> CalibrateSheetPhotos(
    SessionWriter& writer, const std::vector<std::pair<int, std::string>>& photos, const CalibrateOptions& options,
    const std::function<void(const SheetCalibrationSummary&)>& done = nullptr);

// CalibrateSheetPhotos on the session file at `session_path`, its writer
// opened (SessionWriter, with `writer_options`) while the first photo is
// measured: the same results and errors, the check of the session's
// content hash beside the first photo's decode and markers.
std::vector<SheetCalibrationSummary> CalibrateSessionPhotos(
    const std::string& session_path, const SessionWriterOptions& writer_options,
    const std::vector<std::pair<int, std::string>>& photos, const CalibrateOptions& options,
    const std::function<void(const SheetCalibrationSummary&)>& done = nullptr);

// What the process has used so far: the wall time since it started
// (/proc/self/stat, 10 ms steps; loading its libraries included), its CPU
// time, user and system, s, and its peak resident set, bytes (getrusage).
struct ProcessUsage {
  double wall_s = 0.0;
  double cpu_s = 0.0;
  double peak_rss_bytes = 0.0;
};
ProcessUsage CurrentProcessUsage();

// Where a calibration's time and memory went, for `calibrate --timing`: per
// sheet each stage's wall time, the extraction's parts in CPU time, and the
// process's CPU time and peak memory against the decoded RGB photo.
std::string FormatCalibrationTiming(const std::vector<SheetCalibrationSummary>& sheets,
                                    const ProcessUsage& usage);

// The photos `sheet-K.{jpg,jpeg,png,tif,tiff}` in `dir`, by sheet; throws
// brushlab::Error naming the folder when it holds none.
std::vector<std::pair<int, std::string>> FindSheetPhotos(const std::string& dir);

// Accuracy of /footprints/auto against a truth.csv of the virtual robot.
struct EvaluationSummary {
  // Every stroke of the truth that dwelt against its automatic footprint.
  TruthComparisonSummary footprints;
  // Dwell position error (measured vs true), mm: median of |along|, |across|.
  double dwell_along_median_mm = 0.0;
  double dwell_across_median_mm = 0.0;

  std::string BriefReport() const;
};

EvaluationSummary EvaluateAgainstTruth(const std::string& session_path,
                                       const std::string& truth_csv, double bad_mm = 0.5);

// The calibration report as text: per sheet the homography, per stroke the
// quality and flags, the footprints to review.
std::string FormatCalibrationReport(const std::string& session_path);

}  // namespace brushlab
