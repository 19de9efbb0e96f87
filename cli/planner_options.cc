#include "cli/planner_options.h"

#include <cmath>
#include <sstream>

#include "datasets/error.h"

namespace brushlab::cli {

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
  o.end_inside_tolerance_mm = a.end_inside_tolerance_mm;
  o.width_margin_mm = a.width_margin_mm;
  o.split_turn_deg = a.split_turn_deg;
  o.extend_ends_mm = a.extend_ends_mm;
  o.centre_on_chord = !a.centre_on_medial_axis;
  o.range_policy = StringToRangePolicy(a.range_policy);
  o.trim_ends = !a.keep_ends;
  o.corner_gesture = StringToCornerGesture(a.corner);
  o.hook_flick_mm = a.hook_flick_mm;
  o.corner_pause_s = a.corner_pause_s;
  o.inside_curve_points = a.inside_curve_points;
  o.vary_inclination = a.vary_inclination;
  o.split_image_strokes = a.split_image_strokes;
  // Varying θ needs a rate limit (PlannerOptions::Check); 0.5 deg/mm unless
  // set: at 2 deg/mm the virtual robot's ink spreads where the brush tilts
  // (written outlying 0.09 at 0.5 against 0.49 at 2, on 10 characters).
  if (o.vary_inclination && o.max_inclination_rate_deg_per_mm <= 0.0) {
    o.max_inclination_rate_deg_per_mm = 0.5;
  }
  o.max_inclination_deg = a.max_inclination_deg;
  o.Check();
  return o;
}

PlannerOptions MakePlannerOptions(PlannerArgs a, PlannerMethod method) {
  a.method = PlannerMethodToString(method);
  return MakePlannerOptions(a);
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
  app->add_option("--end-tolerance-mm", a.end_inside_tolerance_mm,
                  "inside: within 3 mm of a stroke's (or a split stroke part's) ends, a vertex "
                  "this far outside the outline counts as inside (< 0 = --inside-tolerance-mm).")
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
  app->add_option("--corner", a.corner,
                  "inside: at a sharp turn (--split-turn-deg) the brush lifts and presses again "
                  "(lift) or stays down and turns at the corner (turn).")
      ->capture_default_str();
  app->add_option("--hook-flick-mm", a.hook_flick_mm,
                  "inside: the flick of a hook: no lift at a sharp turn followed by less than "
                  "this much of the stroke; the brush runs on and leaves along the hook while "
                  "lifting, mm (0 = no flick).")
      ->capture_default_str();
  app->add_option("--inside-curve-points", a.inside_curve_points,
                  "inside: hold the curve through the footprint's 8 vertices inside the outline, "
                  "this many points per side segment (1 = the vertices alone).")
      ->capture_default_str();
  app->add_option("--corner-pause-s", a.corner_pause_s,
                  "inside: at a sharp turn (--split-turn-deg, and the turn before a flicked "
                  "hook) the brush stays pressed this long before it turns or lifts, written as "
                  "G4 P<seconds> at that sample, s (0 = no pause).")
      ->capture_default_str();
  app->add_flag("--vary-inclination,!--no-vary-inclination", a.vary_inclination,
                "inside: where a footprint sticks out, choose d and θ together (the largest "
                "footprint inside, θ up to --max-inclination-deg) instead of pressing less at "
                "the lowest θ; θ changes by at most --max-inclination-rate, 0.5 deg/mm unless set).");
  app->add_option("--max-inclination-deg", a.max_inclination_deg,
                  "The largest inclination searched (within the model's training range), deg.")
      ->capture_default_str();
  app->add_flag("--split-image-strokes,!--no-split-image-strokes", a.split_image_strokes,
                "inside: a stroke from an image (--image, glyphs) is split at its sharp turns "
                "too, its widths with it (the brush lifts and presses again there); "
                "--no-split-image-strokes writes it through its turns with the brush down.");
  app->add_flag("--keep-ends", a.keep_ends,
                "inside: write the end samples whose footprint sticks out even at the smallest "
                "pressure allowed (default: touch down and lift off where it fits).");
  app->add_flag("--centre-on-medial-axis", a.centre_on_medial_axis,
                "inside: keep the footprint centre on the medial axis, not the chord's middle.");
}

}  // namespace brushlab::cli
