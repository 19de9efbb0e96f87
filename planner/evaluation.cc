#include "planner/evaluation.h"

#include <algorithm>
#include <ctime>
#include <iomanip>
#include <numeric>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

// CPU time of this thread: the planning's own cost, not the machine's load.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

PassagePlan PlanPassage(const std::vector<Character>& em_characters,
                        const std::vector<CharacterPlacement>& placements,
                        const FootprintModel& model, const PlannerOptions& options,
                        const LayoutOptions& layout) {
  THROW_CHECK(em_characters.size() == placements.size());
  PassagePlan plan;
  plan.placements = placements;
  for (std::size_t c = 0; c < em_characters.size(); ++c) {
    plan.characters.push_back(PlaceCharacter(em_characters[c], placements[c]));
  }
  plan.strokes = PlanCharacters(plan.characters, model, options);
  plan.program = MakePlanProgram(plan.strokes, layout, "planned characters: " + std::to_string(em_characters.size()) +
                                                           ", method " +
                                                           PlannerMethodToString(options.method));
  return plan;
}

PlanCheck CheckPlan(const PassagePlan& plan, const LayoutOptions& layout,
                    const PlanCheckOptions& options) {
  PlanCheck check;
  check.frame = FrameFor(plan.strokes, options.simulation);
  check.target = RasteriseTarget(plan.strokes, check.frame);
  check.simulated =
      RasteriseSweep(plan.strokes, check.frame, options.simulation.footprint_curve_points);
  check.simulated_metrics = CompareMasks(check.target, check.simulated);
  PartCostOptions parts = options.parts;
  parts.footprint_curve_points = options.simulation.footprint_curve_points;
  check.simulated_costs = AttributeCosts(plan.strokes, check.target, check.simulated, parts);
  if (!options.robot_brush.empty()) {
    VirtualWritingOptions writing = options.writing;
    writing.brush = options.robot_brush;
    VirtualWriting written = WriteWithVirtualRobot(plan.program, layout, check.frame, writing);
    check.written_metrics = CompareMasks(check.target, written.ink);
    check.written_costs = AttributeCosts(plan.strokes, check.target, written.ink, parts);
    check.written = std::move(written.ink);
    check.written_grey = std::move(written.grey);
  }
  return check;
}

const std::string& EvaluationCharacters() {
  static const std::string kSet =
      "永的一是不了人我在有他这中大来上国个到说们为子和你地出道也时年得就那要下以生会自着去之过家学对可她里"
      "后小么心多天而能好都然没日于起还发成事只作当想看文无开手十用主行方又如前所本见经头面公同三已老从动两";
  return kSet;
}

double MethodEvaluation::MeanSimulated(double (CoverageMetrics::*figure)() const) const {
  if (simulated.empty()) return 0.0;
  double sum = 0.0;
  for (const CoverageMetrics& m : simulated) sum += (m.*figure)();
  return sum / static_cast<double>(simulated.size());
}

double MethodEvaluation::MeanWritten(double (CoverageMetrics::*figure)() const) const {
  if (written.empty()) return 0.0;
  double sum = 0.0;
  for (const CoverageMetrics& m : written) sum += (m.*figure)();
  return sum / static_cast<double>(written.size());
}

double MethodEvaluation::MeanPlanningSeconds() const {
  if (planning_s.empty()) return 0.0;
  return std::accumulate(planning_s.begin(), planning_s.end(), 0.0) /
         static_cast<double>(planning_s.size());
}

double MethodEvaluation::MaxPlanningSeconds() const {
  return planning_s.empty() ? 0.0 : *std::max_element(planning_s.begin(), planning_s.end());
}

