// plan, plan evaluate: trajectories for characters from a footprint model,
// checked in simulation and on the virtual robot.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "cli/commands.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/model_file.h"
#include "datasets/provenance.h"
#include "modeling/model_io.h"
#include "planner/character.h"
#include "planner/evaluation.h"
#include "planner/glyph_image.h"
#include "planner/image_input.h"
#include "planner/plan_file.h"
#include "planner/plan_report.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct PlannerArgs {
  std::string method = "inside";
  double step_mm = 0.5;
  std::string lambdas = "1,0.8,0.5";
  double max_pressure_rate = -1.0;
  double max_inclination_rate = 0.0;
  double inside_tolerance_mm = PlannerOptions().inside_tolerance_mm;
  double width_margin_mm = PlannerOptions().width_margin_mm;
  double split_turn_deg = PlannerOptions().split_turn_deg;
  double extend_ends_mm = PlannerOptions().extend_ends_mm;
  bool centre_on_medial_axis = false;
  bool keep_ends = false;
  std::string range_policy = RangePolicyToString(PlannerOptions().range_policy);
};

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

PlanImage MakeImage(const std::string& name, const PlanCheck& check, const Mask& ink) {
  PlanImage image;
  image.name = name;
  image.width_px = check.frame.width_px;
  image.height_px = check.frame.height_px;
  image.rgb = OverlayImage(check.target, ink);
  return image;
}

// Overlays (covered grey, outlying red, missed blue) as PNG files.
// The overlay files WriteOverlays writes into its folder.
const std::vector<std::string>& OverlayNames() {
  static const std::vector<std::string> names = {"simulated.png", "robot.png", "robot-top-view.png"};
  return names;
}

// A PNG through a temporary and a rename: a reader sees the old picture or
// the whole new one.
void WritePngAtomically(const Image8& image, const std::string& path) {
  const std::vector<std::uint8_t> bytes = EncodePhoto(image, PhotoFormat::kPng);
  WriteTextFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

void WriteOverlays(const std::string& dir, const PlanCheck& check) {
  fs::create_directories(dir);
  const auto write = [&](const std::string& name, const Mask& ink) {
    Image8 image;
    image.width = static_cast<std::uint64_t>(check.frame.width_px);
    image.height = static_cast<std::uint64_t>(check.frame.height_px);
    image.channels = 3;
    image.pixels = OverlayImage(check.target, ink);
    const std::string path = (fs::path(dir) / name).string();
    WritePngAtomically(image, path);
    std::cout << "wrote " << path << "\n";
  };
  write("simulated.png", check.simulated);
  if (check.written) write("robot.png", *check.written);
  if (!check.written_grey.empty()) {
    Image8 grey;
    grey.width = static_cast<std::uint64_t>(check.frame.width_px);
    grey.height = static_cast<std::uint64_t>(check.frame.height_px);
    grey.pixels = check.written_grey;
    const std::string path = (fs::path(dir) / "robot-top-view.png").string();
    WritePngAtomically(grey, path);
    std::cout << "wrote " << path << "\n";
  }
}

std::vector<double> ParseNumbers(const std::string& text, std::size_t count, const std::string& flag,
                                 const std::string& example) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string field;
  while (std::getline(in, field, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != field.size() || !std::isfinite(v)) {
      throw Error(flag + " '" + text + "': expected " + example);
    }
    values.push_back(v);
  }
  if (values.size() != count) throw Error(flag + " '" + text + "': expected " + example);
  return values;
}

