#pragma once

// The planner's options on the command line, shared by `plan` and
// `plan evaluate`.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "planner/trajectory.h"

namespace brushlab::cli {

struct PlannerArgs {
  std::string method = "inside";
  double step_mm = 0.5;
  std::string lambdas = "1,0.8,0.5";
  double max_pressure_rate = -1.0;
  double max_inclination_rate = 0.0;
  double inside_tolerance_mm = PlannerOptions().inside_tolerance_mm;
  double end_inside_tolerance_mm = PlannerOptions().end_inside_tolerance_mm;
  double width_margin_mm = PlannerOptions().width_margin_mm;
  double split_turn_deg = PlannerOptions().split_turn_deg;
  double extend_ends_mm = PlannerOptions().extend_ends_mm;
  bool centre_on_medial_axis = false;
  bool keep_ends = false;
  std::string corner = CornerGestureToString(PlannerOptions().corner_gesture);
  double hook_flick_mm = PlannerOptions().hook_flick_mm;
  double corner_pause_s = PlannerOptions().corner_pause_s;
  int inside_curve_points = PlannerOptions().inside_curve_points;
  bool vary_inclination = PlannerOptions().vary_inclination;
  bool split_image_strokes = PlannerOptions().split_image_strokes;
  double max_inclination_deg = PlannerOptions().max_inclination_deg;
  std::string range_policy = RangePolicyToString(PlannerOptions().range_policy);
};

// The options for `a`, with a.method's own defaults for what the user did
// not set. Throws brushlab::Error naming the flag.
PlannerOptions MakePlannerOptions(const PlannerArgs& a);
// The same with another method.
PlannerOptions MakePlannerOptions(PlannerArgs a, PlannerMethod method);

void AddPlannerOptions(CLI::App* app, PlannerArgs& a);

// `count` comma-separated finite numbers of a flag's value; throws
// brushlab::Error "FLAG 'TEXT': expected EXAMPLE" otherwise.
std::vector<double> ParseNumbers(const std::string& text, std::size_t count, const std::string& flag,
                                 const std::string& example);

}  // namespace brushlab::cli
