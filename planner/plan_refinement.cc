#include "planner/plan_refinement.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "acquisition/kinematics.h"
#include "datasets/error.h"
#include "planner/plan_program.h"
#include "planner/trajectory.h"

namespace brushlab {
namespace {


// StepWidth stops once the model's width is this close to its goal, mm
// (far below the photo's 0.1 mm pixel).
constexpr double kWidthToleranceMm = 1e-3;

Vec2 Forward(double heading_deg) {
  const double h = heading_deg * std::numbers::pi / 180.0;
  return Vec2(std::cos(h), std::sin(h));
}
Vec2 Right(const Vec2& forward) { return Vec2(forward.y(), -forward.x()); }

// What the photo shows across one sample, from the area the assessment
// attributed to it (assessment.h SampleAssessment: the ink outside the
// target and the target missed nearest to this sample, left and right of
// travel): over the stretch of stroke the sample stands for, an area beyond
// (or short of) an edge is that edge's displacement times the stretch.
struct Across {
  // Ink minus target: width and centre (along +u, right of travel), mm.
  std::optional<double> width_error_mm;
  std::optional<double> centre_error_mm;
};

Across MeasureAcross(const SampleAssessment* a, double stretch_mm, const PlanRefinementOptions& o) {
  Across out;
  if (a == nullptr) return out;
  const double right = std::clamp((a->outlying_right_mm2 - a->missed_right_mm2) / stretch_mm,
                                  -o.search_mm, o.search_mm);
  const double left = std::clamp((a->outlying_left_mm2 - a->missed_left_mm2) / stretch_mm,
                                 -o.search_mm, o.search_mm);
  out.width_error_mm = right + left;
  out.centre_error_mm = 0.5 * (right - left);
  return out;
}

// Averages over +- window along the arc of the measured values; samples not
// measured take the nearest measured average (0 when the stroke has none).
std::vector<double> Smooth(const std::vector<std::optional<double>>& values,
                           const std::vector<double>& arc, double window) {
  const std::size_t n = values.size();
  std::vector<double> out(n, 0.0);
  std::vector<bool> have(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    int count = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (values[j] && std::abs(arc[j] - arc[i]) <= window) {
        sum += *values[j];
        ++count;
      }
    }
    if (count > 0) {
      out[i] = sum / count;
      have[i] = true;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (have[i]) continue;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      if (have[j] && std::abs(arc[j] - arc[i]) < best) {
        best = std::abs(arc[j] - arc[i]);
        out[i] = out[j];
      }
    }
  }
  return out;
}

// Each writing's errors smoothed along the stroke (Smooth), then their mean
// over the writings shrunk towards 0 by z of its standard errors (a soft
// threshold): what repeats from one writing to the next, less what may
// scatter. `se` gets the standard error per sample, `within` is set where
// the mean lay within z of it.
std::vector<double> SystematicPart(const std::vector<std::vector<std::optional<double>>>& writings,
                                   const std::vector<double>& arc, double window, double z,
                                   std::vector<double>* se, std::vector<bool>* within) {
  const std::size_t n = arc.size();
  const std::size_t m = writings.size();
  std::vector<std::vector<double>> smoothed;
  for (const auto& values : writings) smoothed.push_back(Smooth(values, arc, window));
  std::vector<double> out(n, 0.0);
  se->assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    for (std::size_t w = 0; w < m; ++w) sum += smoothed[w][i];
    const double mean = sum / static_cast<double>(m);
    out[i] = mean;
    if (m < 2) continue;
    double squares = 0.0;
    for (std::size_t w = 0; w < m; ++w) squares += (smoothed[w][i] - mean) * (smoothed[w][i] - mean);
    (*se)[i] = std::sqrt(squares / static_cast<double>(m - 1) / static_cast<double>(m));
    const double bound = z * (*se)[i];
    if (z > 0.0 && std::abs(mean) <= bound) (*within)[i] = true;
    out[i] = mean > 0.0 ? std::max(0.0, mean - bound) : std::min(0.0, mean + bound);
  }
  return out;
}

double Clamp(double v, double lo, double hi, bool* clamped) {
  const double c = std::clamp(v, lo, hi);
  if (c != v) *clamped = true;
  return c;
}

