#pragma once

// A passage planned end to end (placement, trajectories, robot program),
// checked in simulation and by the virtual robot, and the evaluation over a
// fixed set of characters that compares the planner's methods.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "planner/character.h"
#include "planner/plan_program.h"
#include "planner/simulation.h"
#include "planner/trajectory.h"

namespace brushlab {

struct PassagePlan {
  // The characters on the sheet (sheet mm) and where they were put.
  std::vector<Character> characters;
  std::vector<CharacterPlacement> placements;
  std::vector<StrokeTrajectory> strokes;
  RobotProgram program;
};

// Places the em-unit characters, plans every stroke and makes the robot
// program. Throws brushlab::Error (a footprint off the sheet, a pose
// outside the workspace, bad options), naming the character and stroke.
PassagePlan PlanPassage(const std::vector<Character>& em_characters,
                        const std::vector<CharacterPlacement>& placements,
                        const FootprintModel& model, const PlannerOptions& options,
                        const LayoutOptions& layout);

struct PlanCheckOptions {
  SimulationOptions simulation;
  // The virtual robot's brush; empty = no check on the robot.
  std::string robot_brush = "fresh";
  VirtualWritingOptions writing;
  PartCostOptions parts;
};

struct PlanCheck {
  RasterFrame frame;
  Mask target;
  Mask simulated;
  CoverageMetrics simulated_metrics;
  PartCosts simulated_costs;
  // Present when the robot wrote it.
  std::optional<Mask> written;
  std::optional<CoverageMetrics> written_metrics;
  std::optional<PartCosts> written_costs;
  std::vector<std::uint8_t> written_grey;
};

PlanCheck CheckPlan(const PassagePlan& plan, const LayoutOptions& layout,
                    const PlanCheckOptions& options);

// The fixed evaluation set: 100 common characters of hanzi-writer-data
// (永, then the most frequent characters of modern Chinese text).
const std::string& EvaluationCharacters();

struct EvaluationOptions {
  std::vector<PlannerMethod> methods = {PlannerMethod::kWidth, PlannerMethod::kPaper,
                                        PlannerMethod::kInside};
  PlannerOptions planner;
  PlanCheckOptions check;
  double size_mm = 100.0;
};

struct MethodEvaluation {
  PlannerMethod method = PlannerMethod::kInside;
  // Per character, in set order.
  std::vector<std::string> characters;
  std::vector<CoverageMetrics> simulated;
  std::vector<CoverageMetrics> written;
  // Summed over the set, mm^2, per part (StrokePart) and crossings.
  std::array<double, kStrokeParts> outlying_mm2{};
  std::array<double, kStrokeParts> missed_mm2{};
  double missed_crossing_mm2 = 0.0;
  double target_mm2 = 0.0;
  // Samples planned, and those outside the model's training range.
  std::int64_t samples = 0;
  std::int64_t samples_out_of_range = 0;
  // CPU time of planning (PlanPassage: trajectories and robot program, no
  // checks) per character, s, in set order.
  std::vector<double> planning_s;

  // Mean and largest planning time per character, s.
  double MeanPlanningSeconds() const;
  double MaxPlanningSeconds() const;

  // Means over the characters.
  double MeanSimulated(double (CoverageMetrics::*figure)() const) const;
  double MeanWritten(double (CoverageMetrics::*figure)() const) const;
};

// Plans and checks each character alone, centred on the sheet, with each
// method. `progress` (may be empty) gets (done, total) after each.
std::vector<MethodEvaluation> EvaluatePlanner(
    const std::vector<Character>& em_characters, const FootprintModel& model,
    const LayoutOptions& layout, const EvaluationOptions& options,
    const std::function<void(std::size_t, std::size_t)>& progress = {});

// Each method with its own planner options (PlannerOptions::method names
// it), evaluated as EvaluatePlanner does, one after the other. `progress`
// (may be empty) gets (method, done, total) after each character.
std::vector<MethodEvaluation> EvaluatePlannerMethods(
    const std::vector<Character>& em_characters, const FootprintModel& model,
    const LayoutOptions& layout, const std::vector<PlannerOptions>& planners,
    const EvaluationOptions& options,
    const std::function<void(PlannerMethod, std::size_t, std::size_t)>& progress = {});

// The tables `brushlab plan evaluate` prints, each line ended by "\n": the
// mean figures per method, simulated and (when written) on the robot; the
// planning time and the samples out of range; where the area is lost, in %
// of the target area, of the robot's ink when `robot`, else of the
// simulation's.
std::string FormatEvaluationTables(const std::vector<MethodEvaluation>& results, bool robot);

// Per character figures as CSV: method, character, sim_coverage,
// sim_outlying, sim_iou, robot_coverage, robot_outlying, robot_iou (empty
// without the robot).
std::string EvaluationCsv(const std::vector<MethodEvaluation>& results);

}  // namespace brushlab