PlannerOptions MakePlannerOptions(const PlannerArgs& a) {
  PlannerOptions o;
  o.method = StringToPlannerMethod(a.method);
  o.medial.step_mm = a.step_mm;
  const std::vector<double> l = ParseNumbers(a.lambdas, 3, "--lambda", "L1,L2,L3 (e.g. 1,0.8,0.5)");
  o.lambda_distance = l[0];
  o.lambda_inclination = l[1];
  o.lambda_pressure = l[2];
  // The rate limit belongs to the default method; the paper's methods run
  // without it unless asked.
  o.max_pressure_rate = a.max_pressure_rate >= 0.0 ? a.max_pressure_rate
                        : o.method == PlannerMethod::kInside ? PlannerOptions().max_pressure_rate
                                                             : 0.0;
  o.max_inclination_rate_deg_per_mm = a.max_inclination_rate;
  o.inside_tolerance_mm = a.inside_tolerance_mm;
  o.width_margin_mm = a.width_margin_mm;
  o.split_turn_deg = a.split_turn_deg;
  o.extend_ends_mm = a.extend_ends_mm;
  o.centre_on_chord = !a.centre_on_medial_axis;
  o.range_policy = StringToRangePolicy(a.range_policy);
  o.trim_ends = !a.keep_ends;
  o.Check();
  return o;
}

void AddPlannerOptions(CLI::App* app, PlannerArgs& a) {
  app->add_option("--method", a.method,
                  "inside (default: shrink every footprint inside the outline, centre on the "
                  "chord, θ at 5°, rate-limited d), paper (width matching + the paper's "
                  "shrink, eq. (6)) or width (width matching only).")
      ->capture_default_str();
  app->add_option("--step-mm", a.step_mm, "Medial-axis sample spacing, mm.")->capture_default_str();
  app->add_option("--lambda", a.lambdas, "Weights λ1,λ2,λ3 of the paper's shrink (eq. (6)).")
      ->capture_default_str();
  app->add_option("--max-pressure-rate", a.max_pressure_rate,
                  "Largest change of d per mm of travel, mm/mm (0 = unlimited; default 2 for "
                  "inside, 0 for the paper's methods).");
  app->add_option("--max-inclination-rate", a.max_inclination_rate,
                  "Largest change of θ per mm of travel, deg/mm (0 = unlimited).")
      ->capture_default_str();
  app->add_option("--inside-tolerance-mm", a.inside_tolerance_mm,
                  "inside: a vertex this far outside the outline counts as inside.")
      ->capture_default_str();
  app->add_option("--width-margin-mm", a.width_margin_mm,
                  "inside: match the footprint to SW plus this much.")
      ->capture_default_str();
  app->add_option("--split-turn-deg", a.split_turn_deg,
                  "inside: lift and press again where the stroke turns by more than this (0 = "
                  "never).")
      ->capture_default_str();
  app->add_option("--extend-ends-mm", a.extend_ends_mm,
                  "inside: extend the medial axis into the stroke's start and end caps by up "
                  "to this much.")
      ->capture_default_str();
  app->add_option("--range-policy", a.range_policy,
                  "bound: keep d and θ within the model's training range; report: let d go "
                  "down to 0 where the model extrapolates, and count those samples.")
      ->capture_default_str();
  app->add_flag("--keep-ends", a.keep_ends,
                "inside: write the end samples whose footprint sticks out even at the smallest "
                "pressure allowed (default: touch down and lift off where it fits).");
  app->add_flag("--centre-on-medial-axis", a.centre_on_medial_axis,
                "inside: keep the footprint centre on the medial axis, not the chord's middle.");
}

FootprintModel LoadModel(const std::string& path, ModelFileData* file) {
  *file = ReadModelFile(path);
  FootprintModel model = ModelFromFileData(*file);
  if (model.order_d() < 1) {
    throw Error(path + ": the model has order 0 in pressure, so its width has no derivative "
                "in d and no width can be matched; fit it with --order M,N, M >= 1");
  }
  return model;
}

std::string FileSha256(const std::string& path) {
  const std::vector<std::uint8_t> bytes = ReadFileBytes(path);
  return Sha256Hex(bytes.data(), bytes.size());
}

void WriteText(const std::string& path, const std::string& text, bool force) {
  if (!force && fs::exists(path)) throw Error(path + ": exists; use --force to replace it");
  WriteTextFileAtomically(path, text);
}

