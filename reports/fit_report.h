#pragma once

// The fit-error report of a footprint model (issue "footprint model", item
// 6): how well the model predicts the measured footprints of the sessions
// it was trained on (or of any other sessions), as one self-contained HTML
// page with inline SVG figures (no script, no network), a machine-readable
// summary.json and residuals.csv (one row per footprint and vertex).
//
// The page shows: per vertex and coordinate the RMS, max and 95th
// percentile of the error; a heat map of each vertex's error over the
// (d, θ) grid; measured and predicted footprints for a family over pressure
// at one inclination and over inclination at one pressure (paper Fig. 5);
// each vertex's predicted distance from the footprint centre over (d, θ)
// (paper Fig. 6); the cross-validation curve with the chosen order; the
// prediction's standard error; the outliers of a robust fit with their
// footprints; the training set and provenance.
//
// Errors are measured minus predicted, in the footprint frame, mm. The 95th
// percentile interpolates linearly between order statistics (the default
// of numpy.percentile): p = x[(n - 1) q] with fractional ranks interpolated.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "datasets/model_file.h"
#include "modeling/sideways_offset.h"
#include "modeling/training_set.h"

namespace brushlab {

struct FitReportOptions {
  // Folder for index.html, summary.json, residuals.csv (and report.pdf);
  // made if missing; those files are replaced, nothing else is touched.
  std::string output_dir;
  // Also print the page to report.pdf with a headless Chromium.
  bool pdf = false;
  // The Chromium to print with; empty: $BRUSHLAB_CHROMIUM, else `chromium`,
  // `chromium-browser` or `google-chrome` on PATH.
  std::string chromium;
  // Inclination of the footprint family over pressure, deg; NaN: the
  // data's inclination nearest the middle of its range.
  double family_inclination_deg = std::numeric_limits<double>::quiet_NaN();
  // Pressure of the family over inclination, mm; NaN: as above.
  double family_pressure_mm = std::numeric_limits<double>::quiet_NaN();
  // Footprints per family, >= 2.
  int family_size = 5;
  // Sessions whose brush or grid differ from the first are an error.
  bool strict = false;

  void Check() const;
};

// Error figures of one coordinate (signed residuals) or one vertex
// (distances), mm.
struct ErrorFigures {
  double rms_mm = 0.0;
  double max_mm = 0.0;
  double p95_mm = 0.0;
};

struct FitReportSummary {
  std::string html_path;
  std::string summary_path;
  std::string residuals_path;
  // Empty unless a PDF was asked for.
  std::string pdf_path;
  std::int64_t sessions = 0;
  std::int64_t footprints = 0;
  // Footprints outside the model's training range (extrapolated).
  std::int64_t out_of_range = 0;
  double total_rms_mm = 0.0;
  // 16: u1_mm, v1_mm, ..., v8_mm (|residual|).
  std::vector<ErrorFigures> coordinates;
  // 8: distance between measured and predicted vertex.
  std::vector<ErrorFigures> vertices;
  // Sessions of different grids were pooled.
  bool grids_pooled = false;
  // The model's sideways offset over its training range
  // (modeling/sideways_offset.h).
  SidewaysOffsetSummary sideways_offset;
  // Things a reader should know (changed sessions, pooled grids, brushes).
  std::vector<std::string> warnings;

  std::string BriefReport() const;
};

// The model's training sessions, found among the session files under the
// model file's folder by session id. Throws brushlab::Error naming the
// sessions it cannot find (and how to name them).
std::vector<std::string> FindTrainingSessions(const std::string& model_path,
                                              const ModelFileData& model);

// Reads the model and the sessions (the training sessions when `sessions`
// is empty), computes the residuals and writes the report. Throws
// brushlab::Error for an unreadable model or session, no usable footprints,
// or a PDF that could not be printed (the HTML and data files are written
// first, each replaced atomically).
FitReportSummary WriteFitReport(const std::string& model_path,
                                const std::vector<std::string>& sessions,
                                const FitReportOptions& options,
                                const TrainingProgress& progress = nullptr);

}  // namespace brushlab
