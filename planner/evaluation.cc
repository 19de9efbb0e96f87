#include "planner/evaluation.h"

#include <algorithm>
#include <ctime>
#include <numeric>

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
  check.simulated = RasteriseSweep(plan.strokes, check.frame);
  check.simulated_metrics = CompareMasks(check.target, check.simulated);
  check.simulated_costs = AttributeCosts(plan.strokes, check.target, check.simulated, options.parts);
  if (!options.robot_brush.empty()) {
    VirtualWritingOptions writing = options.writing;
    writing.brush = options.robot_brush;
    VirtualWriting written = WriteWithVirtualRobot(plan.program, layout, check.frame, writing);
    check.written_metrics = CompareMasks(check.target, written.ink);
    check.written_costs = AttributeCosts(plan.strokes, check.target, written.ink, options.parts);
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
      for (int p = 0; p < 4; ++p) {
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

}  // namespace brushlab
