// plan refine: a new plan from a written plan's assessment
// (planner/plan_refinement.h).

#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>

#include "cli/commands.h"
#include "cli/refinement_options.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/model_file.h"
#include "datasets/provenance.h"
#include "modeling/model_io.h"
#include "planner/assessment_file.h"
#include "planner/plan_file.h"
#include "planner/plan_refinement.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct RefineArgs {
  std::string plan;
  std::string model;
  std::string output;
  std::vector<std::string> assessed;
  bool force = false;
  PlanRefinementOptions options;
};

void RunRefine(const RefineArgs& args) {
  // Everything checked before anything is written.
  if (fs::exists(args.output) && fs::equivalent(args.output, args.plan)) {
    throw Error(args.output + ": the refined plan must go to a new file, beside its parent");
  }
  if (!args.force && fs::exists(args.output)) {
    throw Error(args.output + ": exists; choose another name or pass --force to replace it");
  }
  if (fs::exists(args.output)) RefuseToReplaceOtherKind(args.output, "brushlab.plan");
  args.options.Check();
  const PlanFileData parent = ReadPlanFile(args.plan);
  const std::optional<Assessment> assessment = ReadAssessment(args.plan);
  if (!assessment) {
    throw Error(args.plan + ": the plan has no assessment (/assessment): write it, photograph "
                "it and run 'brushlab assess " + args.plan + " --image PHOTO' first");
  }
  std::vector<Assessment> assessments{*assessment};
  for (const std::string& copy : args.assessed) {
    std::optional<Assessment> other = ReadAssessment(copy);
    if (!other) throw Error(copy + ": the plan has no assessment (/assessment)");
    if (other->plan_id != parent.plan_id) {
      throw Error(copy + ": its assessment is of plan " + other->plan_id + ", not of " + args.plan +
                  " (" + parent.plan_id + "): --assessed takes copies of the same plan, each "
                  "assessed from the photo of another writing");
    }
    assessments.push_back(std::move(*other));
  }
  const ModelFileData model_file = ReadModelFile(args.model);
  const std::vector<std::uint8_t> bytes = ReadFileBytes(args.model);
  if (!parent.model_sha256.empty() && Sha256Hex(bytes.data(), bytes.size()) != parent.model_sha256) {
    throw Error(args.model + ": not the model the plan was made with (" + parent.model_file +
                ", SHA-256 " + parent.model_sha256.substr(0, 12) + "...)");
  }
  const FootprintModel model = ModelFromFileData(model_file);
  PlanRefinementSummary summary;
  const PlanFileData refined = RefinePlan(parent, args.plan, assessments, model, args.options, &summary);
  std::cout << "assessed: " << assessment->BriefReport() << "\n";
  std::cout << "refinement " << refined.refinement << ": " << summary.BriefReport() << "\n";
  std::cout << "simulated (model footprints): " << refined.figures.front().metrics.BriefReport() << "\n";
  WritePlanFile(args.output, refined, args.force);
  std::cout << "wrote " << args.output << " (parent " << args.plan << ")\n";
}

}  // namespace

void RegisterRefineCommand(CLI::App& app) {
  CLI::App* plan = app.get_subcommand("plan");
  auto args = std::make_shared<RefineArgs>();
  CLI::App* refine = plan->add_subcommand(
      "refine", "A new plan from a written plan's assessment: per sample, the pressure, "
                "inclination and position changed where the photo showed missed or outlying "
                "ink, within the model's training range and the machine's limits.");
  refine->add_option("PLAN", args->plan, "A plan with an assessment (brushlab assess).")->required();
  refine->add_option("--model", args->model, "The model the plan was made with.")->required();
  refine->add_option("-o,--output", args->output, "The refined plan file to write.")->required();
  refine->add_flag("--force", args->force, "Replace the output file if it exists.");
  refine->add_option("--assessed", args->assessed,
                     "Copies of PLAN each assessed from the photo of another writing of it: the "
                     "refinement corrects the writings' mean error (what repeats, not what scatters).");
  AddRefinementOptions(refine, args->options);
  refine->footer(
      "Examples:\n"
      "  brushlab assess yong.h5 --image photos/sheet-0.jpg\n"
      "  brushlab plan refine yong.h5 --model model.h5 -o yong-1.h5\n"
      "  cp yong.h5 yong-b.h5; brushlab assess yong-b.h5 --image photos-b/sheet-0.jpg\n"
      "  brushlab plan refine yong.h5 --assessed yong-b.h5 --model model.h5 -o yong-1.h5\n"
      "  brushlab write yong-1.h5 --robot tcp://127.0.0.1:23000   # then assess it again");
  refine->callback([args] { RunRefine(*args); });
}

}  // namespace brushlab::cli