bool PoseWithinMachine(const PlannedSample& s, const LayoutOptions& layout) {
  const Pose5 p = SamplePose(s, layout);
  const RollPitch ab = RollPitchFor(s.inclination_deg, s.heading_deg);
  return p.x_mm >= layout.workspace_min_x_mm && p.x_mm <= layout.workspace_max_x_mm &&
         p.y_mm >= layout.workspace_min_y_mm && p.y_mm <= layout.workspace_max_y_mm &&
         p.z_mm >= layout.workspace_min_z_mm && p.z_mm <= layout.workspace_max_z_mm &&
         std::max(std::abs(ab.roll_deg), std::abs(ab.pitch_deg)) <= layout.workspace_max_tilt_deg;
}

// The sample's footprint at its (d, θ), centre and heading.
void Place(FootprintEvaluator& e, PlannedSample* s) {
  e.Evaluate(s->pressure_mm, s->inclination_deg);
  const Vec2 forward = Forward(s->heading_deg);
  s->tool = s->centre - SheetFromFootprint(Vec2::Zero(), forward, e.centre());
  for (int k = 0; k < 8; ++k) s->footprint[k] = SheetFromFootprint(s->tool, forward, e.vertex(k));
  s->width_mm = e.width_mm();
  s->out_of_range = e.out_of_range();
  s->outside_mm = 0.0;
}

// The (d, θ) that changes the true brush's width by dw, mm: minimum-norm
// steps in (d, θ / scale) on the model's width derivatives, the change the
// model should see being dw / derivative_scale (the true brush widens
// derivative_scale times as fast, WidthResponse), iterated
// (width_step_iterations, Newton's method on the model's width, whose curve
// is not straight over a millimetre of d); the whole step bounded by
// max_pressure_step_mm and max_inclination_step_deg, then held within the
// model's training range and the inclination bounds.
struct WidthStep {
  double pressure_mm = 0.0;
  double inclination_deg = 0.0;
  bool bounded = false;
  bool at_range_edge = false;
  // Narrower than the smallest trained pressure gives.
  bool below_range = false;
};

WidthStep StepWidth(FootprintEvaluator& e, const PlannedSample& p, double dw, double derivative_scale,
                    const VariableRange& d_range, double t_lo, double t_hi,
                    const PlanRefinementOptions& o) {
  WidthStep out;
  out.pressure_mm = p.pressure_mm;
  out.inclination_deg = p.inclination_deg;
  e.Evaluate(p.pressure_mm, p.inclination_deg);
  const double goal = e.width_mm() + dw / derivative_scale;
  for (int it = 0; it < o.width_step_iterations; ++it) {
    if (it > 0) e.Evaluate(out.pressure_mm, out.inclination_deg);
    const double miss = goal - e.width_mm();
    if (it > 0 && std::abs(miss) < kWidthToleranceMm) break;
    const double w_d = e.by_pressure(6).x() - e.by_pressure(2).x();
    const double w_t = (e.by_inclination(6).x() - e.by_inclination(2).x()) * o.inclination_scale_deg;
    // θ moves only where it may (the default plans hold θ at its lower
    // bound: a step below it is d's alone).
    const bool t_free = !(miss * w_t < 0.0 && out.inclination_deg <= t_lo + 1e-9) &&
                        !(miss * w_t > 0.0 && out.inclination_deg >= t_hi - 1e-9);
    const double norm = w_d * w_d + (t_free ? w_t * w_t : 0.0);
    if (norm <= 1e-12) break;
    const double d_raw = out.pressure_mm + miss * w_d / norm;
    const double t_raw = out.inclination_deg + (t_free ? miss * w_t / norm * o.inclination_scale_deg : 0.0);
    bool bounded = false, edge = false;
    double d = p.pressure_mm +
               Clamp(d_raw - p.pressure_mm, -o.max_pressure_step_mm, o.max_pressure_step_mm, &bounded);
    double t = p.inclination_deg + Clamp(t_raw - p.inclination_deg, -o.max_inclination_step_deg,
                                         o.max_inclination_step_deg, &bounded);
    out.below_range = dw < 0.0 && d < d_range.min;
    d = Clamp(d, d_range.min, d_range.max, &edge);
    t = Clamp(t, t_lo, t_hi, &edge);
    out.bounded = bounded;
    out.at_range_edge = edge;
    if (d == out.pressure_mm && t == out.inclination_deg) break;  // held at a bound
    out.pressure_mm = d;
    out.inclination_deg = t;
  }
  return out;
}

