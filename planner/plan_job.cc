#include "planner/plan_job.h"

#include <filesystem>
#include <sstream>

#include "acquisition/motion.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/model_file.h"
#include "datasets/provenance.h"
#include "modeling/model_io.h"
#include "planner/plan_program.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

void RefuseExisting(const std::string& path, const std::string& remedy, bool replace) {
  if (!replace && fs::exists(path)) throw Error(path + ": exists; " + remedy);
}

// Stage: every output checked before any work.
void CheckOutputs(const PlanJobOptions& options) {
  RefuseExisting(options.output, "choose another name or pass --force to replace it", options.replace);
  if (fs::exists(options.output)) RefuseToReplaceOtherKind(options.output, "brushlab.plan");
  if (!options.gcode.empty()) {
    RefuseExisting(options.gcode, "choose another name or pass --force to replace it", options.replace);
  }
  if (!options.images_dir.empty()) {
    for (const std::string& name : PlanOverlayNames()) {
      RefuseExisting((fs::path(options.images_dir) / name).string(),
                     "choose another folder or pass --force to replace it", options.replace);
    }
  }
}

// Stage: the characters in em units, the text they spell and their source.
struct RequestedCharacters {
  std::vector<Character> em;
  std::string text;
  std::string source;
};

void CheckSources(const PlanRequest& request) {
  const int sources = !request.text.empty() + !request.json_path.empty() + !request.image_path.empty();
  if (sources != 1) {
    throw Error("plan: give one of: the characters (e.g. 'brushlab plan 永' or --text 永和九年), "
                "--json FILE or --image FILE");
  }
}

RequestedCharacters LoadCharacters(const PlanRequest& request) {
  RequestedCharacters c;
  if (!request.image_path.empty()) {
    c.em.push_back(LoadCharacterImage(request.image_path, request.image));
    c.source = "image " + fs::path(request.image_path).filename().string();
    c.text = c.em.back().name;
  } else if (!request.json_path.empty()) {
    c.em.push_back(LoadCharacterJson(request.json_path));
    c.source = "json file " + fs::path(request.json_path).filename().string();
    c.text = c.em.back().name;
  } else {
    c.em = LoadHanziCharacters(request.text, FindHanziDataDir(request.data_dir));
    c.source = "hanzi-writer-data";
    c.text = request.text;
    if (c.em.empty()) throw Error("plan: the text has no characters");
  }
  return c;
}

// Stage: where the characters go on the sheet.
std::vector<CharacterPlacement> Placements(std::size_t count, const PlanJobOptions& options) {
  PassageLayoutOptions passage = options.passage;
  passage.Check();
  const Vec2 first = options.first_character_mm
                         ? *options.first_character_mm
                         : CentredFirstCharacter(static_cast<int>(count), passage,
                                                 options.layout.sheet_width_mm,
                                                 options.layout.sheet_height_mm);
  passage.first_x_mm = first.x();
  passage.first_y_mm = first.y();
  return LayoutPassage(static_cast<int>(count), passage);
}

// A model of one shipped brush checked with another is allowed (that is how
// a worn brush shows), but it should not go unnoticed.
std::vector<std::string> BrushWarnings(const PlanRequest& request, const ModelFileData& model,
                                       const std::string& robot_brush) {
  std::vector<std::string> warnings;
  if (robot_brush.empty() || model.brush.empty()) return warnings;
  for (const std::string& shipped : ShippedBrushProfileNames()) {
    if (shipped != robot_brush && model.brush.find("'" + shipped + "'") != std::string::npos) {
      warnings.push_back(request.model_path + " models brush '" + model.brush +
                         "' but the virtual robot holds '" + robot_brush + "'");
    }
  }
  return warnings;
}

PlanImage MakeImage(const std::string& name, const PlanCheck& check, const Mask& ink) {
  PlanImage image;
  image.name = name;
  image.width_px = check.frame.width_px;
  image.height_px = check.frame.height_px;
  image.rgb = OverlayImage(check.target, ink);
  return image;
}

// A PNG through a temporary and a rename: a reader sees the old picture or
// the whole new one.
std::string WritePng(const std::string& dir, const std::string& name, const PlanCheck& check,
                     std::vector<std::uint8_t> pixels, std::uint64_t channels) {
  Image8 image;
  image.width = static_cast<std::uint64_t>(check.frame.width_px);
  image.height = static_cast<std::uint64_t>(check.frame.height_px);
  image.channels = channels;
  image.pixels = std::move(pixels);
  const std::string path = (fs::path(dir) / name).string();
  const std::vector<std::uint8_t> bytes = EncodePhoto(image, PhotoFormat::kPng);
  WriteTextFileAtomically(path, std::string(bytes.begin(), bytes.end()));
  return path;
}

