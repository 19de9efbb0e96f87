#pragma once

// Extracted footprints measured against a known truth (the virtual robot's
// brush): the one comparison behind the extraction benchmark, `calibrate
// evaluate` and the calibration tests, so that their figures mean the same.
//
// Per footprint: the distance of each of the 8 vertices from the true one
// (footprint frame, mm), its worst vertex, and whether it is a silent bad
// footprint (no flag, yet a vertex more than `bad_mm` off). Over many
// footprints: counts, the distribution of every vertex error (median, p95,
// max; a quantile is the order statistic nearest to q (n - 1)) over all
// footprints found and over the unflagged ones, and the median signed error
// per vertex (a bias shows there, not in the distances).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/footprint.h"

namespace brushlab {

// One footprint against its truth.
struct FootprintTruthError {
  int stroke = -1;
  // A footprint was extracted (its vertices are finite).
  bool found = false;
  // The extraction's flags (0 = none).
  std::uint32_t flags = 0;
  // Measured minus true, per vertex, footprint frame, mm (NaN if !found).
  std::array<Point2, 8> delta_mm{};
  // |delta| per vertex, mm (NaN if !found).
  std::array<double, 8> error_mm{};
  // The largest of error_mm, mm (NaN if !found).
  double worst_mm = 0.0;

  bool Unflagged() const { return found && flags == 0; }
};

// Compares one extracted footprint (NaN vertices when none was found) with
// the true one.
FootprintTruthError CompareWithTruth(int stroke, const FootprintVertices& measured,
                                     std::uint32_t flags, const FootprintVertices& truth);

struct TruthComparisonSummary {
  // The limit a footprint's worst vertex error must stay under unless it is
  // flagged, mm.
  double bad_mm = 0.5;
  int strokes = 0;    // footprints compared (with a truth)
  int found = 0;      // of them, extracted
  int unflagged = 0;  // found without a flag
  // Every vertex error of every footprint found, and of the unflagged ones, mm.
  std::vector<double> vertex_errors_mm;
  std::vector<double> unflagged_vertex_errors_mm;
  double median_mm = 0.0;
  double p95_mm = 0.0;
  double max_mm = 0.0;
  double unflagged_median_mm = 0.0;
  double unflagged_p95_mm = 0.0;
  // Unflagged footprints whose worst vertex error exceeds bad_mm.
  int silent_bad = 0;
  std::vector<int> silent_bad_strokes;
  // Median signed error per vertex (du, dv), mm.
  std::array<Point2, 8> median_delta_mm{};
  // Per bit of the extraction's flags (footprint_extraction.h), how many
  // footprints carry it (missing ones included).
  std::array<int, 32> flag_counts{};

  double FoundPercent() const { return strokes ? 100.0 * found / strokes : 0.0; }
  double UnflaggedPercent() const { return strokes ? 100.0 * unflagged / strokes : 0.0; }
  // "150/150 found, 148 unflagged (98.7 %); vertex error median 0.029 mm,
  // p95 0.100 mm, max 0.412 mm; unflagged median ... ; unflagged over 0.5 mm: 0;
  // flags: missing 1, irregular_outline 1" (the flags only when any)
  std::string BriefReport() const;
  // "median signed error per vertex (du, dv), mm: 1 (0.001, -0.002) 2 ..."
  std::string BiasReport() const;
  // "unflagged footprints over 0.5 mm: 12 40\n", or "" when there are none.
  std::string SilentBadReport() const;
};

// Collects footprint comparisons (of one photo or of many) into a summary.
class TruthComparison {
 public:
  explicit TruthComparison(double bad_mm = 0.5);

  // Compares and keeps one footprint; returns its comparison.
  FootprintTruthError Add(int stroke, const FootprintVertices& measured, std::uint32_t flags,
                          const FootprintVertices& truth);
  void Add(const FootprintTruthError& error);

  // The figures over everything added so far.
  TruthComparisonSummary Summary() const;

 private:
  double bad_mm_;
  std::vector<FootprintTruthError> footprints_;
};

}  // namespace brushlab
