#include "cli/refinement_options.h"

namespace brushlab::cli {

void AddRefinementOptions(CLI::App* app, PlanRefinementOptions& o) {
  app->add_option("--scatter-z", o.scatter_z,
                  "With several writings, the mean error is corrected only beyond this many of "
                  "its standard errors (0 = the plain mean, the default).")
      ->capture_default_str();
  app->add_option("--gain", o.gain, "Fraction of the measured error corrected, (0, 1].")
      ->capture_default_str();
  app->add_option("--min-advance-mm", o.min_advance_mm,
                  "A refined sample whose tool point advances less than this from the previous "
                  "one is not written, mm (< 0 = keep every sample).")
      ->capture_default_str();
  app->add_flag("--trim-ends,!--no-trim-ends", o.trim_ends,
                "Do not write a stroke's first and last samples that the photo shows too wide "
                "even at the smallest trained pressure (by more than --trim-width-error-mm).")
      ->capture_default_str();
  app->add_flag("--width-response,!--no-width-response", o.fit_width_response,
                "Fit the brush's width response over the sheet (the body's width errors against "
                "the model's width, a robust line) and correct what it predicts whole, the rest "
                "by the gain.")
      ->capture_default_str();
  app->add_flag("--correct-ends,!--no-correct-ends", o.correct_ends,
                "Move a stroke's first and last samples along the stroke by what the photo "
                "shows beyond its ends (at most --max-end-shift-mm).")
      ->capture_default_str();
  app->add_option("--max-end-shift-mm", o.max_end_shift_mm,
                  "Largest move of a stroke's end along the stroke, mm.")
      ->capture_default_str();
  app->add_option("--trim-width-error-mm", o.trim_width_error_mm,
                  "The width error beyond which --trim-ends drops an end sample, mm.")
      ->capture_default_str();
  app->add_option("--max-pressure-step-mm", o.max_pressure_step_mm, "Largest change of d per sample, mm.")
      ->capture_default_str();
  app->add_option("--max-inclination-step-deg", o.max_inclination_step_deg,
                  "Largest change of θ per sample, deg.")
      ->capture_default_str();
  app->add_option("--max-shift-mm", o.max_shift_mm, "Largest move of a footprint across its stroke, mm.")
      ->capture_default_str();
  app->add_option("--max-inclination-deg", o.max_inclination_deg, "Upper bound of θ (the planner's), deg.")
      ->capture_default_str();
}

}  // namespace brushlab::cli
