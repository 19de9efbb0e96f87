#pragma once

// The tip and the bottom (internal to the calibration library). Blur
// rounds the tip: the rounded outline's extreme point lies inside the true
// one (by over a sigma at a sharp wedge). Beyond the rounding the sides are
// measured well; each is fitted by a quadratic u(v). Near the tip the
// footprint is taken as the region between them cut off at v_a, blurred by
// the measured blur, and v_a is fitted to the body's pixels around the tip
// (levels by least squares): a sharp wedge gives the apex where the sides
// meet, a blunt tip its extreme point. The bottom: the top of a parabola
// fitted to the front. Then the 8 vertices (datasets/footprint.h).

#include <string>
#include <vector>

#include "calibration/extraction/common.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/footprint_refinement.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/extraction/tip_ink.h"
#include "calibration/extraction/tip_prongs.h"
#include "calibration/footprint_extraction.h"
#include "datasets/footprint.h"

namespace brushlab::extraction {

// A side of the wedge near the tip, u = c0 + c1 x + c2 x^2, x = v - tip_v
// (frame mm).
struct TipSide {
  double c[3] = {0, 0, 0};
  double tip_v = 0;
  double At(double v) const {
    const double x = v - tip_v;
    return c[0] + c[1] * x + c[2] * x * x;
  }
};

// The standard error along v of where the sides `left` and `right` meet
// near row `v` (frame mm), extrapolated from the outline points they were
// fitted to: each side's normal matrix (sum of (1, x, x^2)(1, x, x^2)^T
// over its points) and its residual variance, each point's edge standard
// error at least, `points_per_independent` outline points sharing one
// error (the edges are alike over about the blur's length). NaN where a
// side's fit is singular.
double SidesCrossingSe(const TipSide& left, const TipSide& right, const cv::Matx33d normal[2],
                       const double residual_var[2], double edge_se_mm, double points_per_independent, double v);

// How the tip was placed: `fitted` by the fit of the tip's pixels
// (tip_fit.h), its standard error along v (else the cut's, given the
// sides) and its misfit; NaN where no model placed it.
struct TipEstimate {
  bool fitted = false;
  double se_mm = kNaN;
  double misfit = kNaN;
  // The sides fitted beside the tip meet there (the back is not flat
  // across the wedge): the tip is a point of the outline, wherever it lies
  // across (a bent tip's lies well aside of the bottom).
  bool point = false;
  // The tip's pixels did not place it along the axis, the sides fitted to
  // the outline did (`unseen` says how): they meet at or ahead of the
  // outline's own tip (the blur only ever draws a tip in: the apex is then
  // the outline's rounded point), or the cut ahead of where they meet lies
  // where the wedge is narrower than TipOptions::sides_min_width_blurs
  // blurs (its blurred inside never reaches the footprint's level: a cut
  // there and a lighter narrow end look alike, and the apex is taken
  // between the two). `se_mm` then holds the sides' extrapolation down to
  // where they meet (SidesCrossingSe) and, for a narrow cut, the interval
  // (`unseen_se_mm`, what the tip is flagged by; `se_mm` at least that).
  std::string unseen;
  double unseen_se_mm = kNaN;
  // The unseen tip a narrow cut (else the sides meet at the outline's tip).
  bool narrow_cut = false;
  // Why the fit did not place the tip, when !fitted.
  std::string failure;
};

// `outline` (frame mm) with its rounded tip given way to the apex found
// from the tip's pixels: the blurred-wedge model's cut along the sides
// fitted to the outline, then (TipOptions::fit_to_pixels) the sides and the
// cut fitted to the pixels (tip_fit.h), whose sides replace the rounded
// outline; unchanged where no
// model places it. Flags irregular_outline when the cut lies ahead of the
// outline's own tip, or the back is flat across the wedge. `estimate`
// (may be null): how the tip was placed.
std::vector<Point2> ModelTip(const Patch& patch, const StrokeBody& body, const Blur& blur, const Levels& levels,
                             const DwellPosition& dwell, std::vector<Point2> outline, const ExtractionOptions& options,
                             FlagCollector* flags, TipEstimate* estimate = nullptr);

// A split tip's rear prong's end (vertex 1), from its own pixels: the
// prong is a wedge of its own two sides (its outer side and its side of the
// notch, up to the notch's top), blurred, fitted to the pixels around its
// traced end clear of the body and of the other prong (tip_fit.h). Lines
// fitted to the traced outline's points on either side of the rear end
// are where the fit starts; the apex's standard error (`estimate->se_mm`,
// along the axis and across combined) is the fit's own. Returns `cut.rear`
// rejoined with the other prong (tip_prongs.h), its rounded end given way
// to the apex, or empty where the pixels do not place it (`estimate`'s
// failure says why).
std::vector<Point2> ModelRearProng(const Patch& patch, const StrokeBody& body, const Blur& blur, const Levels& levels,
                                   const DwellPosition& dwell, const TipProngs& prongs, const ProngCut& cut,
                                   const ExtractionOptions& options, TipEstimate* estimate);

// A split tip's rear prong's end (vertex 1) from the whole split tip's
// pixels: both prongs and the notch as the union of two blurred prongs
// whose bluntness is fitted (split_tip_fit.h), for a notch too shallow for
// the rear prong's wedge alone (the other prong's ink blurred across it).
// Each prong starts at its traced end, its side of the notch the line to
// the notch's top, its width reaching the outline where it comes level
// with the notch's top, from a nearly sharp end and from a rounded one
// (the better fit taken); the pixels reach from below the rear end to a few
// blurs beyond the notch's top, clear of the body. Returns `cut.rear`
// rejoined with the other prong, its rounded end given way to the rear
// apex, or empty where the pixels do not place it (`estimate`'s failure
// says why); `estimate->se_mm` is the fit's own (along and across).
std::vector<Point2> ModelSplitTip(const Patch& patch, const StrokeBody& body, const Blur& blur, const Levels& levels,
                                  const DwellPosition& dwell, const std::vector<Point2>& outline, const TipProngs& prongs,
                                  const ProngCut& cut, const ExtractionOptions& options, TipEstimate* estimate);

// The bottom, the extreme point of a front that is often blunt: the top of
// a parabola v(u) fitted to the front's points, not the single highest
// point (whose u is noise along a flat front); the highest point where the
// parabola does not fit.
Point2 FitBottom(const std::vector<Point2>& outline, const Patch& patch, const Blur& blur, const TipOptions& options);

// `outline` (frame mm) refined by a model of the footprint's pixels
// (footprint_refinement.h): the edges, the tip, the levels, the blur and a
// halo fitted at once, and how well it explains them; unchanged (!ok)
// where the fit fails.
struct RefinedOutline {
  std::vector<Point2> outline;
  bool ok = false;
  RefinementVerdict verdict;
};
RefinedOutline RefineOutline(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                             const DwellPosition& dwell, std::vector<Point2> outline, const RefinementOptions& options,
                             const RefinementVerdictOptions& verdict_options);

struct FootprintShape {
  std::vector<Point2> outline;  // with the tip model's apex, frame mm
  FootprintVertices vertices{};
  bool refined = false;         // the outline is the refinement's
  double tip_se_mm = kNaN;      // the tip's standard error along its axis, mm (NaN: not measured)
  double tip_misfit = kNaN;     // the tip's pixels' RMS residual over their noise (NaN: not fitted)
  bool tip_is_point = false;    // the tip's sides meet at it (TipEstimate::point)
  // The pixels did not place the tip, the sides only loosely
  // (TipEstimate::unseen): no model of uniform ink answers it. Flagged
  // (`tip_doubt` why) where the sides meet at the outline's tip; a narrow
  // cut's apex, halfway, only where the refinement is asked for the
  // tracing's doubts (FinishFootprint), as an unfitted cut's own standard
  // error flags nothing.
  bool tip_unseen = false;
  bool tip_unseen_narrow = false;
  std::string tip_doubt;
  TipProngs prongs;             // a split tip's prongs, vertex 1 the rear one's end (tip_prongs.h)
  double prong_lead_tolerance_mm = kNaN;  // the lead that tells the prongs' ends apart
  bool prongs_ambiguous = false;          // their ends not told apart (ProngsAmbiguous)
  bool rear_prong_modelled = false;       // vertex 1 the rear prong's own apex (ModelRearProng or ModelSplitTip)
  bool split_tip_modelled = false;        // ... placed by the whole split tip's model (ModelSplitTip)
  RefinementVerdict verdict;    // how well it explains the pixels, if refined
  TipInk tip_ink;               // the ink along the tip's axis (TipOptions::ink)
};

// The stage: the tip model, the model-based refinement of the outline
// (with ExtractionOptions::refine), the bottom and the vertices. Flags
// irregular_outline where the tip's pixels do not place it (with
// TipOptions::fit_to_pixels: its fit's standard error over
// TipOptions::max_apex_se_mm; or no model placed it); missing if the
// construction fails. With TipOptions::ink, the ink along the tip's axis
// measured (tip_ink.h) and a tip it goes on behind flagged. A split tip
// whose prongs' ends are told apart: vertex 1 the rear prong's own wedge's
// apex (ModelRearProng) where that wedge explains its pixels (misfit within
// RefinementVerdictOptions::max_misfit) and places it within
// max_apex_se_mm; else the whole split tip's rear end (ModelSplitTip)
// where its two prongs explain the pixels and place it alike; else the tip
// model of the whole back, flagged irregular_outline (no model of the split
// tip placed vertex 1).
FootprintShape ShapeFootprint(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                              const Levels& levels, const DwellPosition& dwell, const std::vector<Point2>& outline,
                              const ExtractionOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