std::vector<MethodEvaluation> EvaluatePlanner(
    const std::vector<Character>& em_characters, const FootprintModel& model,
    const LayoutOptions& layout, const EvaluationOptions& options,
    const std::function<void(std::size_t, std::size_t)>& progress) {
  std::vector<MethodEvaluation> out;
  for (PlannerMethod method : options.methods) {
    MethodEvaluation e;
    e.method = method;
    out.push_back(e);
  }
  const std::size_t total = em_characters.size() * options.methods.size();
  std::size_t done = 0;
  CharacterPlacement placement;
  placement.x_mm = layout.sheet_width_mm / 2.0;
  placement.y_mm = layout.sheet_height_mm / 2.0;
  placement.size_mm = options.size_mm;
  for (const Character& c : em_characters) {
    for (std::size_t m = 0; m < options.methods.size(); ++m) {
      PlannerOptions planner = options.planner;
      planner.method = options.methods[m];
      const double start = ThreadCpuSeconds();
      const PassagePlan plan = PlanPassage({c}, {placement}, model, planner, layout);
      const double planning_s = ThreadCpuSeconds() - start;
      const PlanCheck check = CheckPlan(plan, layout, options.check);
      MethodEvaluation& e = out[m];
      e.characters.push_back(c.name);
      e.planning_s.push_back(planning_s);
      const RangeCount range = CountOutOfRange(plan.strokes);
      e.samples += range.samples;
      e.samples_out_of_range += range.out_of_range;
      e.simulated.push_back(check.simulated_metrics);
      e.target_mm2 += check.simulated_metrics.target_mm2;
      const PartCosts& costs = check.written_costs ? *check.written_costs : check.simulated_costs;
      if (check.written_metrics) e.written.push_back(*check.written_metrics);
      for (int p = 0; p < kStrokeParts; ++p) {
        e.outlying_mm2[p] += costs.outlying_total_mm2[p];
        e.missed_mm2[p] += costs.missed_total_mm2[p];
      }
      e.missed_crossing_mm2 += costs.missed_crossing_total_mm2;
      ++done;
      if (progress) progress(done, total);
    }
  }
  return out;
}

std::vector<MethodEvaluation> EvaluatePlannerMethods(
    const std::vector<Character>& em_characters, const FootprintModel& model,
    const LayoutOptions& layout, const std::vector<PlannerOptions>& planners,
    const EvaluationOptions& options,
    const std::function<void(PlannerMethod, std::size_t, std::size_t)>& progress) {
  std::vector<MethodEvaluation> results;
  for (const PlannerOptions& planner : planners) {
    EvaluationOptions one = options;
    one.methods = {planner.method};
    one.planner = planner;
    const auto step = [&](std::size_t done, std::size_t total) {
      if (progress) progress(planner.method, done, total);
    };
    results.push_back(EvaluatePlanner(em_characters, model, layout, one, step).front());
  }
  return results;
}

std::string FormatEvaluationTables(const std::vector<MethodEvaluation>& results, bool robot) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "method   | simulated: coverage outlying  IoU  | robot: coverage outlying  IoU\n";
  for (const MethodEvaluation& e : results) {
    out << std::left << std::setw(8) << PlannerMethodToString(e.method) << std::right
        << " |            " << e.MeanSimulated(&CoverageMetrics::coverage) << "    "
        << e.MeanSimulated(&CoverageMetrics::outlying) << "  "
        << e.MeanSimulated(&CoverageMetrics::iou) << " |";
    if (!e.written.empty()) {
      out << "        " << e.MeanWritten(&CoverageMetrics::coverage) << "    "
          << e.MeanWritten(&CoverageMetrics::outlying) << "  "
          << e.MeanWritten(&CoverageMetrics::iou);
    }
    out << "\n";
  }
  out << "planning CPU time per character (trajectories and robot program), samples outside "
         "the model's training range:\n";
  for (const MethodEvaluation& e : results) {
    out << std::left << std::setw(8) << PlannerMethodToString(e.method) << std::right
        << " | mean " << std::setprecision(1) << 1e3 * e.MeanPlanningSeconds() << " ms, max "
        << 1e3 * e.MaxPlanningSeconds() << " ms | " << e.samples_out_of_range << " of "
        << e.samples << " samples out of range\n"
        << std::setprecision(3);
  }
  out << "where the area is lost (" << (robot ? "robot" : "simulated")
      << "), % of the target area: outlying start/body/end/turn/hook | missed "
         "start/body/end/turn/hook/crossing\n";
  for (const MethodEvaluation& e : results) {
    const double scale = e.target_mm2 > 0 ? 100.0 / e.target_mm2 : 0.0;
    out << std::left << std::setw(8) << PlannerMethodToString(e.method) << std::right << " |"
        << std::setprecision(1);
    for (double a : e.outlying_mm2) out << " " << std::setw(5) << a * scale;
    out << " |";
    for (double a : e.missed_mm2) out << " " << std::setw(5) << a * scale;
    out << " " << std::setw(5) << e.missed_crossing_mm2 * scale << "\n" << std::setprecision(3);
  }
  return out.str();
}

std::string EvaluationCsv(const std::vector<MethodEvaluation>& results) {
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
  return out.str();
}

}  // namespace brushlab
