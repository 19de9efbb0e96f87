// assess, assess evaluate: a written sheet measured from its photo against
// the plan's targets (planner/assessment.h).

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "acquisition/virtual/sheet_renderer.h"
#include "cli/commands.h"
#include "cli/refinement_options.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/provenance.h"
#include "planner/assessment.h"
#include "planner/assessment_evaluation.h"
#include "planner/assessment_file.h"
#include "planner/plan_file.h"
#include "datasets/model_file.h"
#include "modeling/model_io.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct AssessArgs {
  std::string plan;
  std::string image;
  std::string overlay;
  double px_per_mm = 10.0;
  bool no_lens = false;
  bool force = false;
};

void RunAssess(const AssessArgs& args) {
  if (args.image.empty()) throw CLI::RequiredError("assess needs --image PHOTO");
  // Everything checked before anything is written.
  if (!args.overlay.empty() && !args.force && fs::exists(args.overlay)) {
    throw Error(args.overlay + ": exists; choose another name or pass --force to replace it");
  }
  const PlanFileData plan = ReadPlanFile(args.plan);
  const SheetPlan sheet = PlanSheet(plan, args.plan);
  AssessmentOptions options;
  options.px_per_mm = args.px_per_mm;
  options.homography.lens.self_calibrate = !args.no_lens;
  const std::vector<std::uint8_t> bytes = ReadFileBytes(args.image);
  Assessment a = AssessPlanPhoto(plan, sheet, bytes, args.image, options);
  a.photo_file = fs::path(args.image).filename().string();
  std::cout << a.Report();
  WriteAssessment(args.plan, a);
  std::cout << "wrote the assessment into " << args.plan << " (/assessment)\n";
  if (!args.overlay.empty()) {
    Image8 image;
    image.width = static_cast<std::uint64_t>(a.frame.width_px);
    image.height = static_cast<std::uint64_t>(a.frame.height_px);
    image.channels = 3;
    image.pixels = a.OverlayRgb();
    const std::vector<std::uint8_t> png = EncodePhoto(image, PhotoFormat::kPng);
    WriteTextFileAtomically(args.overlay, std::string(png.begin(), png.end()));
    std::cout << "wrote " << args.overlay << "\n";
  }
}

struct EvaluateArgs {
  std::string plan;
  std::string brush = "fresh";
  std::uint64_t seed = 1;
  std::string conditions;
};

void RunEvaluate(const EvaluateArgs& args) {
  const PlanFileData plan = ReadPlanFile(args.plan);
  AssessmentEvaluationOptions options;
  options.writing.brush = args.brush;
  options.writing.seed = args.seed;
  if (!args.conditions.empty()) {
    std::vector<PhotoCondition> chosen;
    for (const PhotoCondition& c : options.conditions) {
      if (c.name.find(args.conditions) != std::string::npos) chosen.push_back(c);
    }
    if (chosen.empty()) throw Error("--conditions '" + args.conditions + "' matches no condition");
    options.conditions = chosen;
  }
  std::cout << "assessment of " << args.plan << " (" << plan.text << ") written by the virtual "
            << "robot (brush " << args.brush << "), photographed as robot sim does; truth: the "
            << "robot's top view\n";
  std::cout << "photo                               | true: coverage outlying  IoU  | assessed: "
               "coverage outlying  IoU  | IoU error | pixels differing | seconds | CPU s\n";
  std::cout << std::fixed;
  for (const AssessmentEvaluationRow& r : EvaluateAssessment(plan, args.plan, options)) {
    std::cout << std::left << std::setw(35) << r.condition << std::right << " | " << std::setprecision(3)
              << std::setw(14) << r.truth.coverage() << " " << std::setw(8) << r.truth.outlying()
              << " " << std::setw(5) << r.truth.iou() << " | " << std::setw(18)
              << r.assessed.coverage() << " " << std::setw(8) << r.assessed.outlying() << " "
              << std::setw(5) << r.assessed.iou() << " | " << std::showpos << std::setprecision(4)
              << std::setw(9) << r.IouError() << std::noshowpos << " | " << std::setw(16)
              << r.disagreement << " | " << std::setprecision(2) << std::setw(7) << r.seconds
              << " | " << std::setw(5) << r.cpu_seconds << "\n";
  }
}

struct LoopArgs {
  std::string plan;
  std::string model;
  std::string brush = "worn";
  std::uint64_t seed = 1;
  int refinements = 2;
  int writings = ClosedLoopOptions().writings;
  std::string work_dir = "closed-loop";
  PlanRefinementOptions refinement;
};

