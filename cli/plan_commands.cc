// plan: trajectories for characters from a footprint model, checked in
// simulation and on the virtual robot (planner/plan_job.h); report plan.

#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/planner_options.h"
#include "datasets/error.h"
#include "planner/plan_job.h"
#include "reports/plan_report.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct PlanArgs {
  std::vector<std::string> text_words;
  std::string text;
  std::string json;
  std::string image;
  double threshold = -1.0;
  std::string data_dir;
  std::string model;
  std::string output;
  std::string gcode;
  double size_mm = 100.0;
  std::string at;
  int per_column = 0;
  double gap_mm = 10.0;
  std::string robot_brush = "fresh";
  double px_per_mm = 10.0;
  std::string images;
  bool photo = false;
  bool no_compare = false;
  bool force = false;
  PlannerArgs planner;
};

void RunPlan(const PlanArgs& args) {
  if (args.model.empty() || args.output.empty()) {
    throw CLI::RequiredError("plan needs --model MODEL and -o PLAN");
  }
  PlanRequest request;
  request.text = args.text;
  for (const std::string& w : args.text_words) request.text += w;
  request.json_path = args.json;
  request.image_path = args.image;
  request.image.threshold = args.threshold;
  request.data_dir = args.data_dir;
  request.model_path = args.model;

  PlanJobOptions options;
  options.planner = MakePlannerOptions(args.planner);
  // The paper's two methods beside it (its Fig. 10), for the report.
  if (!args.no_compare) {
    options.compared = {MakePlannerOptions(args.planner, PlannerMethod::kWidth),
                        MakePlannerOptions(args.planner, PlannerMethod::kPaper)};
  }
  options.passage.size_mm = args.size_mm;
  options.passage.gap_mm = args.gap_mm;
  options.passage.per_column = args.per_column;
  if (!args.at.empty()) {
    const std::vector<double> at = ParseNumbers(args.at, 2, "--at", "X,Y in mm (e.g. 210,148.5)");
    options.first_character_mm = Vec2(at[0], at[1]);
  }
  options.check.simulation.px_per_mm = args.px_per_mm;
  options.check.robot_brush = args.robot_brush == "none" ? "" : args.robot_brush;
  options.check.writing.photo = args.photo;
  options.output = args.output;
  options.gcode = args.gcode;
  options.images_dir = args.images;
  options.replace = args.force;
  const PlanJobSummary summary = RunPlanJob(request, options);
  for (const std::string& w : summary.warnings) std::cerr << "brushlab: warning: " << w << "\n";
  std::cout << summary.Report();
}

}  // namespace