std::string Figures(const CoverageMetrics& m) { return m.BriefReport(); }

void RunPlan(const PlanArgs& args) {
  if (args.model.empty() || args.output.empty()) {
    throw CLI::RequiredError("plan needs --model MODEL and -o PLAN");
  }
  std::string text = args.text;
  for (const std::string& w : args.text_words) text += w;
  const int sources = !text.empty() + !args.json.empty() + !args.image.empty();
  if (sources != 1) {
    throw Error("plan: give one of: the characters (e.g. 'brushlab plan 永' or --text 永和九年), "
                "--json FILE or --image FILE");
  }
  // Every output checked before any work or write: nothing is written when
  // one of them would be refused.
  if (!args.force && fs::exists(args.output)) {
    throw Error(args.output + ": exists; choose another name or pass --force to replace it");
  }
  if (fs::exists(args.output)) RefuseToReplaceOtherKind(args.output, "brushlab.plan");
  if (!args.gcode.empty() && !args.force && fs::exists(args.gcode)) {
    throw Error(args.gcode + ": exists; choose another name or pass --force to replace it");
  }
  if (!args.images.empty()) {
    for (const std::string& name : OverlayNames()) {
      const fs::path overlay = fs::path(args.images) / name;
      if (!args.force && fs::exists(overlay)) {
        throw Error(overlay.string() + ": exists; choose another folder or pass --force to replace it");
      }
    }
  }
  ModelFileData model_file;
  const FootprintModel model = LoadModel(args.model, &model_file);
  const PlannerOptions planner = MakePlannerOptions(args.planner);

  std::vector<Character> em;
  std::string source;
  if (!args.image.empty()) {
    ImageInputOptions image;
    image.threshold = args.threshold;
    em.push_back(LoadCharacterImage(args.image, image));
    source = "image " + fs::path(args.image).filename().string();
    text = em.back().name;
  } else if (!args.json.empty()) {
    em.push_back(LoadCharacterJson(args.json));
    source = "json file " + fs::path(args.json).filename().string();
    text = em.back().name;
  } else {
    const std::string dir = FindHanziDataDir(args.data_dir);
    for (const std::string& c : SplitUtf8(text)) em.push_back(LoadHanziCharacter(c, dir));
    source = "hanzi-writer-data";
    if (em.empty()) throw Error("plan: the text has no characters");
  }

  const LayoutOptions layout;
  PassageLayoutOptions passage;
  passage.size_mm = args.size_mm;
  passage.gap_mm = args.gap_mm;
  passage.per_column = args.per_column;
  passage.Check();
  Vec2 first = CentredFirstCharacter(static_cast<int>(em.size()), passage, layout.sheet_width_mm,
                                     layout.sheet_height_mm);
  if (!args.at.empty()) {
    const std::vector<double> at = ParseNumbers(args.at, 2, "--at", "X,Y in mm (e.g. 210,148.5)");
    first = Vec2(at[0], at[1]);
  }
  passage.first_x_mm = first.x();
  passage.first_y_mm = first.y();
  const std::vector<CharacterPlacement> placements =
      LayoutPassage(static_cast<int>(em.size()), passage);

  const PassagePlan plan = PlanPassage(em, placements, model, planner, layout);
  std::size_t samples = 0;
  int outside = 0;
  for (const StrokeTrajectory& s : plan.strokes) {
    samples += s.samples.size();
    outside += s.outside;
  }
  std::cout << "planned " << em.size() << " character(s), " << plan.strokes.size() << " strokes, "
            << samples << " samples (method " << PlannerMethodToString(planner.method) << "), "
            << outside << " footprint(s) still outside their stroke\n";
  const RangeCount range = CountOutOfRange(plan.strokes);
  std::cout << range.out_of_range << " of " << range.samples
            << " samples outside the model's training range (pressure "
            << model.pressure_range_mm().min << ".." << model.pressure_range_mm().max
            << " mm, inclination " << model.inclination_range_deg().min << ".."
            << model.inclination_range_deg().max << " deg; range policy "
            << RangePolicyToString(planner.range_policy) << ")\n";
  std::cout << "program: " << plan.program.BriefReport() << "\n";

  // A model of one shipped brush checked with another is allowed (that is
  // how a worn brush shows), but it should not go unnoticed.
  if (args.robot_brush != "none" && !model_file.brush.empty()) {
    for (const std::string& shipped : ShippedBrushProfileNames()) {
      if (shipped != args.robot_brush && model_file.brush.find("'" + shipped + "'") != std::string::npos) {
        std::cerr << "brushlab: warning: " << args.model << " models brush '" << model_file.brush
                  << "' but the virtual robot holds '" << args.robot_brush << "'\n";
      }
    }
  }
  PlanCheckOptions check_options;
  check_options.simulation.px_per_mm = args.px_per_mm;
  check_options.robot_brush = args.robot_brush == "none" ? "" : args.robot_brush;
  check_options.writing.photo = args.photo;
  const PlanCheck check = CheckPlan(plan, layout, check_options);
  std::cout << "simulated (model footprints): " << Figures(check.simulated_metrics) << "\n";
  if (check.written_metrics) {
    std::cout << "written by the virtual robot (brush " << args.robot_brush
              << "): " << Figures(*check.written_metrics) << "\n";
  }

  if (!args.images.empty()) WriteOverlays(args.images, check);

  PlanFileData file;
  file.text = text;
  file.character_source = source;
  file.placements = placements;
  file.model_file = fs::path(args.model).filename().string();
  file.model_id = model_file.model_id;
  file.model_sha256 = FileSha256(args.model);
  file.model_brush = model_file.brush;
  file.method = PlannerMethodToString(planner.method);
  file.model_pressure_range_mm = model.pressure_range_mm();
  file.model_inclination_range_deg = model.inclination_range_deg();
  file.range_policy = RangePolicyToString(planner.range_policy);
  file.options = {{"step_mm", planner.medial.step_mm},
                  {"tangent_window_mm", planner.medial.tangent_window_mm},
                  {"min_inclination_deg", planner.min_inclination_deg},
                  {"max_inclination_deg", planner.max_inclination_deg},
                  {"lambda_distance", planner.lambda_distance},
                  {"lambda_inclination", planner.lambda_inclination},
                  {"lambda_pressure", planner.lambda_pressure},
                  {"inside_tolerance_mm", planner.inside_tolerance_mm},
                  {"max_pressure_rate", planner.max_pressure_rate},
                  {"max_inclination_rate_deg_per_mm", planner.max_inclination_rate_deg_per_mm},
                  {"size_mm", args.size_mm},
                  {"px_per_mm", args.px_per_mm}};
  file.strokes = plan.strokes;
  for (const StrokeTrajectory& s : plan.strokes) {
    std::vector<std::array<double, 5>> poses;
    for (const PlannedSample& p : s.samples) {
      const Pose5 pose = SamplePose(p, layout);
      poses.push_back({pose.x_mm, pose.y_mm, pose.z_mm, pose.a_deg, pose.b_deg});
    }
    file.poses.push_back(std::move(poses));
  }
  const std::string method = PlannerMethodToString(planner.method);
  file.figures.push_back({"simulated", "", check.simulated_metrics, method});
  file.images.push_back(MakeImage("simulated", check, check.simulated));
  if (check.written_metrics) {
    file.figures.push_back({"robot", args.robot_brush, *check.written_metrics, method});
    file.images.push_back(MakeImage("robot", check, *check.written));
  }
  // The paper's two methods beside it (its Fig. 10), for the report.
  if (!args.no_compare) {
    for (const std::string other : {"width", "paper"}) {
      if (other == method) continue;
      PlannerArgs a = args.planner;
      a.method = other;
      const PassagePlan beside = PlanPassage(em, placements, model, MakePlannerOptions(a), layout);
      const PlanCheck c = CheckPlan(beside, layout, check_options);
      file.figures.push_back({"simulated", "", c.simulated_metrics, other});
      file.images.push_back(MakeImage(other + "/simulated", c, c.simulated));
      std::cout << "  " << other << ": simulated " << Figures(c.simulated_metrics);
      if (c.written_metrics) {
        file.figures.push_back({"robot", args.robot_brush, *c.written_metrics, other});
        file.images.push_back(MakeImage(other + "/robot", c, *c.written));
        std::cout << "; robot " << Figures(*c.written_metrics);
      }
      std::cout << "\n";
    }
  }
  const std::string gcode = ToGcode(plan.program);
  file.gcode = gcode;
  for (const ProgramLine& line : ToProgramLines(plan.program)) {
    file.program.push_back({line.text, line.stroke, line.ends_stroke});
  }
  file.has_sheet = true;
  file.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  file.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  file.sheet_width_mm = layout.sheet_width_mm;
  file.sheet_height_mm = layout.sheet_height_mm;
  WritePlanFile(args.output, file, args.force);
  std::cout << "wrote " << args.output << "\n";
  if (!args.gcode.empty()) {
    WriteText(args.gcode, gcode, args.force);
    std::cout << "wrote " << args.gcode << "\n";
  }
}

