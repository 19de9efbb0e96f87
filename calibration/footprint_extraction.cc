#include "calibration/footprint_extraction.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iomanip>
#include <sstream>
#include <thread>

#include <opencv2/core.hpp>

#include "calibration/extraction/back_rays.h"
#include "calibration/extraction/common.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/finish.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

using namespace extraction;  // NOLINT: the stages' types and helpers

// One worker's share of ExtractionTiming, summed into it at the end;
// ExtractOne adds the patches' and the refinement's time, its caller the
// stroke's whole time to `total_s`.
struct StrokeTiming {
  double total_s = 0.0;
  double patches_s = 0.0;
  double refinement_s = 0.0;
  int refined = 0;
};

// A footprint not measured yet: NaN vertices and quality, the planned
// dwell position.
FootprintExtraction Unmeasured(const PlannedStroke& stroke) {
  FootprintExtraction e;
  e.stroke = stroke.stroke;
  for (Point2& p : e.vertices) p = {kNaN, kNaN};
  e.quality = kNaN;
  e.dwell_x_mm = stroke.x_mm;
  e.dwell_y_mm = stroke.y_mm;
  e.reference_end_offset_across_mm = kNaN;
  e.reference_along_mm = kNaN;
  return e;
}

// The extraction of one stroke, stage by stage (calibration/extraction/).
// Each stage raises its flags through `flags`; a stage that cannot go on
// marks the footprint missing, and what the stages measured until then
// stays in the result.
FootprintExtraction ExtractOne(const cv::Mat& image, const SheetHomography& h, const PlannedStroke& stroke,
                               double reference_offset_mm, double reference_length_mm, const ExtractionOptions& o,
                               StrokeTiming* timing) {
  const double start = ThreadCpuSeconds();
  FootprintExtraction e = Unmeasured(stroke);
  FlagCollector flags;

  const Patch patch = SamplePatch(image, h, stroke, reference_offset_mm, reference_length_mm, o, &flags);
  timing->patches_s += ThreadCpuSeconds() - start;
  if (flags.missing()) return flags.Close(std::move(e));
  const StrokeBody body = SegmentStroke(patch, stroke, o.body, &flags);
  if (flags.missing()) return flags.Close(std::move(e));
  const BodySides sides = FindBodySides(patch, body, stroke, o.body, &flags);
  if (flags.missing()) return flags.Close(std::move(e));

  const ReferenceLine line = FindReferenceLine(patch, body, reference_offset_mm, reference_length_mm, o.reference);
  const DwellPosition dwell = PlaceDwell(stroke, sides, line, o, &flags);
  e.offset_across_mm = dwell.u_origin_mm;
  e.body_centre_offset_mm = dwell.u_path_mm;
  e.offset_along_mm = dwell.v_mm;
  e.reference_end_offset_across_mm = dwell.reference_end_offset_across_mm;
  e.reference_along_mm = line.v_mm;
  e.dwell_x_mm = dwell.x_mm;
  e.dwell_y_mm = dwell.y_mm;

  const Blur blur = MeasureBlur(patch, sides, o.body, &flags);
  if (flags.missing()) return flags.Close(std::move(e));
  const Levels levels = MeasureLevels(patch, body, sides, blur, o, &flags);
  e.contrast_snr = levels.contrast_snr;
  if (flags.missing()) return flags.Close(std::move(e));

  FootprintRegion region = FindDarkRegion(patch, body, blur, levels, o, &flags);
  if (flags.missing()) return flags.Close(std::move(e));
  const BackRays rays = FindBackAlongRays(patch, body, sides, blur, levels, dwell, o.rays);
  FinishTiming finishing;
  FootprintExtraction out = FinishFromRegion(patch, body, sides, blur, levels, dwell, std::move(region), rays, o, flags,
                                             e, &finishing);
  timing->refinement_s += finishing.refinement_s;
  timing->refined += finishing.refined;
  return out;
}

}  // namespace

std::vector<std::string> FootprintFlagNames() {
  return {"missing",        "low_contrast",       "reference_not_found",
          "touches_other_ink", "far_from_plan",   "irregular_outline",
          "reference_disagrees", "multiple_footprints", "not_photographed"};
}

std::string FootprintFlagsToString(std::uint32_t flags) {
  const auto names = FootprintFlagNames();
  std::string s;
  for (std::size_t b = 0; b < names.size(); ++b) {
    if (flags & (1u << b)) s += (s.empty() ? "" : "|") + names[b];
  }
  return s;
}

