#pragma once

// The planner's compensation of a brush's sideways offset, measured on the
// virtual robot (`brushlab plan evaluate-offset`; issue 13's last figures).
//
// Two calibration sessions on the virtual robot, the same sheets laid off
// and turned as the benchmark scenario says (calibration/
// extraction_benchmark.h): one with the scenario's brush, printing to one
// side of its axis, one with the same brush centred. Each session's grid is
// rendered, photographed, registered from its marks and extracted; a model
// is fitted to each session's unflagged footprints (the whole grid). The
// offset brush's model is compared with the brush's true offset over the
// grid. Then each character is planned from each model and written by the
// virtual robot holding that model's brush, and the IoU of each writing
// against the target is measured on the robot's true ink; beside them, the
// offset brush writing the plan made from the centred brush's model (what
// the offset costs when nothing compensates it).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "calibration/extraction_benchmark.h"
#include "planner/character.h"
#include "planner/evaluation.h"
#include "planner/simulation.h"
#include "planner/trajectory.h"

namespace brushlab {

struct OffsetEvaluationOptions {
  // The sessions' sheets, photos and brush (its sideways offset); the
  // centred session is the same with the offset taken out.
  BenchmarkScenario scenario = FindNamedBenchmarkScenario("misplaced");
  // Seed of the sessions' photos and the robot's repeatability.
  std::uint64_t seed = 1;
  // Em box side of each character, mm.
  double size_mm = 100.0;
  PlannerOptions planner;
  // The simulation's raster and the writing robot (its placement error per
  // stroke and seed, the same for every writing so that the brushes are
  // compared on the same errors); the brush is the session's.
  PlanCheckOptions check;
  // The sessions' calibration.
  BenchmarkOptions calibration;
  // Called with each line of progress; may be empty.
  std::function<void(const std::string&)> progress;

  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

struct OffsetEvaluationRow {
  std::string character;
  // The offset brush writing the plan from its own model; the centred brush
  // writing the plan from its own; the offset brush writing the centred
  // brush's plan (no compensation).
  CoverageMetrics offset;
  CoverageMetrics centred;
  CoverageMetrics uncompensated;

  // IoU of the offset brush's writing less the centred brush's.
  double IouDifference() const { return offset.iou() - centred.iou(); }
};

struct OffsetEvaluation {
  // The two calibration sessions' figures (the model's offset against the
  // brush's among them).
  ScenarioSummary offset_session;
  ScenarioSummary centred_session;
  std::vector<OffsetEvaluationRow> rows;

  // The largest |IouDifference()| over the characters.
  double MaxAbsIouDifference() const;
  // The figures, one line each, as `plan evaluate-offset` prints them.
  std::string Report() const;
};

// Runs the two sessions, fits their models, plans and writes each
// character. Throws brushlab::Error when a session gives too few
// footprints for a model or a plan cannot be written.
OffsetEvaluation EvaluateOffsetCompensation(const std::vector<Character>& em_characters,
                                            const OffsetEvaluationOptions& options);

}  // namespace brushlab