struct EvaluateArgs {
  std::string model;
  std::string chars;
  std::string data_dir;
  std::string methods = "width,paper,inside";
  std::string robot_brush = "fresh";
  double size_mm = 100.0;
  double px_per_mm = 10.0;
  std::string csv;
  bool photo = false;
  bool glyphs = false;
  std::string font;
  PlannerArgs planner;
};

void RunEvaluate(const EvaluateArgs& args) {
  ModelFileData model_file;
  const FootprintModel model = LoadModel(args.model, &model_file);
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
    const std::string dir = FindHanziDataDir(args.data_dir);
    for (const std::string& c : SplitUtf8(text)) em.push_back(LoadHanziCharacter(c, dir));
  }
  EvaluationOptions options;
  options.methods.clear();
  std::stringstream in(args.methods);
  std::string name;
  while (std::getline(in, name, ',')) options.methods.push_back(StringToPlannerMethod(name));
  if (options.methods.empty()) throw Error("--methods: name at least one method");
  options.planner = MakePlannerOptions(args.planner);
  options.check.simulation.px_per_mm = args.px_per_mm;
  options.check.robot_brush = args.robot_brush == "none" ? "" : args.robot_brush;
  options.check.writing.photo = args.photo;
  options.size_mm = size_mm;
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  std::vector<MethodEvaluation> results;
  {
    // Each method keeps its own defaults for what the user did not set.
    for (PlannerMethod method : std::vector<PlannerMethod>(options.methods)) {
      PlannerArgs a = args.planner;
      a.method = PlannerMethodToString(method);
      EvaluationOptions one = options;
      one.methods = {method};
      one.planner = MakePlannerOptions(a);
      const auto r = EvaluatePlanner(em, model, LayoutOptions(), one, [&](std::size_t d, std::size_t t) {
        if (terminal) std::cerr << "\r" << a.method << " [" << d << "/" << t << "]\033[K" << std::flush;
      });
      if (terminal) std::cerr << "\n";
      results.push_back(r.front());
    }
  }
  std::cout << "evaluation: " << em.size() << " characters of " << source << " at " << args.size_mm
            << " mm, model " << fs::path(args.model).filename().string()
            << (options.check.robot_brush.empty() ? "" : ", virtual robot brush " + options.check.robot_brush)
            << "\n";
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "method   | simulated: coverage outlying  IoU  | robot: coverage outlying  IoU\n";
  for (const MethodEvaluation& e : results) {
    std::cout << std::left << std::setw(8) << PlannerMethodToString(e.method) << std::right
              << " |            " << e.MeanSimulated(&CoverageMetrics::coverage) << "    "
              << e.MeanSimulated(&CoverageMetrics::outlying) << "  "
              << e.MeanSimulated(&CoverageMetrics::iou) << " |";
    if (!e.written.empty()) {
      std::cout << "        " << e.MeanWritten(&CoverageMetrics::coverage) << "    "
                << e.MeanWritten(&CoverageMetrics::outlying) << "  "
                << e.MeanWritten(&CoverageMetrics::iou);
    }
    std::cout << "\n";
  }
  std::cout << "planning CPU time per character (trajectories and robot program), samples outside "
               "the model's training range:\n";
  for (const MethodEvaluation& e : results) {
    std::cout << std::left << std::setw(8) << PlannerMethodToString(e.method) << std::right
              << " | mean " << std::setprecision(1) << 1e3 * e.MeanPlanningSeconds() << " ms, max "
              << 1e3 * e.MaxPlanningSeconds() << " ms | " << e.samples_out_of_range << " of "
              << e.samples << " samples out of range\n"
              << std::setprecision(3);
  }
  std::cout << "where the area is lost (" << (options.check.robot_brush.empty() ? "simulated" : "robot")
            << "), % of the target area: outlying start/body/end/turn | missed start/body/end/turn/crossing\n";
  for (const MethodEvaluation& e : results) {
    const double scale = e.target_mm2 > 0 ? 100.0 / e.target_mm2 : 0.0;
    std::cout << std::left << std::setw(8) << PlannerMethodToString(e.method) << std::right << " |"
              << std::setprecision(1);
    for (int p = 0; p < 4; ++p) std::cout << " " << std::setw(5) << e.outlying_mm2[p] * scale;
    std::cout << " |";
    for (int p = 0; p < 4; ++p) std::cout << " " << std::setw(5) << e.missed_mm2[p] * scale;
    std::cout << " " << std::setw(5) << e.missed_crossing_mm2 * scale << "\n" << std::setprecision(3);
  }
  if (!args.csv.empty()) {
    std::ostringstream out;
    out << "method,character,sim_coverage,sim_outlying,sim_iou,robot_coverage,robot_outlying,robot_iou\n";
    out << std::setprecision(5);
    for (const MethodEvaluation& e : results) {
      for (std::size_t i = 0; i < e.characters.size(); ++i) {
        out << PlannerMethodToString(e.method) << "," << e.characters[i] << ","
            << e.simulated[i].coverage() << "," << e.simulated[i].outlying() << ","
            << e.simulated[i].iou();
        if (i < e.written.size()) {
          out << "," << e.written[i].coverage() << "," << e.written[i].outlying() << ","
              << e.written[i].iou();
        } else {
          out << ",,,";
        }
        out << "\n";
      }
    }
    WriteText(args.csv, out.str(), true);
    std::cout << "wrote " << args.csv << "\n";
  }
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
      "  brushlab plan --image scan.png --model model.h5 -o scan.h5 --size-mm 120\n"
      "  brushlab plan evaluate --model model.h5          # the fixed set, every method");
  plan->callback([plan, args] {
    if (plan->get_subcommands().empty()) RunPlan(*args);
  });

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
      "  brushlab plan evaluate --model model.h5 --glyphs --chars 国和书永口日田");
  evaluate->callback([eval] { RunEvaluate(*eval); });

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
    for (const PlanFigures& f : plan.figures) {
      std::cout << f.method << " " << f.kind << (f.brush.empty() ? "" : " (" + f.brush + ")") << ": "
                << f.metrics.BriefReport() << "\n";
    }
    const RangeCount range = CountOutOfRange(plan.strokes);
    std::cout << range.out_of_range << " of " << range.samples
              << " samples outside the model's training range (range policy "
              << (plan.range_policy.empty() ? "not recorded" : plan.range_policy) << ")\n";
    std::cout << "wrote " << (fs::path(report_args->output) / "index.html").string() << " and "
              << files.size() - 1 << " other files\n";
  });
}

}  // namespace brushlab::cli