void RegisterPlanCommands(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* plan = app.add_subcommand(
      "plan", "5-DOF trajectories for characters from a footprint model, checked in simulation "
              "and by writing them with the virtual robot.");
  plan->add_option("CHARACTERS", args->text_words,
                   "The characters to write (from hanzi-writer-data), e.g. 永 or 永和九年.");
  plan->add_option("--text", args->text, "The same as CHARACTERS: a passage, written in columns "
                                         "right to left, top to bottom.");
  plan->add_option("--json", args->json, "One character from a JSON file in the hanzi-writer-data "
                                         "format (strokes: SVG paths, medians).");
  plan->add_option("--image", args->image,
                   "One character from an image of calligraphy (scan or photo from above, dark "
                   "ink on light paper, with a margin): skeleton paths become strokes.");
  plan->add_option("--threshold", args->threshold,
                   "--image: ink is darker than this grey level (default: Otsu's threshold).");
  plan->add_option("--data-dir", args->data_dir,
                   "hanzi-writer-data's folder (default: $BRUSHLAB_HANZI_DATA, else "
                   "node_modules/hanzi-writer-data of the source tree).");
  plan->add_option("--model", args->model, "The footprint model file (brushlab fit); required.");
  plan->add_option("-o,--output", args->output, "The plan file to write (HDF5); required.");
  plan->add_option("--gcode", args->gcode, "Also write the robot program (G-code) here.");
  plan->add_option("--size-mm", args->size_mm, "Side of each character's em box, mm.")
      ->capture_default_str();
  plan->add_option("--at", args->at, "X,Y: centre of the first character on the sheet, mm "
                                     "(default: the passage centred on the sheet).");
  plan->add_option("--per-column", args->per_column,
                   "Characters per column (0 = as many as fit on the sheet).")
      ->capture_default_str();
  plan->add_option("--gap-mm", args->gap_mm, "Gap between em boxes, mm.")->capture_default_str();
  plan->add_option("--robot-brush", args->robot_brush,
                   "Write the plan with the virtual robot holding this brush (fresh, worn or a "
                   "profile file) and compare; 'none' to skip.")
      ->capture_default_str();
  plan->add_option("--px-per-mm", args->px_per_mm, "Resolution of the comparison.")
      ->capture_default_str();
  plan->add_option("--images", args->images,
                   "Write overlays of target and ink here (simulated.png, robot.png: covered "
                   "grey, outlying red, missed blue) and the robot's sheet (robot-top-view.png).");
  plan->add_flag("--photo", args->photo,
                 "Compare the virtual robot's photo of the sheet (side view, blur, light, noise), "
                 "rectified, instead of its clean top view.");
  plan->add_flag("--no-compare", args->no_compare,
                 "Do not plan the paper's width and paper methods beside it for the report.");
  plan->add_flag("--force", args->force, "Replace the output files if they exist.");
  AddPlannerOptions(plan, args->planner);
  plan->footer(
      "Examples:\n"
      "  brushlab plan 永 --model model.h5 -o yong.h5 --gcode yong.ngc\n"
      "  brushlab plan --text 永和九年 --model model.h5 -o passage.h5 --size-mm 80\n"
      "  brushlab plan --json my-character.json --model model.h5 -o mine.h5 --at 200,150\n"
      "  brushlab plan 永 --model model.h5 -o paper.h5 --method paper\n"
      "  brushlab plan 口 --model model.h5 -o kou.h5 --gcode kou.ngc --corner-pause-s 0.5\n"
      "  brushlab plan --image scan.png --model model.h5 -o scan.h5 --size-mm 120\n"
      "  brushlab plan evaluate --model model.h5          # the fixed set, every method");
  plan->callback([plan, args] {
    if (plan->get_subcommands().empty()) RunPlan(*args);
  });

  AddPlanEvaluateCommand(plan);
  AddPlanOffsetEvaluateCommand(plan);

  // report plan: beside the other reports.
  CLI::App* report = nullptr;
  try {
    report = app.get_subcommand("report");
  } catch (const CLI::OptionNotFound&) {
    report = app.add_subcommand("report", "Pages a person reads.");
    report->require_subcommand(1);
  }
  struct ReportArgs {
    std::string plan;
    std::string output;
  };
  auto report_args = std::make_shared<ReportArgs>();
  CLI::App* report_plan = report->add_subcommand(
      "plan", "A page about a plan: target, simulated and robot-written character overlaid, the "
              "figures of the width-only, paper and default methods side by side, d and θ per "
              "stroke.");
  report_plan->add_option("PLAN", report_args->plan, "A plan file (brushlab plan).")->required();
  report_plan->add_option("-o,--output", report_args->output, "The report folder.")->required();
  report_plan->footer("Example:\n  brushlab report plan yong.h5 -o yong-report/");
  report_plan->callback([report_args] {
    const PlanFileData plan = ReadPlanFile(report_args->plan);
    const std::vector<std::string> files = WritePlanReport(plan, report_args->plan, report_args->output);
    std::cout << FormatPlanFigures(plan);
    std::cout << "wrote " << (fs::path(report_args->output) / "index.html").string() << " and "
              << files.size() - 1 << " other files\n";
  });
}

}  // namespace brushlab::cli
