#include "planner/offset_evaluation.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

// One calibration session on the virtual robot and its model.
ScenarioSummary RunSession(const BenchmarkScenario& scenario, const OffsetEvaluationOptions& options) {
  BenchmarkOptions calibration = options.calibration;
  calibration.sheets = 0;  // the whole grid: the model spans it
  calibration.seed = options.seed;
  calibration.progress = options.progress;
  ScenarioSummary summary = RunBenchmarkScenario(scenario, calibration);
  if (!summary.model) {
    throw Error("offset evaluation: the session '" + scenario.name +
                "' gave too few unflagged footprints for a model (" + summary.figures.BriefReport() + ")");
  }
  return summary;
}

// The character planned from `model`, written by the robot holding `brush`.
CoverageMetrics PlanAndWrite(const Character& character, const FootprintModel& model,
                             const BrushProfile& brush, const OffsetEvaluationOptions& options) {
  const LayoutOptions layout;
  CharacterPlacement placement;
  placement.x_mm = layout.sheet_width_mm / 2.0;
  placement.y_mm = layout.sheet_height_mm / 2.0;
  placement.size_mm = options.size_mm;
  const PassagePlan plan = PlanPassage({character}, {placement}, model, options.planner, layout);
  PlanCheckOptions check = options.check;
  check.robot_brush = brush.name.empty() ? "evaluated" : brush.name;
  check.writing.profile = brush;
  const PlanCheck result = CheckPlan(plan, layout, check);
  return *result.written_metrics;
}

std::string Fixed(double value, int precision) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(precision) << value;
  return out.str();
}

}  // namespace

void OffsetEvaluationOptions::Check() const {
  if (!(size_mm > 0.0) || !std::isfinite(size_mm)) throw Error("offset evaluation: size_mm must be > 0");
  if (scenario.offset_u_mm == 0.0 && scenario.offset_u_per_pressure == 0.0 &&
      scenario.offset_u_per_inclination == 0.0) {
    throw Error("offset evaluation: the scenario '" + scenario.name +
                "' gives the brush no sideways offset (nothing to compensate)");
  }
  calibration.Check();
}

double OffsetEvaluation::MaxAbsIouDifference() const {
  double worst = 0.0;
  for (const OffsetEvaluationRow& r : rows) worst = std::max(worst, std::abs(r.IouDifference()));
  return worst;
}

std::string OffsetEvaluation::Report() const {
  std::ostringstream out;
  out << "session with the offset brush (" << offset_session.name << ", " << offset_session.what << "):\n"
      << offset_session.Report() << "session with the same brush centred:\n  "
      << centred_session.BriefReport() << "\n  registration: " << centred_session.sheets_registered << "/"
      << centred_session.sheets << " sheets registered, transform within "
      << Fixed(centred_session.transform_centre_error_mm, 3) << " mm at the centre\n";
  out << "the offset brush's model against the brush over the grid: within "
      << Fixed(offset_session.model_offset_error_mm, 3) << " mm, RMS " << Fixed(offset_session.model_offset_rms_mm, 3)
      << " mm (true offset " << Fixed(offset_session.true_offset_min_mm, 3) << ".."
      << Fixed(offset_session.true_offset_max_mm, 3) << " mm)\n";
  out << "character  IoU offset  IoU centred  difference  IoU offset uncompensated\n";
  for (const OffsetEvaluationRow& r : rows) {
    out << std::left << std::setw(11) << r.character << std::right << std::setw(10) << Fixed(r.offset.iou(), 4)
        << std::setw(13) << Fixed(r.centred.iou(), 4) << std::setw(12) << Fixed(r.IouDifference(), 4)
        << std::setw(26) << Fixed(r.uncompensated.iou(), 4) << "\n";
  }
  out << "largest |IoU difference| " << Fixed(MaxAbsIouDifference(), 4) << " over " << rows.size()
      << " characters\n";
  return out.str();
}

OffsetEvaluation EvaluateOffsetCompensation(const std::vector<Character>& em_characters,
                                            const OffsetEvaluationOptions& options) {
  options.Check();
  if (em_characters.empty()) throw Error("offset evaluation: no characters to plan");
  BenchmarkScenario centred = options.scenario;
  centred.name += "-centred";
  centred.offset_u_mm = centred.offset_u_per_pressure = centred.offset_u_per_inclination = 0.0;
  OffsetEvaluation evaluation;
  evaluation.offset_session = RunSession(options.scenario, options);
  evaluation.centred_session = RunSession(centred, options);
  const BrushProfile offset_brush = ScenarioBrushProfile(options.scenario);
  const BrushProfile centred_brush = ScenarioBrushProfile(centred);
  for (const Character& c : em_characters) {
    OffsetEvaluationRow row;
    row.character = c.name;
    row.offset = PlanAndWrite(c, *evaluation.offset_session.model, offset_brush, options);
    row.centred = PlanAndWrite(c, *evaluation.centred_session.model, centred_brush, options);
    row.uncompensated = PlanAndWrite(c, *evaluation.centred_session.model, offset_brush, options);
    if (options.progress) {
      options.progress(c.name + ": IoU " + Fixed(row.offset.iou(), 4) + " (offset brush), " +
                       Fixed(row.centred.iou(), 4) + " (centred), " + Fixed(row.uncompensated.iou(), 4) +
                       " (offset brush, centred brush's plan)");
    }
    evaluation.rows.push_back(std::move(row));
  }
  return evaluation;
}

}  // namespace brushlab