void RunLoop(const LoopArgs& args) {
  const FootprintModel model = ModelFromFileData(ReadModelFile(args.model));
  ClosedLoopOptions options;
  options.writing.brush = args.brush;
  options.writing.seed = args.seed;
  options.refinements = args.refinements;
  options.writings = args.writings;
  options.work_dir = args.work_dir;
  options.refinement = args.refinement;
  std::cout << "closed loop: " << args.plan << " written by the virtual robot (brush " << args.brush
            << ", model " << fs::path(args.model).filename().string()
            << "), photographed as robot sim does, assessed, refined from the assessment\n";
  std::cout << "refinement | assessed: coverage outlying  IoU  | true ink: coverage outlying  IoU  "
               "| writings' true IoU | assess s | plan\n";
  std::cout << std::fixed;
  for (const ClosedLoopRow& r : EvaluateClosedLoop(args.plan, model, options)) {
    double lo = 1.0, hi = 0.0;
    for (const CoverageMetrics& m : r.truth_writings) {
      lo = std::min(lo, m.iou());
      hi = std::max(hi, m.iou());
    }
    std::cout << std::setw(10) << r.refinement << " | " << std::setprecision(3) << std::setw(18)
              << r.assessed.coverage() << " " << std::setw(8) << r.assessed.outlying() << " "
              << std::setw(5) << r.assessed.iou() << " | " << std::setw(18) << r.truth.coverage()
              << " " << std::setw(8) << r.truth.outlying() << " " << std::setw(5) << r.truth.iou()
              << " | " << std::setw(18) << (std::to_string(r.truth_writings.size()) + ": ") << lo
              << ".." << hi << " | " << std::setprecision(2) << std::setw(8) << r.assess_seconds
              << " | " << r.plan_file << "\n";
    if (!r.refinement_summary.empty()) std::cout << "           refined: " << r.refinement_summary << "\n";
  }
}

}  // namespace

void RegisterAssessCommand(CLI::App& app) {
  auto args = std::make_shared<AssessArgs>();
  CLI::App* assess = app.add_subcommand(
      "assess", "Measure a written sheet from its photo against the plan's targets: coverage, "
                "outlying area and IoU per sheet, character and stroke, where area was lost; "
                "stored in the plan file (/assessment).");
  assess->add_option("PLAN", args->plan, "The plan file that was written (brushlab plan, write).");
  assess->add_option("--image", args->image,
                     "The photo of the written sheet (PNG, JPEG or TIFF), markers in view.");
  assess->add_option("--overlay", args->overlay,
                     "Also write the overlay here (PNG: covered grey, outlying red, missed blue).");
  assess->add_option("--px-per-mm", args->px_per_mm, "Resolution of the comparison.")
      ->capture_default_str();
  assess->add_flag("--no-lens", args->no_lens,
                   "A plain homography: do not self-calibrate the lens from the markers.");
  assess->add_flag("--force", args->force, "Replace the overlay file if it exists.");
  assess->footer(
      "Examples:\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 --plan yong.h5 --out photos &\n"
      "  brushlab write yong.h5 --robot tcp://127.0.0.1:23000\n"
      "  brushlab assess yong.h5 --image photos/sheet-0.jpg --overlay yong-assessed.png\n"
      "  brushlab report plan yong.h5 -o yong-report/\n"
      "  brushlab assess evaluate --plan yong.h5 --brush worn");
  assess->callback([assess, args] {
    if (!assess->get_subcommands().empty()) return;
    if (args->plan.empty()) throw CLI::RequiredError("assess needs PLAN");
    RunAssess(*args);
  });

  auto eval = std::make_shared<EvaluateArgs>();
  CLI::App* evaluate = assess->add_subcommand(
      "evaluate", "The assessment against the truth: the plan written by the virtual robot, "
                  "photographed with blur, uneven light, noise and a lens, assessed; the IoU "
                  "from the photo beside the IoU of the robot's true ink, and the time.");
  evaluate->add_option("--plan", eval->plan, "A plan file with a program (brushlab plan).")->required();
  evaluate->add_option("--brush", eval->brush, "The virtual robot's brush (fresh, worn, a file).")
      ->capture_default_str();
  evaluate->add_option("--seed", eval->seed, "The virtual robot's seed.")->capture_default_str();
  evaluate->add_option("--conditions", eval->conditions,
                       "Only the photo conditions whose name contains this.");
  evaluate->footer(
      "Examples:\n"
      "  brushlab assess evaluate --plan yong.h5\n"
      "  brushlab assess evaluate --plan yong.h5 --brush worn --conditions lens");
  evaluate->callback([eval] { RunEvaluate(*eval); });

  auto loop = std::make_shared<LoopArgs>();
  CLI::App* loop_command = assess->add_subcommand(
      "loop", "The closed loop on the virtual robot: write, photograph, assess, refine "
              "(brushlab plan refine), up to N times; the written IoU through the assessment "
              "of each photo, and from the robot's true ink beside it.");
  loop_command->add_option("--plan", loop->plan, "The plan to start from (brushlab plan).")->required();
  loop_command->add_option("--model", loop->model, "The model it was planned with.")->required();
  loop_command->add_option("--brush", loop->brush, "The virtual robot's brush.")->capture_default_str();
  loop_command->add_option("--seed", loop->seed, "The first writing's seed (then +1 each).")
      ->capture_default_str();
  loop_command->add_option("--refinements", loop->refinements, "How many refinements.")
      ->capture_default_str();
  loop_command->add_option("--writings", loop->writings,
                           "Writings of each plan, each photographed and assessed; the refinement "
                           "corrects their mean (what repeats, not what scatters), the figures "
                           "pool them.")
      ->capture_default_str();
  loop_command->add_option("--work-dir", loop->work_dir, "Where the plans and photos go.")
      ->capture_default_str();
  AddRefinementOptions(loop_command, loop->refinement);
  loop_command->footer(
      "Examples:\n"
      "  brushlab plan 永 --model model.h5 -o yong.h5\n"
      "  brushlab assess loop --plan yong.h5 --model model.h5 --brush worn --refinements 2");
  loop_command->callback([loop] { RunLoop(*loop); });
}

}  // namespace brushlab::cli
