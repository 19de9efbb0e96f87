#pragma once

// Trajectory search along a stroke's medial axis (paper section IV).
//
// At each medial sample the footprint of the model (modeling/
// footprint_model.h, footprint frame: +v = travel, +u = right of travel,
// vertex 1 the trailing tip, 3 and 7 the widest pair) is turned to the
// direction of travel and placed with its centre (midpoint of vertices 3
// and 7) on the medial axis. Then:
//
//  1. Width matching (paper IV.A, eq. (4)): choose (d, θ) minimising
//     (u7 - u3 - SW)^2 with d >= 0 and 5° <= θ <= 20°, by projected
//     Gauss-Newton on the model's analytic derivatives (minimum-norm steps,
//     d in mm and θ in units of `inclination_scale_deg`), warm-started from
//     the previous sample; the search at the first sample starts from the
//     touch-down (0 mm, 5°).
//  2. Improvement (paper IV.B, eq. (5)-(6)): a footprint with a vertex
//     outside the stroke outline is shrunk by steepest descent on
//     λ1·D + λ2·|ΔI| + λ3·|ΔB| (D = distance of the worst vertex outside the
//     outline, mm; ΔI, ΔB = change of inclination (deg) and pressure (mm)
//     from the width-matched values), repeated until the footprint is inside
//     or the cost stops falling.
//
// The direction of travel is the direction the tool point moves in: that
// is where a robot (and the virtual robot) turns the footprint. The centre
// lies c_v behind the tool point's projection, so the tool point runs ahead
// on the centre path and the footprint trails it (PlanStroke, pure
// pursuit); where the path curves the centre cuts the curve slightly.
//
// Beyond the paper (the planner's default, PlannerMethod::kInside): the
// centre path runs through the chords' midpoints (the stroke's true middle
// where the medial axis is off-centre); θ stays at its lower bound (for a
// given width the shortest footprint, so the least ink beyond turns and
// stroke ends); the width target is SW plus a small margin; every footprint
// that sticks out is shrunk by bisection on d until its vertices are
// inside (to `inside_tolerance_mm`); d changes only so fast along the
// stroke, so that the tool point keeps moving forward and the robot does
// not vibrate; and a stroke is split where it turns sharply (the brush
// lifts and presses again).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "modeling/footprint_model.h"
#include "planner/character.h"
#include "planner/medial_axis.h"

