#pragma once

// Plan files (schema `brushlab.plan`, version 1; docs/schema.md): the
// planned trajectories of a passage, enough for another tool to redo the
// comparison with no brushlab code: per stroke the medial samples, SW, d, θ,
// the predicted footprints and the robot poses, and the target outline, all
// in sheet millimetres; the provenance (character source, model file and
// its hash, options); the figures of the simulation and of the check on the
// virtual robot when they were computed.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "datasets/session.h"
#include "planner/character.h"
#include "planner/simulation.h"
#include "planner/trajectory.h"

namespace brushlab {

struct PlanFigures {
  // "simulated" (the model's footprints) or "robot" (written by the virtual
  // robot with brush `brush`).
  std::string kind;
  std::string brush;
  CoverageMetrics metrics;
  // The planner method the figures are of (the plan's own, or one planned
  // beside it for comparison).
  std::string method;
};

// An RGB overlay (covered grey, outlying red, missed blue) kept for the report.
struct PlanImage {
  std::string name;  // "simulated", "robot", "width/simulated", ...
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> rgb;
};

struct PlanFileData {
  std::string plan_id;
  std::string created_utc;
  std::string software_version;
  // The text (UTF-8), where the characters came from (hanzi-writer-data
  // and its version, a JSON file, an image).
  std::string text;
  std::string character_source;
  std::vector<CharacterPlacement> placements;
  // The model: file name, id, SHA-256 of the file's bytes, brush.
  std::string model_file;
  std::string model_id;
  std::string model_sha256;
  std::string model_brush;
  std::string method;
  // The model's training range, mm and deg, and what the planner did at its
  // edge (trajectory.h RangePolicy: "bound" or "report"; empty in files
  // written before it was recorded).
  VariableRange model_pressure_range_mm;
  VariableRange model_inclination_range_deg;
  std::string range_policy;
  // Options as name = value, for the record.
  std::vector<std::pair<std::string, double>> options;
  std::vector<StrokeTrajectory> strokes;
  // Machine poses per stroke, per sample: x, y, z (mm), roll, pitch (deg).
  std::vector<std::vector<std::array<double, 5>>> poses;
  std::vector<PlanFigures> figures;
  std::vector<PlanImage> images;
  // The G-code program, as written with --gcode (may be empty).
  std::string gcode;
  // The same program line by line with the stroke each line draws, as
  // `brushlab write` streams it; empty for a plan written before it existed.
  std::vector<ProgramLineRecord> program;
  // Where the sheet lies: its lower-left corner in the machine frame, and
  // its size, mm.
  double sheet_origin_x_mm = 0.0;
  double sheet_origin_y_mm = 0.0;
  double sheet_width_mm = 0.0;
  double sheet_height_mm = 0.0;
  // Set when the file says where the sheet lies (files before version 2
  // do not).
  bool has_sheet = false;
  // A refined plan (plan_refinement.h): the plan it was refined from (its
  // plan_id and file name) and how many refinements lie between it and the
  // planned one (0: planned, no parent); what the refinement changed.
  std::string parent_plan_id;
  std::string parent_plan_file;
  int refinement = 0;
  std::string refinement_summary;
  // The record of writing the plan on a robot (`brushlab write`), if any.
  std::optional<AcquisitionRecord> writing;
};

// The group of the writing record in a plan file.
inline constexpr const char* kPlanWritingGroup = "/writing";

// Writes atomically (a new file, or with `replace` a new version). Throws
// brushlab::Error naming the file.
void WritePlanFile(const std::string& path, const PlanFileData& plan, bool replace = false);

// Reads what WritePlanFile wrote (strokes with outline, median, samples'
// centre, SW, d, θ, heading, dwell, footprints; poses, and from them the tool
// points in the sheet frame; figures; program, sheet, writing record).
// Throws brushlab::Error naming the file and the HDF5 path.
PlanFileData ReadPlanFile(const std::string& path);

}  // namespace brushlab
