#pragma once

// The plan job: a request (characters, a model) to a plan file. Its stages:
// read the characters and the model, lay the passage out on the sheet, plan
// it, check it in simulation and on the virtual robot, plan the paper's
// methods beside it for the report, write the overlays, the plan file and
// the G-code. `brushlab plan` and `brushlab demo` run it.

#include <optional>
#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "datasets/model_file.h"
#include "planner/character.h"
#include "planner/evaluation.h"
#include "planner/image_input.h"
#include "planner/plan_file.h"
#include "planner/trajectory.h"

namespace brushlab {

// What to plan: exactly one of `text` (characters of hanzi-writer-data),
// `json_path` (one character in its format) and `image_path` (one character
// from an image of calligraphy), and the model to plan with.
struct PlanRequest {
  std::string text;
  std::string json_path;
  std::string image_path;
  // hanzi-writer-data's folder for `text` (empty: FindHanziDataDir's search).
  std::string data_dir;
  // How `image_path` is read.
  ImageInputOptions image;
  // The footprint model file (brushlab fit), of order >= 1 in pressure.
  std::string model_path;
};

struct PlanJobOptions {
  // The planner, its method included.
  PlannerOptions planner;
  // Also planned and checked, for the report beside the planner's method
  // (the paper's Fig. 10); one with the planner's own method is skipped.
  std::vector<PlannerOptions> compared;
  LayoutOptions layout;
  // Em box, gap and characters per column; its first_x_mm, first_y_mm are
  // replaced by `first_character_mm` or by the centred passage's.
  PassageLayoutOptions passage;
  // Centre of the first character, sheet frame, mm; unset: the passage
  // centred on the sheet.
  std::optional<Vec2> first_character_mm;
  // The checks; check.robot_brush empty: none on the virtual robot.
  PlanCheckOptions check;
  // The plan file to write (HDF5); required.
  std::string output;
  // Also the robot program as G-code here; empty: none.
  std::string gcode;
  // Overlays of target and ink as PNG files in this folder (PlanOverlayNames);
  // empty: none.
  std::string images_dir;
  // Replace outputs that exist (a plan file only by a plan file).
  bool replace = false;

  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

// A method planned beside the planner's, and its checks.
struct PlanComparison {
  std::string method;
  CoverageMetrics simulated;
  std::optional<CoverageMetrics> written;
};

struct PlanJobSummary {
  std::size_t characters = 0;
  std::size_t strokes = 0;
  std::size_t samples = 0;
  // Footprints still outside their stroke's outline.
  int outside = 0;
  std::string method;
  // Samples outside the model's training range, that range, and the policy.
  RangeCount range;
  VariableRange pressure_range_mm;
  VariableRange inclination_range_deg;
  std::string range_policy;
  // RobotProgram::BriefReport() of the plan's program.
  std::string program;
  CoverageMetrics simulated;
  // Present when the virtual robot wrote it, with brush `robot_brush`.
  std::optional<CoverageMetrics> written;
  std::string robot_brush;
  std::vector<PlanComparison> compared;
  // What the job wrote.
  std::vector<std::string> overlay_files;
  std::string plan_file;
  std::string gcode_file;
  // Things the user should know that did not stop the job (a model of one
  // brush checked with another).
  std::vector<std::string> warnings;

  // The lines `brushlab plan` prints, each ended by "\n".
  std::string Report() const;
  // One line: characters, strokes, method, simulated and written figures.
  std::string BriefReport() const;
};

// The model of a model file, refused (brushlab::Error naming the file) when
// its order in pressure is 0: no width could be matched.
FootprintModel LoadPlanningModel(const std::string& path, ModelFileData* file);

// The overlay files the job writes into PlanJobOptions::images_dir.
const std::vector<std::string>& PlanOverlayNames();

// Runs the job. Every output is checked before any work: nothing is written
// when one of them would be refused. Throws brushlab::Error naming the file,
// the character or the stroke.
PlanJobSummary RunPlanJob(const PlanRequest& request, const PlanJobOptions& options);

}  // namespace brushlab