// A stroke's end (its last sample, or its first when !last) moved along its
// heading by what the photos show beyond it (SampleAssessment's beyond
// areas: the target missed past the ink's end, the ink run past the
// target's), over the footprint's width: the ink's end moves with the
// sample, one for one, so the move is gain times the mean error over the
// writings, bounded by max_end_shift_mm, a shortening by half the way to
// the neighbouring sample. Returns 1 if the end moved (`abs_sum` gets
// |move|), 0 if not.
int MoveEnd(FootprintEvaluator& e, const std::vector<const SampleAssessment*>& writings, bool last,
            const LayoutOptions& layout, const PlanRefinementOptions& o,
            std::vector<PlannedSample>* samples, double* abs_sum) {
  const std::size_t n = samples->size();
  if (n < 2) return 0;
  PlannedSample& p = last ? samples->back() : samples->front();
  const PlannedSample& neighbour = last ? (*samples)[n - 2] : (*samples)[1];
  double error = 0.0;
  int count = 0;
  for (const SampleAssessment* a : writings) {
    if (a == nullptr) continue;
    error += (a->outlying_beyond_mm2 - a->missed_beyond_mm2) / std::max(p.width_mm, o.min_stretch_mm);
    ++count;
  }
  if (count == 0) return 0;
  error /= count;
  if (std::abs(error) <= o.dead_band_mm) return 0;
  // + extends the stroke.
  double move = std::clamp(-o.gain * error, -o.max_end_shift_mm, o.max_end_shift_mm);
  const Vec2 forward = Forward(p.heading_deg);
  const double room = std::abs((p.centre - neighbour.centre).dot(forward));
  move = std::max(move, -0.5 * room);
  const PlannedSample before = p;
  p.centre += (last ? move : -move) * forward;
  Place(e, &p);
  if (!PoseWithinMachine(p, layout)) {
    p = before;
    return 0;
  }
  *abs_sum += std::abs(move);
  return 1;
}

// Drops the runs of `too_wide` samples at the stroke's start and end
// (keeping two samples at least): the brush touches down later and lifts
// earlier where even the smallest trained footprint overflows. A corner
// pause on a dropped end sample moves to the new last sample. Returns how
// many were dropped.
int TrimEnds(const std::vector<bool>& too_wide, std::vector<PlannedSample>* samples) {
  const std::size_t n = samples->size();
  std::size_t first = 0, last = n;
  while (first + 2 < last && too_wide[first]) ++first;
  while (last > first + 2 && too_wide[last - 1]) --last;
  if (first == 0 && last == n) return 0;
  double dwell_s = 0.0;
  for (std::size_t i = last; i < n; ++i) dwell_s = std::max(dwell_s, (*samples)[i].dwell_s);
  std::vector<PlannedSample> kept(samples->begin() + static_cast<std::ptrdiff_t>(first),
                                  samples->begin() + static_cast<std::ptrdiff_t>(last));
  kept.back().dwell_s = std::max(kept.back().dwell_s, dwell_s);
  *samples = std::move(kept);
  return static_cast<int>(n - (last - first));
}

}  // namespace

