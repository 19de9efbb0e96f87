#include "planner/assessment_evaluation.h"

#include <algorithm>
#include <filesystem>

#include "acquisition/virtual/brush_profile.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "planner/assessment_file.h"

namespace brushlab {

std::vector<PhotoCondition> AssessmentPhotoConditions() {
  std::vector<PhotoCondition> out;
  PhotoOptions base;  // robot sim's photo
  out.push_back({"robot sim's photo", base});
  PhotoOptions blur = base;
  blur.blur_sigma_px = 2.5;
  blur.defocus_radius_px = 2.0;
  out.push_back({"blur 2.5 px + defocus 2 px", blur});
  PhotoOptions light = base;
  light.vignette = 0.45;
  light.light_gradient = 0.4;
  out.push_back({"vignette 0.45, light gradient 0.4", light});
  PhotoOptions noise = base;
  noise.noise_sigma = 6.0;
  noise.paper_texture = 0.06;
  noise.jpeg_quality = 80;
  out.push_back({"noise 6, texture 0.06, JPEG 80", noise});
  PhotoOptions all = blur;
  all.vignette = light.vignette;
  all.light_gradient = light.light_gradient;
  all.noise_sigma = noise.noise_sigma;
  all.paper_texture = noise.paper_texture;
  all.jpeg_quality = noise.jpeg_quality;
  out.push_back({"all three", all});
  PhotoOptions lens = all;
  lens.k1 = -0.06;
  lens.k2 = 0.02;
  out.push_back({"all three + lens k1 -0.06 k2 0.02", lens});
  return out;
}

void AssessmentEvaluationOptions::Check() const {
  if (conditions.empty()) throw Error("assessment evaluation: no photo conditions");
  for (const PhotoCondition& c : conditions) c.photo.Check();
  assessment.Check();
}

LayoutOptions PlanLayout(const PlanFileData& plan) {
  LayoutOptions layout;
  layout.sheet_width_mm = plan.sheet_width_mm;
  layout.sheet_height_mm = plan.sheet_height_mm;
  layout.sheet_origin_x_mm = plan.sheet_origin_x_mm;
  layout.sheet_origin_y_mm = plan.sheet_origin_y_mm;
  return layout;
}

VirtualSheet WriteAndPhotograph(const PlanFileData& plan, const std::string& plan_path,
                                const RasterFrame& frame, const VirtualWritingOptions& writing,
                                const PhotoOptions& photo) {
  if (plan.program.empty()) throw Error(plan_path + ": the plan has no robot program (/program)");
  const SheetPlan sheet = PlanSheet(plan, plan_path);
  const LayoutOptions layout = PlanLayout(plan);
  std::vector<std::string> lines;
  for (const ProgramLineRecord& line : plan.program) lines.push_back(line.text);
  VirtualInk ink = RunOnVirtualRobot(lines, layout, writing);
  const BrushProfile profile = LoadBrushProfile(writing.brush);
  VirtualSheet out;
  const RenderedPhoto rendered = RenderSheetPhoto(sheet, ink.traces, profile, photo);
  out.photo_bytes = EncodePhoto(rendered.image, photo.format, photo.jpeg_quality);
  out.true_ink = InkOnRaster(std::move(ink), frame, writing).ink;
  return out;
}

std::vector<AssessmentEvaluationRow> EvaluateAssessment(const PlanFileData& plan,
                                                        const std::string& plan_path,
                                                        const AssessmentEvaluationOptions& options) {
  options.Check();
  SimulationOptions simulation;
  simulation.px_per_mm = options.assessment.px_per_mm;
  simulation.margin_mm = options.assessment.margin_mm;
  const RasterFrame frame = FrameFor(plan.strokes, simulation);
  const Mask target = RasteriseTarget(plan.strokes, frame);
  const SheetPlan sheet = PlanSheet(plan, plan_path);
  std::vector<AssessmentEvaluationRow> rows;
  for (const PhotoCondition& condition : options.conditions) {
    const VirtualSheet written =
        WriteAndPhotograph(plan, plan_path, frame, options.writing, condition.photo);
    const Assessment a = AssessPlanPhoto(plan, sheet, written.photo_bytes,
                                         "photo '" + condition.name + "'", options.assessment);
    AssessmentEvaluationRow row;
    row.condition = condition.name;
    row.truth = CompareMasks(target, written.true_ink);
    row.assessed = a.sheet.metrics;
    std::int64_t differ = 0;
    for (std::size_t i = 0; i < target.pixels.size(); ++i) {
      differ += (a.ink.pixels[i] != 0) != (written.true_ink.pixels[i] != 0);
    }
    row.disagreement = static_cast<double>(differ) / std::max<double>(1.0, static_cast<double>(target.Count()));
    row.seconds = a.seconds;
    row.cpu_seconds = a.cpu_seconds;
    row.width_px = condition.photo.width_px;
    row.height_px = condition.photo.height_px;
    rows.push_back(row);
  }
  return rows;
}

void ClosedLoopOptions::Check() const {
  photo.Check();
  assessment.Check();
  refinement.Check();
  if (refinements < 0) throw Error("closed loop: refinements must be >= 0");
  if (writings < 1) throw Error("closed loop: writings must be >= 1");
  if (work_dir.empty()) throw Error("closed loop: a work folder is needed");
}

namespace {

// The areas' mean over the writings.
CoverageMetrics Pooled(const std::vector<CoverageMetrics>& writings) {
  CoverageMetrics out;
  for (const CoverageMetrics& m : writings) {
    out.target_mm2 += m.target_mm2;
    out.ink_mm2 += m.ink_mm2;
    out.covered_mm2 += m.covered_mm2;
    out.outlying_mm2 += m.outlying_mm2;
    out.missed_mm2 += m.missed_mm2;
  }
  const double n = std::max<double>(1.0, static_cast<double>(writings.size()));
  out.target_mm2 /= n;
  out.ink_mm2 /= n;
  out.covered_mm2 /= n;
  out.outlying_mm2 /= n;
  out.missed_mm2 /= n;
  return out;
}

}  // namespace

std::vector<ClosedLoopRow> EvaluateClosedLoop(const std::string& plan_path,
                                              const FootprintModel& model,
                                              const ClosedLoopOptions& options) {
  namespace fs = std::filesystem;
  options.Check();
  fs::create_directories(options.work_dir);
  std::vector<ClosedLoopRow> rows;
  std::string path = (fs::path(options.work_dir) / "plan-0.h5").string();
  WritePlanFile(path, ReadPlanFile(plan_path), true);
  const PlanFileData first = ReadPlanFile(path);
  const SheetPlan sheet = PlanSheet(first, path);
  for (int r = 0; r <= options.refinements; ++r) {
    const PlanFileData plan = ReadPlanFile(path);
    SimulationOptions simulation;
    simulation.px_per_mm = options.assessment.px_per_mm;
    simulation.margin_mm = options.assessment.margin_mm;
    const RasterFrame frame = FrameFor(plan.strokes, simulation);
    const Mask target = RasteriseTarget(plan.strokes, frame);
    ClosedLoopRow row;
    row.refinement = r;
    row.plan_file = path;
    row.refinement_summary = plan.refinement_summary;
    std::vector<Assessment> assessments;
    for (int w = 0; w < options.writings; ++w) {
      VirtualWritingOptions writing = options.writing;
      writing.seed = options.writing.seed + static_cast<std::uint64_t>(r * options.writings + w);
      const VirtualSheet written = WriteAndPhotograph(plan, path, frame, writing, options.photo);
      const std::string name = "photo-" + std::to_string(r) + (w > 0 ? "-" + std::to_string(w) : "");
      const std::string photo_path = (fs::path(options.work_dir) / (name + ".jpg")).string();
      WriteTextFileAtomically(photo_path,
                              std::string(written.photo_bytes.begin(), written.photo_bytes.end()));
      Assessment a = AssessPlanPhoto(plan, sheet, written.photo_bytes, photo_path, options.assessment);
      a.photo_file = fs::path(photo_path).filename().string();
      std::string assessed_path = path;
      if (w > 0) {
        assessed_path = (fs::path(options.work_dir) /
                         ("plan-" + std::to_string(r) + "-writing-" + std::to_string(w) + ".h5"))
                            .string();
        WritePlanFile(assessed_path, plan, true);
      }
      WriteAssessment(assessed_path, a);
      row.assessed_writings.push_back(a.sheet.metrics);
      row.truth_writings.push_back(CompareMasks(target, written.true_ink));
      row.assess_seconds += a.seconds;
      assessments.push_back(std::move(a));
    }
    row.assess_seconds /= options.writings;
    row.assessed = Pooled(row.assessed_writings);
    row.truth = Pooled(row.truth_writings);
    rows.push_back(row);
    if (r == options.refinements) break;
    PlanRefinementSummary summary;
    const PlanFileData refined = RefinePlan(plan, path, assessments, model, options.refinement, &summary);
    path = (fs::path(options.work_dir) / ("plan-" + std::to_string(r + 1) + ".h5")).string();
    WritePlanFile(path, refined, true);
  }
  return rows;
}

}  // namespace brushlab