// Stage: overlays (covered grey, outlying red, missed blue) and the robot's
// sheet seen from above.
std::vector<std::string> WriteOverlays(const std::string& dir, const PlanCheck& check) {
  fs::create_directories(dir);
  std::vector<std::string> files;
  files.push_back(WritePng(dir, "simulated.png", check, OverlayImage(check.target, check.simulated), 3));
  if (check.written) {
    files.push_back(WritePng(dir, "robot.png", check, OverlayImage(check.target, *check.written), 3));
  }
  if (!check.written_grey.empty()) {
    files.push_back(WritePng(dir, "robot-top-view.png", check, check.written_grey, 1));
  }
  return files;
}

std::vector<std::array<double, 5>> Poses(const StrokeTrajectory& stroke, const LayoutOptions& layout) {
  std::vector<std::array<double, 5>> poses;
  for (const PlannedSample& p : stroke.samples) {
    const Pose5 pose = SamplePose(p, layout);
    poses.push_back({pose.x_mm, pose.y_mm, pose.z_mm, pose.a_deg, pose.b_deg});
  }
  return poses;
}

// Stage: the plan file's record of the request, the model, the options,
// the trajectories, their machine poses, the program and the sheet.
PlanFileData MakePlanFile(const RequestedCharacters& characters, const PlanRequest& request,
                          const ModelFileData& model_file, const FootprintModel& model,
                          const std::vector<CharacterPlacement>& placements,
                          const PassagePlan& plan, const PlanJobOptions& options) {
  const PlannerOptions& planner = options.planner;
  const LayoutOptions& layout = options.layout;
  PlanFileData file;
  file.text = characters.text;
  file.character_source = characters.source;
  file.placements = placements;
  file.model_file = fs::path(request.model_path).filename().string();
  file.model_id = model_file.model_id;
  const std::vector<std::uint8_t> bytes = ReadFileBytes(request.model_path);
  file.model_sha256 = Sha256Hex(bytes.data(), bytes.size());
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
                  {"end_inside_tolerance_mm", planner.end_inside_tolerance_mm},
                  {"max_pressure_rate", planner.max_pressure_rate},
                  {"max_inclination_rate_deg_per_mm", planner.max_inclination_rate_deg_per_mm},
                  {"corner_turn", planner.corner_gesture == CornerGesture::kTurn ? 1.0 : 0.0},
                  {"hook_flick_mm", planner.hook_flick_mm},
                  {"corner_pause_s", planner.corner_pause_s},
                  {"vary_inclination", planner.vary_inclination ? 1.0 : 0.0},
                  {"split_image_strokes", planner.split_image_strokes ? 1.0 : 0.0},
                  {"size_mm", options.passage.size_mm},
                  {"px_per_mm", options.check.simulation.px_per_mm}};
  file.strokes = plan.strokes;
  for (const StrokeTrajectory& s : plan.strokes) file.poses.push_back(Poses(s, layout));
  file.gcode = ToGcode(plan.program);
  file.program = ToProgramRecords(plan.program);
  file.has_sheet = true;
  file.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  file.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  file.sheet_width_mm = layout.sheet_width_mm;
  file.sheet_height_mm = layout.sheet_height_mm;
  return file;
}

// The figures and overlays of one method's check, into the plan file.
void AddChecked(const std::string& method, const std::string& image_prefix, const PlanCheck& check,
                const std::string& robot_brush, PlanFileData* file) {
  file->figures.push_back({"simulated", "", check.simulated_metrics, method});
  file->images.push_back(MakeImage(image_prefix + "simulated", check, check.simulated));
  if (check.written_metrics) {
    file->figures.push_back({"robot", robot_brush, *check.written_metrics, method});
    file->images.push_back(MakeImage(image_prefix + "robot", check, *check.written));
  }
}

}  // namespace

FootprintModel LoadPlanningModel(const std::string& path, ModelFileData* file) {
  *file = ReadModelFile(path);
  FootprintModel model = ModelFromFileData(*file);
  if (model.order_d() < 1) {
    throw Error(path + ": the model has order 0 in pressure, so its width has no derivative "
                "in d and no width can be matched; fit it with --order M,N, M >= 1");
  }
  return model;
}

