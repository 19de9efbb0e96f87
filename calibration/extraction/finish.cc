#include "calibration/extraction/finish.h"

#include <time.h>

#include <utility>

#include "calibration/extraction/checks.h"
#include "calibration/extraction/footprint_refinement.h"
#include "calibration/extraction/outline.h"
#include "calibration/extraction/tip.h"

namespace brushlab::extraction {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

FootprintExtraction FinishFootprint(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                                    const Levels& levels, const DwellPosition& dwell, const FootprintRegion& region,
                                    const ExtractionOptions& o, FlagCollector flags, const FlagCollector& answerable,
                                    FootprintExtraction e, FinishTiming* timing) {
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
  // The cut at the back the rays found (`answerable`) is answered alone,
  // where the outline traced on the cut region found its edges all round
  // and the tip model doubts nothing: answered together with the tracing's
  // doubts, the verdict let out the worn brush's footprints 0.37-0.41 mm
  // off at vertices 3 and 7 (`--scenario worn`, strokes 26 and 132). The
  // model then judges the cut, and the traced shape stays: moved by the
  // refinement, vertex 7 of another (stroke 94) went from 0.18 to 0.34 mm.
  const bool cut_alone = answerable.bits() != 0 && trace.bits() == 0 && shaping.bits() == 0;
  if (cut_alone) {
    trace = answerable;
  } else {
    flags.Merge(answerable);
  }
  const std::uint32_t doubts = trace.bits() | (answers_tip ? shaping.bits() : 0u);
  if (o.refine_flagged && !o.refine && doubts == kFlagIrregularOutline && !shaping.missing()) {
    const double refine_start = ThreadCpuSeconds();
    ExtractionOptions refining = o;
    refining.refine = true;
    FlagCollector refined_shaping;
    FootprintShape refined = ShapeFootprint(patch, body, sides, blur, levels, dwell, outline.measured_points, refining, &refined_shaping);
    timing->refinement_s += ThreadCpuSeconds() - refine_start;
    ++timing->refined;
    if (cut_alone) {
      if (refined.refined && refined.verdict.explains_outline && refined_shaping.bits() == 0 && answers_tip &&
          !refined.tip_unseen) {
        trace = FlagCollector();
      } else if (refined.refined) {
        trace.Raise(kFlagIrregularOutline, refined.verdict.BriefReport());
      }
    } else if (refined.refined && refined.verdict.explains_outline && !refined_shaping.missing()) {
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

FootprintExtraction FinishFromRegion(const Patch& patch, const StrokeBody& body, const BodySides& sides,
                                     const Blur& blur, const Levels& levels, const DwellPosition& dwell,
                                     FootprintRegion region, const BackRays& rays, const ExtractionOptions& o,
                                     const FlagCollector& flags, const FootprintExtraction& e, FinishTiming* timing) {
  FootprintRegion joined = region;
  JoinBack(rays, body, &joined);
  FootprintExtraction uncut =
      FinishFootprint(patch, body, sides, blur, levels, dwell, joined, o, flags, FlagCollector(), e, timing);
  if (uncut.found) return uncut;
  // Refused: where the dark region ran on behind the back the rays found
  // (dark, uneven body behind a faded tip), the footprint ahead of that
  // back, its cut a doubt.
  FlagCollector cut_doubt;
  if (!CutAtBack(rays, body, patch, uncut.why, &region, &cut_doubt)) return uncut;
  FootprintExtraction cut = FinishFootprint(patch, body, sides, blur, levels, dwell, region, o, flags, cut_doubt, e, timing);
  return cut.found ? cut : uncut;
}

}  // namespace brushlab::extraction
