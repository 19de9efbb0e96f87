#pragma once

// Refining a plan from what its assessment measured (`brushlab plan refine`):
// write, photograph, assess, refine, write again.
//
// Per planned sample, from its assessment (assessment.h SampleAssessment:
// the ink outside the target and the target missed nearest to it, left and
// right of travel), the displacement of each edge: the area over the stretch
// of stroke the sample stands for. Their sum is the width error (ink wider
// or narrower than the target), half their difference the centre error
// (ink shifted to one side); both are smoothed along the stroke, and the
// samples without an assessment take their neighbours'.
// Then:
//  - the brush's width response over the sheet (width_response.h: the
//    body's width errors against the model's width, a robust line): in the
//    body what it predicts at a sample's width is corrected whole, the rest
//    of the sample's error by the gain;
//  - the footprint's width is changed by that: minimum-norm steps in (d, θ)
//    on the model's analytic width derivatives (θ scaled as the planner
//    scales it, PlannerOptions::inclination_scale_deg) times the response's
//    1 + slope (the true brush's derivative), Newton-iterated on the
//    model's width;
//  - a stroke's first and last samples move along the stroke by what the
//    photo shows beyond its ends (correct_ends): a length error;
//  - the footprint's centre moves across the stroke by the centre error,
//    smoothed and rate-limited along the stroke (the robot turns the brush
//    to its direction of travel: a shift that changed fast would turn it);
//  - each step is bounded (PlanRefinementOptions), d and θ kept within the
//    model's training range and the planner's inclination bounds, the pose
//    within the machine's limits (acquisition/grid_plan.h LayoutOptions:
//    z, tilt, x, y); every bounded step is counted and reported;
//  - a sample whose tool point would not move forward is not written, and
//    (trim_ends) a stroke's ends too wide even at the smallest trained
//    pressure are not written.
// Several writings of the same plan (a lab writes a character more than
// once) separate what repeats from what scatters: each writing's errors are
// smoothed along the stroke, their mean is the systematic error, and their
// scatter over the writings (the robot's placement, the brush landing
// differently each time) its uncertainty: the mean averages an error drawn
// anew at each writing away instead of chasing it, and (scatter_z) a
// sample may be changed only by the part of the mean beyond scatter_z
// standard errors of it (a soft threshold).
// The new plan records its parent (plan_id and file) and the number of
// refinements; its robot program is made afresh (plan_program.h).

#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "modeling/footprint_model.h"
#include "planner/assessment.h"
#include "planner/plan_file.h"
#include "planner/width_response.h"

namespace brushlab {

struct PlanRefinementOptions {
  // Fraction of the measured error corrected in one refinement, (0, 1]: the
  // step uses the model's width derivative, not the true brush's, and a
  // full step overshoots (永, worn brush: 0.733 -> 0.768 -> 0.746 written
  // IoU at 1.0, -> 0.807 -> 0.811 at 0.5).
  double gain = 0.5;
  // Largest change in one refinement of d (mm), θ (deg) and the centre's
  // position across the stroke (mm), per sample.
  double max_pressure_step_mm = 1.5;
  double max_inclination_step_deg = 5.0;
  double max_shift_mm = 1.0;
  // The inclination's bounds (the planner's, PlannerOptions), deg, and the
  // weight of θ against d in the minimum-norm step, deg per mm.
  double min_inclination_deg = 5.0;
  double max_inclination_deg = 20.0;
  double inclination_scale_deg = 5.0;
  // An edge's displacement is taken as at most this, mm.
  double search_mm = 4.0;
  // The least stretch of stroke a sample stands for (its ends'), mm.
  double min_stretch_mm = 0.25;
  // The width errors are averaged along the stroke over +- this, mm; the
  // centre errors over +- shift_smoothing_mm, and the shift changes along
  // the stroke by at most max_shift_rate mm per mm of travel (the robot
  // turns the brush to the tool point's direction of travel: 0.05 turns it
  // by 3 deg).
  double smoothing_mm = 1.5;
  double shift_smoothing_mm = 4.0;
  double max_shift_rate = 0.05;
  // Errors smaller than this are left alone (the raster's resolution), mm.
  double dead_band_mm = 0.05;
  // A refined sample whose tool point advances less than this along its
  // heading from the previous one written is not written, mm; < 0 = every
  // sample is written. A change of d moves the tool point along the stroke
  // (c_v grows with d); where it stops or steps back the robot dwells and
  // the ink spreads into a blob (`assess loop --refinements 2`, IoU of the
  // true ink after two refinements, every sample written -> these dropped:
  // worn brush 国 0.885 -> 0.886, 和 0.861 -> 0.888, 永 0.827 -> 0.823;
  // fresh brush 永 0.805 -> 0.861).
  double min_advance_mm = 0.05;
  // The first and last samples of a stroke that the photo shows too wide by
  // more than trim_width_error_mm (mm) even at the smallest trained pressure
  // are not written: the brush touches down later and lifts earlier (the
  // ink at a corner or a narrowing end that no trained footprint fits).
  // Off by default: `assess loop --brush worn --refinements 2`, 7
  // characters x 3 seeds, mean written IoU 0.859 -> 0.861 (永 0.845 ->
  // 0.855), within the seeds' spread; without the worn brush's placement
  // scatter 0.887 -> 0.882.
  bool trim_ends = false;
  double trim_width_error_mm = 0.3;
  // With several writings: the mean error is corrected only beyond this
  // many of its standard errors (the writings' standard deviation over the
  // square root of their number); 0 = the plain mean. With the worn brush
  // the systematic errors are mostly larger than the scatter, and the
  // threshold only slows the correction (`assess loop --writings 3`, 7
  // characters after two refinements, mean IoU at 0 / 1: tune seeds 0.864
  // / 0.863, never-tuned seeds 0.866 / 0.864); it is there to hold a plan
  // still where the writings disagree.
  double scatter_z = 0.0;
  // The brush's width response fitted over the sheet (width_response.h):
  // the part of each sample's width error that the line through all the
  // body's errors predicts at its width is corrected whole (not by the
  // gain: it is measured on hundreds of samples, and the step uses the
  // brush's own derivative, 1 + slope times the model's), the rest by the
  // gain. Off: every error by the gain on the model's derivative.
  bool fit_width_response = true;
  WidthResponseOptions response;
  // The response's derivative scale 1 + slope is held within these (a brush
  // widening less than half or more than twice as fast as the model says is
  // not the brush the model was fitted to; beyond, the fit is no guide).
  double min_response_scale = 0.5;
  double max_response_scale = 2.0;
  // Newton iterations of a width step on the model's width (1 = the linear
  // step on the derivative at the planned d).
  int width_step_iterations = 3;
  // A stroke's first and last samples move along the stroke by what the
  // photo shows beyond its ends (SampleAssessment's beyond areas over the
  // footprint's width, by the gain), at most max_end_shift_mm in one
  // refinement: the ink that falls short of a target's end or runs past
  // it is a length, not a width, error.
  bool correct_ends = true;
  double max_end_shift_mm = 2.0;