namespace brushlab {

enum class PlannerMethod {
  kWidth,   // "width": width matching only (paper IV.A)
  kPaper,   // "paper": width matching, then the paper's shrink (IV.B)
  kInside,  // "inside": this planner's default, see above
};
std::string PlannerMethodToString(PlannerMethod method);
PlannerMethod StringToPlannerMethod(const std::string& text);

// What the planner does with a pressure or inclination outside the range the
// model was trained on (where the polynomial extrapolates: below the
// smallest pressure measured it predicts a footprint the true brush does not
// make, e.g. 0.9 mm wide at d = 0 where the brush barely touches).
enum class RangePolicy {
  kBound,   // "bound": d and θ are searched within the training range only
  kReport,  // "report": d may go down to 0 (extrapolated); such samples are flagged and counted
};
std::string RangePolicyToString(RangePolicy policy);
RangePolicy StringToRangePolicy(const std::string& text);

// What the brush does at a sharp turn of the medial axis (kInside, see
// PlannerOptions::split_turn_deg).
enum class CornerGesture {
  kLift,  // "lift": the stroke is written in two parts; the brush lifts and presses again
  kTurn,  // "turn": each side is planned as a part, but the brush stays down and turns at the corner
};
std::string CornerGestureToString(CornerGesture gesture);
CornerGesture StringToCornerGesture(const std::string& text);

struct PlannerOptions {
  PlannerMethod method = PlannerMethod::kInside;
  MedialAxisOptions medial;
  // What to do at the edge of the model's training range (see RangePolicy).
  RangePolicy range_policy = RangePolicy::kBound;
  // Bounds of the search (paper: θ in [5°, 20°], d >= 0), intersected with
  // the model's training range under RangePolicy::kBound. The largest
  // pressure is the model's training maximum when <= 0, mm.
  double min_inclination_deg = 5.0;
  double max_inclination_deg = 20.0;
  double max_pressure_mm = 0.0;
  // Where the search at a stroke's first sample starts (the touch-down),
  // mm and deg.
  double start_pressure_mm = 0.0;
  double start_inclination_deg = 5.0;
  // Gauss-Newton: a change of θ by this much costs as much as 1 mm of d in
  // the minimum-norm step, deg, > 0.
  double inclination_scale_deg = 5.0;
  // Gauss-Newton iterations per sample, and the width error that ends them, mm.
  int max_width_iterations = 30;
  double width_tolerance_mm = 1e-3;
  // Paper eq. (6) weights (per mm of D, per deg of ΔI, per mm of ΔB).
  double lambda_distance = 1.0;
  double lambda_inclination = 0.8;
  double lambda_pressure = 0.5;
  int max_shrink_iterations = 50;
  // kInside: a vertex this far outside counts as inside, mm, >= 0. Most
  // outlying ink lies along the bodies, where it grows with this (first 50
  // evaluation characters, simulated: body outlying 1.1 % of the target
  // at 0.05 mm, 4.1 % at 0.2 mm, the body's missed area 0.8 % both).
  double inside_tolerance_mm = 0.05;
  // kInside: within `end_tolerance_length_mm` of a part's ends (its tips,
  // and each side of a sharp turn where the stroke is split) a vertex this
  // far outside counts as inside instead, mm; < 0 = inside_tolerance_mm
  // there too. A stroke's tip is narrower than the smallest trained
  // footprint: a little ink beyond it buys the cap's area (first 50
  // characters, simulated: missed at starts and ends 3.6 -> 2.7 % of the
  // target for 1.0 % more outlying at 0.5 mm).
  double end_inside_tolerance_mm = 0.5;
  double end_tolerance_length_mm = 3.0;
  // kInside: the footprint held inside the outline is the curve through
  // its 8 vertices (footprint_curve.h) at this many points per side
  // segment, the outline a brush paints; 1 = the vertices alone, in [1, 64].
  // Written IoU (virtual robot, fresh brush, model from its photos) 0.902
  // -> 0.904 on the first 50 evaluation characters from the vertices to 2
  // points; at 4 points, as many as the simulation sweeps, the simulated IoU
  // 0.919 -> 0.924 there (where chosen), 0.925 -> 0.930 on the last 50 and
  // 0.915 -> 0.918 on the glyphs, written 0.904 / 0.911 / 0.907 -> 0.904 /
  // 0.911 / 0.905.
  int inside_curve_points = 4;
  // kInside: centre on the chord's midpoint instead of the medial axis.
  bool centre_on_chord = true;
  // kInside: the footprint is matched to SW + this much, so that small
  // heading and centring errors leave no unpainted rim along the edges, mm.
  double width_margin_mm = 0.1;
  // kInside: where the medial axis turns by more than this within
  // `split_window_mm` on either side, the stroke is written in two parts (the
  // brush lifts and presses again, as a calligrapher does at a sharp turn);
  // deg, 0 = never.
  double split_turn_deg = 60.0;
  double split_window_mm = 3.0;
  // kInside: at a sharp turn (above), whether the brush lifts and presses
  // again or stays down and turns at the corner.
  CornerGesture corner_gesture = CornerGesture::kLift;
  // kInside: whether a stroke with a width at each medial point (from an
  // image: plan --image, glyphs) is split at its sharp turns too, its widths
  // cut with its medial axis; false = written through its turns with the
  // brush down (as the image input did before).
  bool split_image_strokes = true;
  // kInside: the flick of a hook. Where a sharp turn is followed by less
  // than this much of the medial axis (the hook at the end of 竖钩), the
  // brush does not lift at the turn: it runs on through it and leaves along
  // the hook's direction while lifting (d follows the narrowing hook, and
  // the tip is left where the smallest footprint no longer fits), mm;
  // 0 = no flick (the turn is treated as any other).
  double hook_flick_mm = 0.0;
  // kInside: a footprint that sticks out at the lower inclination bound is
  // not only pressed less: (d, θ) is chosen among `inclination_candidates`
  // inclinations evenly spread over the search bounds, each with the largest
  // d inside, as the pair whose footprint has the largest area (best fills
  // the local outline without leaving it); false = θ at its lower bound.
  bool vary_inclination = false;
  int inclination_candidates = 10;
  // kInside: the pause at a sharp turn (the turns that split a stroke,
  // above, and the turn before a flicked hook): the brush stops at the
  // sample that ends the part before the turn (the one nearest the turn
  // for a hook) and stays pressed this long before it turns or lifts, as a
  // calligrapher pauses at a corner, s, >= 0 (0 = no pause). Written as a
  // G4 dwell at that sample (PlannedSample::dwell_s).
  double corner_pause_s = 0.0;
  // kInside: the medial axis is extended at both ends along its end
  // directions by up to this much, stopping this far short of the outline
  // (`extend_clearance_mm`), so that the (shrunk) footprints reach into the
  // stroke's start and end caps, mm; 0 = never.
  double extend_ends_mm = 4.0;
  double extend_clearance_mm = 0.5;
  // kInside: samples at a stroke's ends whose footprint sticks out although
  // at the smallest pressure allowed are not written: the brush touches down
  // and lifts off where its footprint fits (with RangePolicy::kBound that
  // footprint is the model's smallest trained one, about 2 mm wide).
  bool trim_ends = true;
  // Largest change of d per mm of travel, mm/mm, and of θ, deg/mm (0 =
  // unlimited). Applied by lowering d, never raising it. The tool point
  // keeps moving forward while the centre offset c_v changes slower than
  // the travel (|dc_v/dd| is about 0.4 for the virtual brushes).
  double max_pressure_rate = 2.0;
  double max_inclination_rate_deg_per_mm = 0.0;

  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

// The model at one (d, θ) with derivatives, reusing storage.
class FootprintEvaluator {
 public:
  explicit FootprintEvaluator(const FootprintModel& model);
  // Vertices 1..8 in the footprint frame (u, v), mm, and their derivatives.
  void Evaluate(double pressure_mm, double inclination_deg);
  // Whether the last Evaluate() left the model's training range.
  bool out_of_range() const { return prediction_.out_of_range.front(); }
  Vec2 vertex(int k) const;  // k = 0..7
  Vec2 by_pressure(int k) const;
  Vec2 by_inclination(int k) const;
  // u7 - u3 and its derivatives.
  double width_mm() const { return vertex(6).x() - vertex(2).x(); }
  Vec2 centre() const { return 0.5 * (vertex(2) + vertex(6)); }
  const FootprintModel& model() const { return model_; }

