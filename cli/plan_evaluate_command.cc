// plan evaluate: a fixed set of characters planned with each method and
// checked (planner/evaluation.h).

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "cli/planner_options.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/model_file.h"
#include "planner/evaluation.h"
#include "planner/glyph_image.h"
#include "planner/plan_job.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct EvaluateArgs {
  std::string model;
  std::string chars;
  std::string data_dir;
  std::string methods = "width,paper,inside";
  std::string robot_brush = "fresh";
  double size_mm = 100.0;
  double px_per_mm = 10.0;
  double hook_length_mm = PartCostOptions().hook_length_mm;
  int footprint_curve_points = SimulationOptions().footprint_curve_points;
  bool travel_heading = false;
  std::string csv;
  bool photo = false;
  bool glyphs = false;
  std::string font;
  PlannerArgs planner;
};

void RunEvaluate(const EvaluateArgs& args) {
  ModelFileData model_file;
  const FootprintModel model = LoadPlanningModel(args.model, &model_file);
  const std::string text = args.chars.empty() ? EvaluationCharacters() : args.chars;
  std::vector<Character> em;
  // Glyphs: the image spans more than the font's em square, so the em box
  // grows for the glyph's own em to be size_mm.
  double size_mm = args.size_mm;
  std::string source = "hanzi-writer-data";
  if (args.glyphs || !args.font.empty()) {
    GlyphImageOptions glyph;
    glyph.font_path = FindCjkFont(args.font);
    em = GlyphCharacters(text, glyph);
    size_mm = args.size_mm / GlyphEmFraction(glyph);
    source = "glyph images of " + fs::path(glyph.font_path).filename().string() +
             " read by the image input";
  } else {
    em = LoadHanziCharacters(text, FindHanziDataDir(args.data_dir));
  }
  // Each method keeps its own defaults for what the user did not set.
  std::vector<PlannerOptions> planners;
  std::stringstream in(args.methods);
  for (std::string name; std::getline(in, name, ',');) {
    planners.push_back(MakePlannerOptions(args.planner, StringToPlannerMethod(name)));
  }
  if (planners.empty()) throw Error("--methods: name at least one method");
  EvaluationOptions options;
  options.check.simulation.px_per_mm = args.px_per_mm;
  options.check.simulation.footprint_curve_points = args.footprint_curve_points;
  options.check.writing.follow_lean = !args.travel_heading;
  options.check.parts.hook_length_mm = args.hook_length_mm;
  options.check.robot_brush = args.robot_brush == "none" ? "" : args.robot_brush;
  options.check.writing.photo = args.photo;
  options.size_mm = size_mm;
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  const std::vector<MethodEvaluation> results = EvaluatePlannerMethods(
      em, model, LayoutOptions(), planners, options,
      [&](PlannerMethod method, std::size_t done, std::size_t total) {
        if (!terminal) return;
        std::cerr << "\r" << PlannerMethodToString(method) << " [" << done << "/" << total
                  << "]\033[K" << (done == total ? "\n" : "") << std::flush;
      });
  const bool robot = !options.check.robot_brush.empty();
  std::cout << "evaluation: " << em.size() << " characters of " << source << " at " << args.size_mm
            << " mm, model " << fs::path(args.model).filename().string()
            << (robot ? ", virtual robot brush " + options.check.robot_brush : "") << "\n";
  std::cout << FormatEvaluationTables(results, robot);
  if (!args.csv.empty()) {
    WriteTextFileAtomically(args.csv, EvaluationCsv(results));
    std::cout << "wrote " << args.csv << "\n";
  }
}

}  // namespace

void AddPlanEvaluateCommand(CLI::App* plan) {
  auto eval = std::make_shared<EvaluateArgs>();
  CLI::App* evaluate = plan->add_subcommand(
      "evaluate", "Plan a fixed set of characters with each method and print coverage, "
                  "outlying area and IoU, simulated and written by the virtual robot.");
  evaluate->add_option("--model", eval->model, "The footprint model file.")->required();
  evaluate->add_option("--chars", eval->chars,
                       "Characters to evaluate (default: the fixed set of 100 common characters).");
  evaluate->add_option("--data-dir", eval->data_dir, "hanzi-writer-data's folder.");
  evaluate->add_option("--methods", eval->methods, "Comma-separated methods.")->capture_default_str();
  evaluate->add_option("--robot-brush", eval->robot_brush,
                       "The virtual robot's brush, or 'none' for simulation only.")
      ->capture_default_str();
  evaluate->add_option("--size-mm", eval->size_mm, "Em box side, mm.")->capture_default_str();
  evaluate->add_option("--px-per-mm", eval->px_per_mm, "Resolution.")->capture_default_str();
  evaluate->add_option("--hook-length-mm", eval->hook_length_mm,
                       "Where the area is lost: a turn this close to a stroke's end, or a split "
                       "stroke's last part this short, is a hook, mm.")
      ->capture_default_str();
  evaluate->add_option("--footprint-curve-points", eval->footprint_curve_points,
                       "The simulated footprint: points per side segment of the curve through "
                       "its 8 vertices (1 = the 8-vertex polygon).")
      ->capture_default_str();
  evaluate->add_flag("--robot-travel-heading", eval->travel_heading,
                     "The virtual robot turns a moving footprint at once to each move's "
                     "direction instead of along the brush's lean (as before the lean).");
  evaluate->add_option("--csv", eval->csv, "Per character figures as CSV.");
  evaluate->add_flag("--photo", eval->photo,
                     "Compare the virtual robot's rectified photo instead of its top view.");
  evaluate->add_flag("--glyphs", eval->glyphs,
                     "Characters from images instead: each glyph rendered from a CJK font "
                     "(Noto Serif CJK of fonts-noto-cjk) and read by the image input, holes "
                     "included; its em square at --size-mm.");
  evaluate->add_option("--font", eval->font,
                       "The font for --glyphs (default: $BRUSHLAB_CJK_FONT, else Noto Serif CJK).");
  AddPlannerOptions(evaluate, eval->planner);
  evaluate->footer(
      "Examples:\n"
      "  brushlab plan evaluate --model model.h5\n"
      "  brushlab plan evaluate --model model.h5 --chars 永和九年 --methods inside --csv e.csv\n"
      "  brushlab plan evaluate --model model.h5 --robot-brush none   # simulation only\n"
      "  brushlab plan evaluate --model model.h5 --methods inside --hook-flick-mm 10 --corner turn\n"
      "  brushlab plan evaluate --model model.h5 --methods inside --corner-pause-s 0.5\n"
      "  brushlab plan evaluate --model model.h5 --glyphs --chars 国和书永口日田");
  evaluate->callback([eval] { RunEvaluate(*eval); });

}

}  // namespace brushlab::cli
