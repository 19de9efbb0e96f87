#include "calibration/truth_comparison.h"

#include "calibration/footprint_extraction.h"
#include "datasets/statistics.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

FootprintTruthError CompareWithTruth(int stroke, const FootprintVertices& measured,
                                     std::uint32_t flags, const FootprintVertices& truth) {
  FootprintTruthError e;
  e.stroke = stroke;
  e.flags = flags;
  e.found = std::all_of(measured.begin(), measured.end(), [](const Point2& p) {
    return std::isfinite(p.u) && std::isfinite(p.v);
  });
  if (!e.found) {
    e.delta_mm.fill({kNaN, kNaN});
    e.error_mm.fill(kNaN);
    e.worst_mm = kNaN;
    return e;
  }
  e.worst_mm = 0.0;
  for (int k = 0; k < 8; ++k) {
    e.delta_mm[k] = {measured[k].u - truth[k].u, measured[k].v - truth[k].v};
    e.error_mm[k] = std::hypot(e.delta_mm[k].u, e.delta_mm[k].v);
    e.worst_mm = std::max(e.worst_mm, e.error_mm[k]);
  }
  return e;
}

TruthComparison::TruthComparison(double bad_mm) : bad_mm_(bad_mm) {}

FootprintTruthError TruthComparison::Add(int stroke, const FootprintVertices& measured,
                                         std::uint32_t flags, const FootprintVertices& truth) {
  FootprintTruthError e = CompareWithTruth(stroke, measured, flags, truth);
  footprints_.push_back(e);
  return e;
}

void TruthComparison::Add(const FootprintTruthError& error) { footprints_.push_back(error); }

TruthComparisonSummary TruthComparison::Summary() const {
  TruthComparisonSummary s;
  s.bad_mm = bad_mm_;
  std::array<std::vector<double>, 8> du, dv;
  for (const FootprintTruthError& e : footprints_) {
    ++s.strokes;
    for (int bit = 0; bit < 32; ++bit) s.flag_counts[static_cast<std::size_t>(bit)] += (e.flags >> bit) & 1u;
    if (!e.found) continue;
    ++s.found;
    for (int k = 0; k < 8; ++k) {
      s.vertex_errors_mm.push_back(e.error_mm[k]);
      if (e.flags == 0) s.unflagged_vertex_errors_mm.push_back(e.error_mm[k]);
      du[k].push_back(e.delta_mm[k].u);
      dv[k].push_back(e.delta_mm[k].v);
    }
    if (e.flags != 0) continue;
    ++s.unflagged;
    if (e.worst_mm > bad_mm_) {
      ++s.silent_bad;
      s.silent_bad_strokes.push_back(e.stroke);
    }
  }
  s.median_mm = Quantile(s.vertex_errors_mm, 0.5);
  s.p95_mm = Quantile(s.vertex_errors_mm, 0.95);
  s.max_mm = Quantile(s.vertex_errors_mm, 1.0);
  s.unflagged_median_mm = Quantile(s.unflagged_vertex_errors_mm, 0.5);
  s.unflagged_p95_mm = Quantile(s.unflagged_vertex_errors_mm, 0.95);
  for (int k = 0; k < 8; ++k) s.median_delta_mm[k] = {Quantile(du[k], 0.5), Quantile(dv[k], 0.5)};
  return s;
}

std::string TruthComparisonSummary::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << found << "/" << strokes << " found, " << unflagged
      << " unflagged (" << std::setprecision(1) << UnflaggedPercent() << " %)" << std::setprecision(3)
      << "; vertex error median " << median_mm << " mm, p95 " << p95_mm << " mm, max " << max_mm
      << " mm; unflagged median " << unflagged_median_mm << " mm, p95 " << unflagged_p95_mm
      << " mm; unflagged over " << bad_mm << " mm: " << silent_bad;
  for (int stroke : silent_bad_strokes) out << " " << stroke;
  // Which checks flag most: where the extraction loses its yield.
  const std::vector<std::string> names = FootprintFlagNames();
  std::string flags;
  for (std::size_t bit = 0; bit < names.size(); ++bit) {
    if (flag_counts[bit] > 0) flags += (flags.empty() ? "" : ", ") + names[bit] + " " + std::to_string(flag_counts[bit]);
  }
  if (!flags.empty()) out << "; flags: " << flags;
  return out.str();
}

std::string TruthComparisonSummary::BiasReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "median signed error per vertex (du, dv), mm:";
  for (int k = 0; k < 8; ++k) {
    out << " " << k + 1 << " (" << median_delta_mm[k].u << ", " << median_delta_mm[k].v << ")";
  }
  return out.str();
}

std::string TruthComparisonSummary::SilentBadReport() const {
  if (silent_bad_strokes.empty()) return "";
  std::ostringstream out;
  out << "unflagged footprints over " << bad_mm << " mm:";
  for (int stroke : silent_bad_strokes) out << " " << stroke;
  out << "\n";
  return out.str();
}

}  // namespace brushlab