  void Check() const;
};

struct PlanRefinementSummary {
  int samples = 0;
  // Writings of the plan the errors were measured on.
  int writings = 1;
  // Sample measurements across (both sides, over every writing), and
  // samples changed.
  int measured = 0;
  int changed = 0;
  // Steps cut to PlanRefinementOptions' bounds, and values held at the model's
  // training range, the inclination bounds or the machine's limits.
  int bounded_steps = 0;
  int at_range_edge = 0;
  int at_machine_limit = 0;
  // Samples not written because their tool point would not move forward.
  int dropped = 0;
  // Samples not written at a stroke's ends (PlanRefinementOptions::trim_ends).
  int trimmed = 0;
  // Stroke ends moved along the stroke (correct_ends) and their mean |move|, mm.
  int ends_moved = 0;
  double mean_abs_end_shift_mm = 0.0;
  // Mean width and centre error measured, mm (ink minus target), and mean
  // |Δd| (mm), |Δθ| (deg), |shift| (mm) applied.
  double mean_width_error_mm = 0.0;
  double mean_abs_centre_error_mm = 0.0;
  double mean_abs_pressure_step_mm = 0.0;
  double mean_abs_inclination_step_deg = 0.0;
  double mean_abs_shift_mm = 0.0;
  // With several writings: the mean standard error of the smoothed width
  // and centre errors, mm, and the samples whose width or centre error lay
  // within scatter_z of them (left alone, or only partly changed).
  double mean_width_se_mm = 0.0;
  double mean_centre_se_mm = 0.0;
  int within_scatter = 0;
  // The brush's width response over the sheet and the derivative scale the
  // steps used (1 + slope, held within the options' bounds).
  WidthResponse response;
  double derivative_scale = 1.0;

  std::string BriefReport() const;
};

// The refined plan (a new plan_id, parent recorded, program made afresh,
// the simulated figures of `model`, no writing record, no assessment).
// `assessment` must be of `parent` (its plan_id). Throws brushlab::Error
// naming `parent_path` for an assessment of another plan, a plan without
// samples or sheet.
PlanFileData RefinePlan(const PlanFileData& parent, const std::string& parent_path,
                        const Assessment& assessment, const FootprintModel& model,
                        const PlanRefinementOptions& options, PlanRefinementSummary* summary);

// The same from the assessments of several writings of `parent` (each of
// its plan_id; at least one).
PlanFileData RefinePlan(const PlanFileData& parent, const std::string& parent_path,
                        const std::vector<Assessment>& assessments, const FootprintModel& model,
                        const PlanRefinementOptions& options, PlanRefinementSummary* summary);

}  // namespace brushlab
