#pragma once

// The assessment's figure, measured on the virtual robot and printed by
// `brushlab assess evaluate` (never asserted as timings in tests): a plan
// written by the virtual robot, photographed as `robot sim` photographs its
// sheet (markers, perspective, lens blur, uneven light, paper texture,
// noise, JPEG) under several conditions, assessed from the photo; against
// the IoU of the robot's true ink (its clean top view, ink below half way
// between paper and the brush's body, as `plan` checks it).

#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "planner/assessment.h"
#include "planner/plan_file.h"
#include "planner/plan_program.h"
#include "planner/plan_refinement.h"

namespace brushlab {

// A photo condition: a name and the camera's options.
struct PhotoCondition {
  std::string name;
  PhotoOptions photo;
};

// The conditions of the figure: `robot sim`'s photo (24 MP JPEG, blur 1 px,
// vignette, light gradient, texture, noise), then heavier blur (and
// defocus), uneven light, noise, all three at once, and a lens.
std::vector<PhotoCondition> AssessmentPhotoConditions();

struct AssessmentEvaluationOptions {
  // The virtual robot's brush and its seed.
  VirtualWritingOptions writing;
  std::vector<PhotoCondition> conditions = AssessmentPhotoConditions();
  AssessmentOptions assessment;

  void Check() const;
};

struct AssessmentEvaluationRow {
  std::string condition;
  // From the true ink, and assessed from the photo.
  CoverageMetrics truth;
  CoverageMetrics assessed;
  // Pixels where the assessed ink and the true ink differ, per target pixel.
  double disagreement = 0.0;
  // The assessment's wall-clock and CPU time (decoding included), s.
  double seconds = 0.0;
  double cpu_seconds = 0.0;
  // The photo's size, px.
  int width_px = 0;
  int height_px = 0;

  double IouError() const { return assessed.iou() - truth.iou(); }
};

// The ink the virtual robot writes for the plan's program, truly (top view)
// and as assessed from its photo, for each condition. Throws
// brushlab::Error for a plan without a program or a sheet.
std::vector<AssessmentEvaluationRow> EvaluateAssessment(const PlanFileData& plan,
                                                        const std::string& plan_path,
                                                        const AssessmentEvaluationOptions& options);

// The layout the plan's program was made for (the sheet where the plan
// says, the default machine).
LayoutOptions PlanLayout(const PlanFileData& plan);

// The true ink of a virtual writing on `frame` and its photo (encoded as
// photo.format says), for the evaluations.
struct VirtualSheet {
  Mask true_ink;
  std::vector<std::uint8_t> photo_bytes;
};
VirtualSheet WriteAndPhotograph(const PlanFileData& plan, const std::string& plan_path,
                                const RasterFrame& frame, const VirtualWritingOptions& writing,
                                const PhotoOptions& photo);

// The closed loop (`brushlab assess loop`): the plan written by the virtual
// robot, photographed, assessed, refined from the assessment, written
// again, up to `refinements` times; each written sheet measured through the
// assessment of its photo (what the refinement sees) and, beside it, from
// the robot's true ink (what the refinement never sees).
struct ClosedLoopOptions {
  // The virtual robot; each writing uses the next seed (its placement
  // errors differ from one writing to the next, as a real robot's do).
  VirtualWritingOptions writing;
  // Writings of each plan, each photographed and assessed: the refinement
  // takes what repeats over them from what scatters (plan_refinement.h),
  // and the figures are their pooled areas. A lab writes a character more
  // than once; one writing's figure moves by 0.02-0.04 of IoU with the
  // worn brush's placement scatter, and a refinement from one writing
  // chases that scatter (README, the closed loop: 7 characters x 3 seeds
  // after two refinements, mean IoU 0.859 from one writing each, 0.864
  // from three; never-tuned seeds 0.846 -> 0.866).
  int writings = 3;
  PhotoOptions photo;
  AssessmentOptions assessment;
  PlanRefinementOptions refinement;
  int refinements = 2;
  // Where the plans (plan-0.h5 = a copy of the given plan, plan-1.h5, ...)
  // and photos go; a plan's second and later writings are assessed in
  // copies of it (plan-R-writing-W.h5), as `plan refine --assessed` takes
  // them.
  std::string work_dir;

  void Check() const;
};

struct ClosedLoopRow {
  int refinement = 0;
  std::string plan_file;
  // Pooled over the plan's writings (their areas' mean), and per writing.
  CoverageMetrics assessed;
  CoverageMetrics truth;
  std::vector<CoverageMetrics> assessed_writings;
  std::vector<CoverageMetrics> truth_writings;
  // The refinement that made this plan (none for the first).
  std::string refinement_summary;
  // Per writing, on average.
  double assess_seconds = 0.0;
};

std::vector<ClosedLoopRow> EvaluateClosedLoop(const std::string& plan_path,
                                              const FootprintModel& model,
                                              const ClosedLoopOptions& options);

}  // namespace brushlab