void PlanJobOptions::Check() const {
  if (output.empty()) throw Error("plan job: no plan file to write (output)");
  planner.Check();
  for (const PlannerOptions& other : compared) other.Check();
  passage.Check();
}

const std::vector<std::string>& PlanOverlayNames() {
  static const std::vector<std::string> names = {"simulated.png", "robot.png", "robot-top-view.png"};
  return names;
}

PlanJobSummary RunPlanJob(const PlanRequest& request, const PlanJobOptions& options) {
  CheckSources(request);
  options.Check();
  CheckOutputs(options);
  ModelFileData model_file;
  const FootprintModel model = LoadPlanningModel(request.model_path, &model_file);
  const RequestedCharacters characters = LoadCharacters(request);
  const std::vector<CharacterPlacement> placements = Placements(characters.em.size(), options);
  const LayoutOptions& layout = options.layout;
  const PassagePlan plan = PlanPassage(characters.em, placements, model, options.planner, layout);

  PlanJobSummary summary;
  summary.characters = characters.em.size();
  summary.strokes = plan.strokes.size();
  for (const StrokeTrajectory& s : plan.strokes) {
    summary.samples += s.samples.size();
    summary.outside += s.outside;
  }
  summary.method = PlannerMethodToString(options.planner.method);
  summary.range = CountOutOfRange(plan.strokes);
  summary.pressure_range_mm = model.pressure_range_mm();
  summary.inclination_range_deg = model.inclination_range_deg();
  summary.range_policy = RangePolicyToString(options.planner.range_policy);
  summary.program = plan.program.BriefReport();
  summary.robot_brush = options.check.robot_brush;
  summary.warnings = BrushWarnings(request, model_file, options.check.robot_brush);

  const PlanCheck check = CheckPlan(plan, layout, options.check);
  summary.simulated = check.simulated_metrics;
  summary.written = check.written_metrics;
  if (!options.images_dir.empty()) summary.overlay_files = WriteOverlays(options.images_dir, check);

  PlanFileData file = MakePlanFile(characters, request, model_file, model, placements, plan, options);
  AddChecked(summary.method, "", check, options.check.robot_brush, &file);
  for (const PlannerOptions& other : options.compared) {
    const std::string method = PlannerMethodToString(other.method);
    if (method == summary.method) continue;
    const PassagePlan beside = PlanPassage(characters.em, placements, model, other, layout);
    const PlanCheck c = CheckPlan(beside, layout, options.check);
    AddChecked(method, method + "/", c, options.check.robot_brush, &file);
    summary.compared.push_back({method, c.simulated_metrics, c.written_metrics});
  }
  WritePlanFile(options.output, file, options.replace);
  summary.plan_file = options.output;
  if (!options.gcode.empty()) {
    WriteTextFileAtomically(options.gcode, file.gcode);
    summary.gcode_file = options.gcode;
  }
  return summary;
}

std::string PlanJobSummary::Report() const {
  std::ostringstream out;
  out << "planned " << characters << " character(s), " << strokes << " strokes, " << samples
      << " samples (method " << method << "), " << outside
      << " footprint(s) still outside their stroke\n";
  out << range.out_of_range << " of " << range.samples
      << " samples outside the model's training range (pressure " << pressure_range_mm.min << ".."
      << pressure_range_mm.max << " mm, inclination " << inclination_range_deg.min << ".."
      << inclination_range_deg.max << " deg; range policy " << range_policy << ")\n";
  out << "program: " << program << "\n";
  out << "simulated (model footprints): " << simulated.BriefReport() << "\n";
  if (written) {
    out << "written by the virtual robot (brush " << robot_brush << "): " << written->BriefReport()
        << "\n";
  }
  for (const std::string& file : overlay_files) out << "wrote " << file << "\n";
  for (const PlanComparison& c : compared) {
    out << "  " << c.method << ": simulated " << c.simulated.BriefReport();
    if (c.written) out << "; robot " << c.written->BriefReport();
    out << "\n";
  }
  if (!plan_file.empty()) out << "wrote " << plan_file << "\n";
  if (!gcode_file.empty()) out << "wrote " << gcode_file << "\n";
  return out.str();
}

std::string PlanJobSummary::BriefReport() const {
  std::ostringstream out;
  out << characters << " character(s), " << strokes << " strokes, method " << method
      << ": simulated " << simulated.BriefReport();
  if (written) out << "; robot (brush " << robot_brush << ") " << written->BriefReport();
  return out.str();
}

}  // namespace brushlab