void ExtractionOptions::Check() const {
  if (!(patch_px_per_mm >= 4 && patch_px_per_mm <= 64)) {
    throw Error("ExtractionOptions: patch_px_per_mm must be in [4, 64]");
  }
  if (!(side_margin_mm > 0 && end_margin_mm > 0)) throw Error("ExtractionOptions: margins must be > 0");
  if (!(max_plan_offset_mm > 0)) throw Error("ExtractionOptions: max_plan_offset_mm must be > 0");
  if (!(max_edge_se_mm > 0)) throw Error("ExtractionOptions: max_edge_se_mm must be > 0");
  if (!(reference_tolerance_mm > 0)) throw Error("ExtractionOptions: reference_tolerance_mm must be > 0");
  if (!(min_edge_fraction >= 0 && min_edge_fraction <= 1)) {
    throw Error("ExtractionOptions: min_edge_fraction must be in [0, 1]");
  }
  if (!(smoothing_mm >= 0)) throw Error("ExtractionOptions: smoothing_mm must be >= 0");
  if (!(max_outline_gap_mm > 0)) throw Error("ExtractionOptions: max_outline_gap_mm must be > 0");
  if (!(max_gap_sag_mm > 0)) throw Error("ExtractionOptions: max_gap_sag_mm must be > 0");
  if (!(max_outline_roughness_mm >= 0)) throw Error("ExtractionOptions: max_outline_roughness_mm must be >= 0");
  if (!(max_concavity_mm > 0)) throw Error("ExtractionOptions: max_concavity_mm must be > 0");
  if (!(max_across_offset_mm > 0)) throw Error("ExtractionOptions: max_across_offset_mm must be > 0");
  if (!(max_registered_across_mm > 0)) throw Error("ExtractionOptions: max_registered_across_mm must be > 0");
  if (!(max_registered_across_widths >= 0 && max_registered_across_widths < 0.5)) {
    throw Error("ExtractionOptions: max_registered_across_widths must be in [0, 0.5)");
  }
  if (!(max_reference_along_mm > 0)) throw Error("ExtractionOptions: max_reference_along_mm must be > 0");
  if (threads < 0) throw Error("ExtractionOptions: threads must be >= 0");
  patch.Check();
  body.Check();
  reference.Check();
  levels.Check();
  dark.Check();
  rays.Check();
  outline.Check();
  tip.Check();
  checks.Check();
  refinement.Check();
  verdict.Check();
}

std::vector<FootprintExtraction> ExtractFootprints(const Image8& gray,
                                                   const SheetHomography& homography,
                                                   const std::vector<PlannedStroke>& strokes,
                                                   double reference_offset_mm,
                                                   double reference_length_mm,
                                                   const ExtractionOptions& options,
                                                   ExtractionTiming* timing) {
  options.Check();
  const auto wall_start = std::chrono::steady_clock::now();
  THROW_CHECK(gray.channels == 1);
  const cv::Mat image(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8U,
                      const_cast<std::uint8_t*>(gray.pixels.data()));
  std::vector<FootprintExtraction> out(strokes.size());
  std::atomic<std::size_t> next{0};
  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<StrokeTiming> worker_timing(static_cast<std::size_t>(threads));
  // An exception in a worker thread would end the process: the stroke is
  // given as missing, with the reason, and the others are extracted.
  const auto work = [&](int worker) {
    StrokeTiming* clock = &worker_timing[static_cast<std::size_t>(worker)];
    for (std::size_t i = next++; i < strokes.size(); i = next++) {
      const double start = ThreadCpuSeconds();
      try {
        out[i] = ExtractOne(image, homography, strokes[i], reference_offset_mm, reference_length_mm,
                            options, clock);
      } catch (const std::exception& e) {
        FootprintExtraction& failed = out[i] = FootprintExtraction();
        failed.stroke = strokes[i].stroke;
        for (Point2& p : failed.vertices) p = {kNaN, kNaN};
        failed.quality = kNaN;
        failed.dwell_x_mm = strokes[i].x_mm;
        failed.dwell_y_mm = strokes[i].y_mm;
        failed.reference_end_offset_across_mm = kNaN;
        failed.reference_along_mm = kNaN;
        failed.flags = kFlagMissing;
        failed.why = std::string("extraction failed: ") + e.what();
        std::replace(failed.why.begin(), failed.why.end(), '\n', ' ');
      }
      clock->total_s += ThreadCpuSeconds() - start;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
  if (timing != nullptr) {
    *timing = ExtractionTiming();
    for (const StrokeTiming& w : worker_timing) {
      timing->patches_cpu_s += w.patches_s;
      timing->stages_cpu_s += w.total_s - w.patches_s - w.refinement_s;
      timing->refinement_cpu_s += w.refinement_s;
      timing->refined += w.refined;
      timing->worker_cpu_s.push_back(w.total_s);
    }
    timing->threads = threads;
    timing->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  }
  return out;
}

std::string ExtractionTiming::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << threads << " threads, wall " << wall_s << " s; CPU: patches "
      << patches_cpu_s << " s, stages " << stages_cpu_s << " s, refinement " << refinement_cpu_s << " s ("
      << refined << " strokes)";
  for (std::size_t t = 0; t < worker_cpu_s.size(); ++t) {
    out << (t == 0 ? "; per thread " : ", ") << worker_cpu_s[t];
  }
  if (!worker_cpu_s.empty()) out << " s";
  return out.str();
}

std::string ExtractionBriefReport(const std::vector<FootprintExtraction>& extractions) {
  int found = 0, clean = 0;
  std::vector<double> quality;
  for (const auto& e : extractions) {
    found += e.found;
    clean += e.found && e.flags == 0;
    if (e.found) quality.push_back(e.quality);
  }
  std::ostringstream out;
  out.precision(3);
  out << found << "/" << extractions.size() << " found, " << clean << " unflagged, median quality "
      << (quality.empty() ? kNaN : UpperMedian(quality));
  return out.str();
}

}  // namespace brushlab