void PlanRefinementOptions::Check() const {
  if (!(gain > 0.0 && gain <= 1.0)) throw Error("PlanRefinementOptions: gain must be in (0, 1]");
  if (!(max_pressure_step_mm > 0.0)) throw Error("PlanRefinementOptions: max_pressure_step_mm must be > 0");
  if (!(max_inclination_step_deg >= 0.0)) {
    throw Error("PlanRefinementOptions: max_inclination_step_deg must be >= 0");
  }
  if (!(max_shift_mm >= 0.0)) throw Error("PlanRefinementOptions: max_shift_mm must be >= 0");
  if (!(min_inclination_deg < max_inclination_deg)) {
    throw Error("PlanRefinementOptions: min_inclination_deg must be < max_inclination_deg");
  }
  if (!(inclination_scale_deg > 0.0)) throw Error("PlanRefinementOptions: inclination_scale_deg must be > 0");
  if (!(search_mm > 0.0)) throw Error("PlanRefinementOptions: search_mm must be > 0");
  if (!(min_stretch_mm > 0.0)) throw Error("PlanRefinementOptions: min_stretch_mm must be > 0");
  if (!(smoothing_mm >= 0.0)) throw Error("PlanRefinementOptions: smoothing_mm must be >= 0");
  if (!(shift_smoothing_mm >= 0.0)) throw Error("PlanRefinementOptions: shift_smoothing_mm must be >= 0");
  if (!(max_shift_rate >= 0.0)) throw Error("PlanRefinementOptions: max_shift_rate must be >= 0");
  if (!(dead_band_mm >= 0.0)) throw Error("PlanRefinementOptions: dead_band_mm must be >= 0");
  if (!std::isfinite(min_advance_mm)) throw Error("PlanRefinementOptions: min_advance_mm must be finite");
  if (!(trim_width_error_mm >= 0.0)) throw Error("PlanRefinementOptions: trim_width_error_mm must be >= 0");
  if (!(scatter_z >= 0.0)) throw Error("PlanRefinementOptions: scatter_z must be >= 0");
  if (width_step_iterations < 1) throw Error("PlanRefinementOptions: width_step_iterations must be >= 1");
  if (!(min_response_scale > 0.0 && min_response_scale <= 1.0 && max_response_scale >= 1.0)) {
    throw Error("PlanRefinementOptions: the response scale's bounds must be 0 < min <= 1 <= max");
  }
  response.Check();
  if (!(max_end_shift_mm >= 0.0)) throw Error("PlanRefinementOptions: max_end_shift_mm must be >= 0");
}

std::string PlanRefinementSummary::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << changed << " of " << samples
      << " samples changed (" << measured << " measured across";
  if (writings > 1) {
    out << " on " << writings << " writings, standard error of width " << mean_width_se_mm
        << " mm and centre " << mean_centre_se_mm << " mm, " << within_scatter
        << " samples within " << "the scatter";
  }
  out << "; width error mean "
      << mean_width_error_mm << " mm, |centre error| " << mean_abs_centre_error_mm
      << " mm); mean |Δd| " << mean_abs_pressure_step_mm << " mm, |Δθ| "
      << mean_abs_inclination_step_deg << " deg, |shift| " << mean_abs_shift_mm << " mm; "
      << bounded_steps << " steps bounded, " << dropped << " samples dropped (the tool point not moving forward), "
      << trimmed << " trimmed at stroke ends (too wide at the smallest pressure), " << at_range_edge << " held at the training range "
      << "or inclination bounds, " << at_machine_limit << " at the machine's limits; "
      << ends_moved << " stroke ends moved along (mean " << mean_abs_end_shift_mm << " mm); "
      << response.BriefReport();
  if (response.fitted) out << ", d stepped for a width " << derivative_scale << " times as steep as the model's";
  return out.str();
}

PlanFileData RefinePlan(const PlanFileData& parent, const std::string& parent_path,
                        const Assessment& assessment, const FootprintModel& model,
                        const PlanRefinementOptions& o, PlanRefinementSummary* summary_out) {
  return RefinePlan(parent, parent_path, std::vector<Assessment>{assessment}, model, o, summary_out);
}