 private:
  const FootprintModel& model_;
  std::vector<double> d_, t_;
  ModelPrediction prediction_;
};

// One footprint on the sheet.
struct PlannedSample {
  // The medial sample it was planned at.
  MedialSample medial;
  // Footprint centre (midpoint of vertices 3 and 7) and the tool point's
  // vertical projection, sheet frame, mm.
  Vec2 centre = Vec2::Zero();
  Vec2 tool = Vec2::Zero();
  // Direction of travel of the tool point (the footprint's +v), deg, 0 = +x,
  // counter-clockwise.
  double heading_deg = 0.0;
  // After width matching, and finally (after the improvement), mm and deg.
  double matched_pressure_mm = 0.0;
  double matched_inclination_deg = 0.0;
  double pressure_mm = 0.0;
  double inclination_deg = 0.0;
  // The footprint's width u7 - u3 at the final (d, θ), mm.
  double width_mm = 0.0;
  // The worst vertex's distance outside the stroke outline, mm (0 = inside).
  double outside_mm = 0.0;
  // (d, θ) lies outside the model's training range (the footprint is an
  // extrapolation); only under RangePolicy::kReport.
  bool out_of_range = false;
  // How long the brush stays at this sample, pressed, before it moves on
  // (PlannerOptions::corner_pause_s), s; 0 = it moves on at once.
  double dwell_s = 0.0;
  // Vertices 1..8, sheet frame, mm.
  std::array<Vec2, 8> footprint;
};

struct StrokeTrajectory {
  // Index of the character in the passage and of the stroke in it (0-based).
  int character = 0;
  int stroke = 0;
  // The part of the stroke (a stroke split at a sharp turn has several).
  int part = 0;
  // The stroke's target region: its outline less its holes.
  Polyline2 outline;
  std::vector<Polyline2> holes;
  Polyline2 median;
  std::vector<PlannedSample> samples;
  // Gauss-Newton iterations, samples shrunk, samples still outside, samples
  // outside the model's training range.
  int width_iterations = 0;
  int shrunk = 0;
  int outside = 0;
  int out_of_range = 0;
};

// The samples of `strokes` outside the model's training range, and all samples.
struct RangeCount {
  std::int64_t out_of_range = 0;
  std::int64_t samples = 0;
};
RangeCount CountOutOfRange(const std::vector<StrokeTrajectory>& strokes);

// The (d, θ) box the planner searches: the options' bounds, intersected with
// the model's training range under RangePolicy::kBound. Throws
// brushlab::Error when they do not meet.
struct SearchBounds {
  double min_pressure_mm = 0.0;
  double max_pressure_mm = 0.0;
  double min_inclination_deg = 0.0;
  double max_inclination_deg = 0.0;
};
SearchBounds PlannerSearchBounds(const FootprintModel& model, const PlannerOptions& options);

// Plans one stroke (sheet frame, mm). Throws brushlab::Error for options
// that fail Check() or a model of order 0 in d (no width to match).
StrokeTrajectory PlanStroke(const CharacterStroke& stroke, const FootprintModel& model,
                            const PlannerOptions& options);

// The medial axis cut at its sharp turns (see PlannerOptions::split_turn_deg):
// each part ends where the next begins. One part when nothing turns sharply.
std::vector<Polyline2> SplitAtSharpTurns(const Polyline2& median, double turn_deg,
                                         double window_mm);

// The same as indices of the medial axis' points: part p runs from point
// cuts[p] to point cuts[p + 1] (first 0, last median.size() - 1).
std::vector<std::size_t> SharpTurnCuts(const Polyline2& median, double turn_deg,
                                       double window_mm);

// Plans every stroke of the (placed) characters, in order; kInside splits
// strokes at sharp turns.
std::vector<StrokeTrajectory> PlanCharacters(const std::vector<Character>& characters,
                                             const FootprintModel& model,
                                             const PlannerOptions& options);

// Signed distance of p from the closed polygon's boundary: > 0 outside,
// < 0 inside, mm.
double SignedDistanceToPolygon(const Vec2& p, const Polyline2& polygon);
bool InsidePolygon(const Vec2& p, const Polyline2& polygon);
// The same for a region with holes: inside the outline and in no hole.
double SignedDistanceToRegion(const Vec2& p, const Polyline2& outline,
                              const std::vector<Polyline2>& holes);
bool InsideRegion(const Vec2& p, const Polyline2& outline, const std::vector<Polyline2>& holes);

// The footprint frame of a sample on the sheet: +v = heading, +u = its right.
Vec2 SheetFromFootprint(const Vec2& origin, const Vec2& forward, const Vec2& p_in_footprint);

}  // namespace brushlab
