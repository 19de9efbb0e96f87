#include "calibration/footprint_extraction.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iomanip>
#include <sstream>
#include <thread>

#include <time.h>

#include <opencv2/core.hpp>

#include "calibration/extraction/back_rays.h"
#include "calibration/extraction/checks.h"
#include "calibration/extraction/common.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/footprint_refinement.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/outline.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/extraction/tip.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

using namespace extraction;  // NOLINT: the stages' types and helpers

// The calling thread's CPU time, s.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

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

// The stages from the region on: outline, tip and bottom (refined where
// the tracing was flagged and a model explains it), checks and quality.
FootprintExtraction FinishFootprint(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                                    const Levels& levels, const DwellPosition& dwell, const FootprintRegion& region,
                                    const ExtractionOptions& o, FlagCollector flags, FootprintExtraction e,
                                    StrokeTiming* timing) {
  // The outline's tracing flags its own doubts apart: a model that explains
  // the pixels all round may answer them (refine_flagged).
  FlagCollector trace;
  const Outline outline = TraceOutline(patch, sides, blur, levels, dwell, region, o, &trace);
  e.edge_width_mm = outline.edge_width_mm;
  e.edge_fraction = outline.edge_fraction;
  e.outline_roughness_mm = outline.roughness_mm;
  if (trace.missing()) {
    flags.Merge(trace);
    return flags.Close(std::move(e));
  }
  FlagCollector shaping;
  FootprintShape shape = ShapeFootprint(patch, body, sides, blur, levels, dwell, outline.points, o, &shaping);
  // The tracing's doubts and the tip model's (irregular_outline, nothing
  // else) are answered alike, by a model that explains the pixels all
  // round, where they are doubts along the tip's axis: the model moves
  // its tip along its bisector alone, and its verdict says nothing of a
  // tip placed aside. So not a back flat across the wedge (the tip no
  // point: anywhere along it), nor a split tip (which prong?).
  // Nor a tip its pixels did not place (FootprintShape::tip_unseen): the
  // model's uniform ink sees a lighter end as the tip stage's cut does.
  const bool answers_tip = shape.tip_is_point && !shape.prongs.split && !shape.tip_unseen;
  const std::uint32_t doubts = trace.bits() | (answers_tip ? shaping.bits() : 0u);
  if (o.refine_flagged && !o.refine && doubts == kFlagIrregularOutline && !shaping.missing()) {
    const double refine_start = ThreadCpuSeconds();
    ExtractionOptions refining = o;
    refining.refine = true;
    FlagCollector refined_shaping;
    FootprintShape refined = ShapeFootprint(patch, body, sides, blur, levels, dwell, outline.measured_points, refining, &refined_shaping);
    timing->refinement_s += ThreadCpuSeconds() - refine_start;
    ++timing->refined;
    if (refined.refined && refined.verdict.explains_outline && !refined_shaping.missing()) {
      // A tip its pixels did not place stays flagged, on the traced points
      // or on the refinement's measured ones; a narrow cut's too, the
      // model's tip drawn back to where the lighter ink ends.
      const bool unseen = shape.tip_unseen;
      if (unseen && shape.tip_unseen_narrow) shaping.Raise(kFlagIrregularOutline, shape.tip_doubt);
      if (answers_tip && !refined.tip_unseen) {
        shaping = FlagCollector();
      } else if (!unseen) {
        shaping = std::move(refined_shaping);
        if (refined.tip_unseen && refined.tip_unseen_narrow) shaping.Raise(kFlagIrregularOutline, refined.tip_doubt);
      }
      shape = std::move(refined);
      trace = FlagCollector();
    } else if (refined.refined) {
      // Why the flag stands: what the model did not explain.
      trace.Raise(kFlagIrregularOutline, refined.verdict.BriefReport());
    }
  }
  flags.Merge(trace);
  flags.Merge(shaping);
  if (flags.missing()) return flags.Close(std::move(e));
  e.vertices = shape.vertices;
  e.tip_se_mm = shape.tip_se_mm;
  e.tip_misfit = shape.tip_misfit;
  e.tip_ink_beyond_mm = shape.tip_ink.beyond_tip_mm;
  e.tip_ink_se_mm = shape.tip_ink.apex_se_mm;

  CheckFootprint(patch, body, sides, levels, dwell, region, outline, shape, o.checks, &flags);
  if (flags.doubtful()) flags.Missing(kFlagIrregularOutline, "too uncertain to give");
  if (flags.missing()) return flags.Close(std::move(e));
  e.outline = std::move(shape.outline);
  e.found = true;
  e.quality = FootprintQuality(levels, dwell, outline, o);
  return flags.Close(std::move(e));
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
  FootprintRegion joined = region;
  JoinBack(rays, body, &joined);
  // The body's sides again clear of the footprint, the blur now known: the
  // outline's outer step where the footprint's back runs beside them.
  const BodySides beside = RefitBodySides(patch, sides, blur, joined.region, o.body);
  FootprintExtraction uncut = FinishFootprint(patch, body, beside, blur, levels, dwell, joined, o, flags, e, timing);
  if (uncut.found) return uncut;
  // Refused: where the dark region ran on behind the back the rays found
  // (dark, uneven body behind a faded tip), the footprint ahead of that
  // back, flagged.
  FlagCollector cut_flags = flags;
  if (!CutAtBack(rays, body, patch, uncut.why, &region, &cut_flags)) return uncut;
  FootprintExtraction cut = FinishFootprint(patch, body, beside, blur, levels, dwell, region, o, cut_flags, e, timing);
  return cut.found ? cut : uncut;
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