PlanFileData RefinePlan(const PlanFileData& parent, const std::string& parent_path,
                        const std::vector<Assessment>& assessments, const FootprintModel& model,
                        const PlanRefinementOptions& o, PlanRefinementSummary* summary_out) {
  o.Check();
  if (assessments.empty()) throw Error(parent_path + ": no assessment to refine the plan from");
  for (const Assessment& assessment : assessments) {
    if (assessment.plan_id != parent.plan_id) {
      throw Error(parent_path + ": its assessment is of plan " + assessment.plan_id +
                  ", not of this plan (" + parent.plan_id + "): assess it again");
    }
  }
  if (!parent.has_sheet) {
    throw Error(parent_path + ": the plan does not say where its sheet lies (/sheet)");
  }
  if (parent.strokes.empty()) throw Error(parent_path + ": the plan has no strokes");
  LayoutOptions layout;
  layout.sheet_width_mm = parent.sheet_width_mm;
  layout.sheet_height_mm = parent.sheet_height_mm;
  layout.sheet_origin_x_mm = parent.sheet_origin_x_mm;
  layout.sheet_origin_y_mm = parent.sheet_origin_y_mm;
  const VariableRange d_range = model.pressure_range_mm();
  const VariableRange t_range = model.inclination_range_deg();
  const double t_lo = std::max(t_range.min, o.min_inclination_deg);
  const double t_hi = std::min(t_range.max, o.max_inclination_deg);

  PlanFileData out = parent;
  out.plan_id.clear();
  out.created_utc.clear();
  out.software_version.clear();
  out.figures.clear();
  out.images.clear();
  out.writing.reset();
  out.parent_plan_id = parent.plan_id;
  out.parent_plan_file = std::filesystem::path(parent_path).filename().string();
  out.refinement = parent.refinement + 1;

  const std::size_t writings = assessments.size();
  std::vector<std::map<std::pair<int, int>, const SampleAssessment*>> by_sample(writings);
  for (std::size_t w = 0; w < writings; ++w) {
    for (const SampleAssessment& a : assessments[w].samples) by_sample[w][{a.stroke, a.sample}] = &a;
  }
  PlanRefinementSummary sum;
  sum.writings = static_cast<int>(writings);
  FootprintEvaluator e(model);
  double width_sum = 0.0, centre_sum = 0.0, width_se_sum = 0.0, centre_se_sum = 0.0;
  // Per stroke and sample: the width error and the shift to make.
  std::vector<std::vector<double>> width_errors(out.strokes.size()), shifts(out.strokes.size());
  std::vector<std::vector<bool>> shifts_bounded(out.strokes.size());
  for (std::size_t k = 0; k < out.strokes.size(); ++k) {
    const StrokeTrajectory& s = out.strokes[k];
    const std::size_t n = s.samples.size();
    std::vector<std::vector<std::optional<double>>> width(writings, std::vector<std::optional<double>>(n));
    std::vector<std::vector<std::optional<double>>> centre = width;
    std::vector<double> arc(n);
    for (std::size_t i = 0; i < n; ++i) arc[i] = s.samples[i].medial.arc_mm;
    for (std::size_t i = 0; i < n; ++i) {
      const double before = i > 0 ? arc[i] - arc[i - 1] : 0.0;
      const double after = i + 1 < n ? arc[i + 1] - arc[i] : 0.0;
      const double stretch = std::max(o.min_stretch_mm, 0.5 * (before + after));
      for (std::size_t w = 0; w < writings; ++w) {
        const auto it = by_sample[w].find({static_cast<int>(k), static_cast<int>(i)});
        const Across m = MeasureAcross(it == by_sample[w].end() ? nullptr : it->second, stretch, o);
        width[w][i] = m.width_error_mm;
        centre[w][i] = m.centre_error_mm;
        if (m.width_error_mm && m.centre_error_mm) {
          ++sum.measured;
          width_sum += *m.width_error_mm;
          centre_sum += std::abs(*m.centre_error_mm);
        }
      }
    }
    std::vector<double> width_se, centre_se;
    std::vector<bool> within(n, false);
    const std::vector<double> width_error =
        SystematicPart(width, arc, o.smoothing_mm, o.scatter_z, &width_se, &within);
    // The shifts along the stroke, smooth and slowly varying: the robot
    // turns the brush to the tool point's direction of travel, so a shift
    // that changes fast along the stroke turns the footprints.
    std::vector<double> shift =
        SystematicPart(centre, arc, o.shift_smoothing_mm, o.scatter_z, &centre_se, &within);
    for (std::size_t i = 0; i < n; ++i) {
      width_se_sum += width_se[i];
      centre_se_sum += centre_se[i];
      sum.within_scatter += within[i];
    }
    for (double& v : shift) v = std::abs(v) > o.dead_band_mm ? -o.gain * v : 0.0;
    std::vector<bool> shift_bounded(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      bool b = false;
      shift[i] = Clamp(shift[i], -o.max_shift_mm, o.max_shift_mm, &b);
      shift_bounded[i] = b;
    }
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t step = 1; step < n; ++step) {
        const std::size_t i = pass == 0 ? step : n - 1 - step;
        const std::size_t j = pass == 0 ? i - 1 : i + 1;
        const double limit = o.max_shift_rate * std::abs(arc[i] - arc[j]);
        bool b = false;
        shift[i] = Clamp(shift[i], shift[j] - limit, shift[j] + limit, &b);
        shift_bounded[i] = shift_bounded[i] || b;
      }
    }
    width_errors[k] = width_error;
    shifts[k] = std::move(shift);
    shifts_bounded[k] = std::move(shift_bounded);
  }

  // Whether the photo's first writing placed a sample in its stroke's body
  // (not at a start, end, turn, hook or crossing, where the ink's outline
  // is not the swept width's alone).
  const auto in_body = [&](std::size_t k, std::size_t i) {
    const auto it = by_sample[0].find({static_cast<int>(k), static_cast<int>(i)});
    return it != by_sample[0].end() && it->second->part == AssessedPart::kBody;
  };
  // The brush's width response over the sheet (width_response.h): the
  // errors of the body's samples against the model's width there.
  WidthResponse response;
  if (o.fit_width_response) {
    std::vector<WidthResponseSample> fit_samples;
    for (std::size_t k = 0; k < out.strokes.size(); ++k) {
      const StrokeTrajectory& s = out.strokes[k];
      for (std::size_t i = 0; i < s.samples.size(); ++i) {
        if (!in_body(k, i)) continue;
        e.Evaluate(s.samples[i].pressure_mm, s.samples[i].inclination_deg);
        fit_samples.push_back({e.width_mm(), width_errors[k][i], static_cast<int>(k)});
      }
    }
    response = FitWidthResponse(fit_samples, o.response);
  }
  bool scale_bounded = false;
  const double derivative_scale =
      Clamp(1.0 + response.slope, o.min_response_scale, o.max_response_scale, &scale_bounded);
  sum.bounded_steps += scale_bounded;
  sum.response = response;
  sum.derivative_scale = derivative_scale;

  for (std::size_t k = 0; k < out.strokes.size(); ++k) {
    StrokeTrajectory& s = out.strokes[k];
    const std::size_t n = s.samples.size();
    const std::vector<double>& width_error = width_errors[k];
    const std::vector<double>& shift = shifts[k];
    const std::vector<bool>& shift_bounded = shifts_bounded[k];
    // Samples the photo shows too wide even at the smallest trained
    // pressure (by more than trim_width_error_mm).
    std::vector<bool> too_wide(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      PlannedSample& p = s.samples[i];
      ++sum.samples;
      const PlannedSample before = p;
      bool bounded = false, edge = false;
      // Width: in the body, what the response says the brush repeats at
      // this width is corrected whole, the rest (local to the sample, and
      // what the writings' scatter left in their mean) by the gain.
      if (std::abs(width_error[i]) > o.dead_band_mm) {
        e.Evaluate(p.pressure_mm, p.inclination_deg);
        // The line holds for the body it was fitted to; at the ends and
        // turns the error is the gain's alone.
        const double systematic = in_body(k, i) ? response.Predict(e.width_mm()) : 0.0;
        const double dw = -(systematic + o.gain * (width_error[i] - systematic));
        const WidthStep step = StepWidth(e, p, dw, derivative_scale, d_range, t_lo, t_hi, o);
        bounded = step.bounded;
        edge = step.at_range_edge;
        too_wide[i] = step.below_range && width_error[i] > o.trim_width_error_mm;
        p.pressure_mm = step.pressure_mm;
        p.inclination_deg = step.inclination_deg;
      }
      // Position: the centre across the stroke.
      p.centre += shift[i] * Right(Forward(p.heading_deg));
      bounded = bounded || shift_bounded[i];
      Place(e, &p);
      if (!PoseWithinMachine(p, layout)) {
        p = before;
        ++sum.at_machine_limit;
      }
      sum.bounded_steps += bounded;
      sum.at_range_edge += edge;
      const double dd = std::abs(p.pressure_mm - before.pressure_mm);
      const double dt = std::abs(p.inclination_deg - before.inclination_deg);
      const double ds = (p.centre - before.centre).norm();
      if (dd > 0 || dt > 0 || ds > 0) ++sum.changed;
      sum.mean_abs_pressure_step_mm += dd;
      sum.mean_abs_inclination_step_deg += dt;
      sum.mean_abs_shift_mm += ds;
    }
    if (o.correct_ends) {
      std::vector<const SampleAssessment*> first(writings, nullptr), last(writings, nullptr);
      for (std::size_t w = 0; w < writings; ++w) {
        const auto f = by_sample[w].find({static_cast<int>(k), 0});
        const auto l = by_sample[w].find({static_cast<int>(k), static_cast<int>(n) - 1});
        if (f != by_sample[w].end()) first[w] = f->second;
        if (l != by_sample[w].end()) last[w] = l->second;
      }
      sum.ends_moved += MoveEnd(e, first, false, layout, o, &s.samples, &sum.mean_abs_end_shift_mm);
      sum.ends_moved += MoveEnd(e, last, true, layout, o, &s.samples, &sum.mean_abs_end_shift_mm);
    }
    if (o.trim_ends) sum.trimmed += TrimEnds(too_wide, &s.samples);
    // The tool point keeps moving forward: a change of d moves it along the
    // stroke (the footprint's centre lies c_v behind it, and c_v grows with
    // d), and where it would stop or step back the robot dwells there and
    // the ink spreads into a blob; such samples are not written.
    if (o.min_advance_mm >= 0.0 && s.samples.size() > 2) {
      std::vector<PlannedSample> kept{s.samples.front()};
      for (std::size_t i = 1; i < s.samples.size(); ++i) {
        const PlannedSample& q = s.samples[i];
        const bool last = i + 1 == s.samples.size();
        if (!last && (q.tool - kept.back().tool).dot(Forward(q.heading_deg)) <= o.min_advance_mm) {
          // A corner pause stays where the brush now stops.
          kept.back().dwell_s = std::max(kept.back().dwell_s, q.dwell_s);
          ++sum.dropped;
          continue;
        }
        kept.push_back(q);
      }
      s.samples = std::move(kept);
    }
  }
  if (sum.samples > 0) {
    sum.mean_abs_pressure_step_mm /= sum.samples;
    sum.mean_abs_inclination_step_deg /= sum.samples;
    sum.mean_abs_shift_mm /= sum.samples;
  }
  if (sum.measured > 0) {
    sum.mean_width_error_mm = width_sum / sum.measured;
    sum.mean_abs_centre_error_mm = centre_sum / sum.measured;
  }
  if (sum.ends_moved > 0) sum.mean_abs_end_shift_mm /= sum.ends_moved;
  if (sum.samples > 0) {
    sum.mean_width_se_mm = width_se_sum / sum.samples;
    sum.mean_centre_se_mm = centre_se_sum / sum.samples;
  }
  // Poses and the program, made afresh.
  out.poses.clear();
  for (const StrokeTrajectory& s : out.strokes) {
    std::vector<std::array<double, 5>> poses;
    for (const PlannedSample& p : s.samples) {
      const Pose5 pose = SamplePose(p, layout);
      poses.push_back({pose.x_mm, pose.y_mm, pose.z_mm, pose.a_deg, pose.b_deg});
    }
    out.poses.push_back(std::move(poses));
  }
  const RobotProgram program =
      MakePlanProgram(out.strokes, layout, "refinement " + std::to_string(out.refinement) + " of " +
                                               out.parent_plan_file);
  out.gcode = ToGcode(program);
  out.program.clear();
  for (const ProgramLine& line : ToProgramLines(program)) {
    out.program.push_back({line.text, line.stroke, line.ends_stroke});
  }
  SimulationOptions simulation;
  const RasterFrame frame = FrameFor(out.strokes, simulation);
  const CoverageMetrics simulated =
      CompareMasks(RasteriseTarget(out.strokes, frame), RasteriseSweep(out.strokes, frame));
  out.figures.push_back({"simulated", "", simulated, out.method});
  out.refinement_summary = sum.BriefReport();
  if (summary_out != nullptr) *summary_out = sum;
  return out;
}

}  // namespace brushlab
