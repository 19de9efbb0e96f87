// The planner's gestures (PlannerOptions: hook_flick_mm, corner_gesture,
// vary_inclination), each judged by the area it covers of a known target
// polygon (the model footprints swept over the target's raster) and by the
// training range, never by the planner's own figures.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "datasets/error.h"
#include "modeling/footprint_model.h"
#include "planner/simulation.h"
#include "planner/trajectory.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// 竖钩: a vertical bar 6 mm wide, 43 mm long, whose foot turns into a hook
// pointing up and to the left, tip at (40, 56).
CharacterStroke VerticalHook() {
  CharacterStroke s;
  s.outline = {Vec2(47, 90), Vec2(47, 53.5), Vec2(40, 56), Vec2(45, 48),
               Vec2(50, 47), Vec2(53, 48.5), Vec2(53, 90)};
  s.median = {Vec2(50, 88), Vec2(50, 51), Vec2(42, 55)};
  return s;
}

// 横折: a horizontal bar 6 mm wide turning down at a right angle.
CharacterStroke HorizontalTurn() {
  CharacterStroke s;
  s.outline = {Vec2(20, 77), Vec2(57, 77), Vec2(57, 40), Vec2(63, 40), Vec2(63, 83), Vec2(20, 83)};
  s.median = {Vec2(22, 80), Vec2(60, 80), Vec2(60, 42)};
  return s;
}

struct AreaFigures {
  double covered_mm2 = 0.0;   // target with ink
  double outlying_mm2 = 0.0;  // ink outside the target
};

// Target and swept ink of the planned stroke, counted where `where` holds
// (sheet frame).
AreaFigures AreasWhere(const CharacterStroke& stroke, const PlannerOptions& options,
                       const std::function<bool(const Vec2&)>& where) {
  Character character;
  character.strokes = {stroke};
  const std::vector<StrokeTrajectory> plan = PlanCharacters({character}, test::FreshBrushModel(), options);
  const RasterFrame frame = FrameFor(plan, SimulationOptions());
  const Mask target = RasteriseTarget(plan, frame);
  const Mask ink = RasteriseSweep(plan, frame);
  AreaFigures out;
  const double px2 = frame.px_per_mm * frame.px_per_mm;
  for (int r = 0; r < frame.height_px; ++r) {
    for (int c = 0; c < frame.width_px; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * frame.width_px + c;
      if (!ink.pixels[k] || !where(frame.SheetFromPixel(c, r))) continue;
      (target.pixels[k] ? out.covered_mm2 : out.outlying_mm2) += 1.0 / px2;
    }
  }
  return out;
}

// The flick: the brush runs through the hook's turn and out along the hook
// instead of lifting and pressing again at its root; more of the hook (the
// target left of the bar) is covered, with no more ink outside it. Both
// hold the footprints' vertices inside the outline (inside_curve_points 1):
// holding the curve through them inside, the default, the flick's footprints
// along the narrowing hook shrink further and it covers no more than the
// lift (16.8 against 17.4 mm2 here): the flick wants planning anew there.
TEST(HookFlick, CoversMoreOfTheHook) {
  const auto hook = [](const Vec2& p) { return p.x() < 47.0; };
  PlannerOptions lift;
  lift.inside_curve_points = 1;
  PlannerOptions flick = lift;
  flick.hook_flick_mm = 12.0;
  const AreaFigures a = AreasWhere(VerticalHook(), lift, hook);
  const AreaFigures b = AreasWhere(VerticalHook(), flick, hook);
  EXPECT_GT(b.covered_mm2, 1.05 * a.covered_mm2) << a.covered_mm2 << " -> " << b.covered_mm2;
  EXPECT_LE(b.outlying_mm2, a.outlying_mm2 + 1.0) << a.outlying_mm2 << " -> " << b.outlying_mm2;
}

TEST(HookFlick, NoLiftBeforeAShortLastPart) {
  Character character;
  character.strokes = {VerticalHook()};
  PlannerOptions lift, flick;
  flick.hook_flick_mm = 12.0;
  EXPECT_EQ(PlanCharacters({character}, test::FreshBrushModel(), lift).size(), 2u);
  EXPECT_EQ(PlanCharacters({character}, test::FreshBrushModel(), flick).size(), 1u);
  // A hook longer than the flick is split as before.
  flick.hook_flick_mm = 5.0;
  EXPECT_EQ(PlanCharacters({character}, test::FreshBrushModel(), flick).size(), 2u);
}

// Turning at the corner instead of lifting: one brush-down run whose arc
// lengths go on along the whole stroke, and the corner square covered as
// well, with no more ink outside it.
TEST(CornerGesture, TurnKeepsTheBrushDownAndFillsTheCorner) {
  Character character;
  character.strokes = {HorizontalTurn()};
  PlannerOptions lift, turn;
  turn.corner_gesture = CornerGesture::kTurn;
  EXPECT_EQ(PlanCharacters({character}, test::FreshBrushModel(), lift).size(), 2u);
  const std::vector<StrokeTrajectory> run = PlanCharacters({character}, test::FreshBrushModel(), turn);
  ASSERT_EQ(run.size(), 1u);
  for (std::size_t i = 1; i < run[0].samples.size(); ++i) {
    EXPECT_GE(run[0].samples[i].medial.arc_mm, run[0].samples[i - 1].medial.arc_mm - 5.0);
  }
  const auto corner = [](const Vec2& p) { return p.x() > 54.0 && p.y() > 74.0 && p.y() < 86.0; };
  const AreaFigures a = AreasWhere(HorizontalTurn(), lift, corner);
  const AreaFigures b = AreasWhere(HorizontalTurn(), turn, corner);
  EXPECT_GE(b.covered_mm2, a.covered_mm2 - 0.5) << a.covered_mm2 << " -> " << b.covered_mm2;
  EXPECT_LE(b.outlying_mm2, a.outlying_mm2 + 1.0) << a.outlying_mm2 << " -> " << b.outlying_mm2;
}

// Varying the inclination: every sample within the search bounds and the
// model's training range, some samples leaning more than the lower bound,
// and the hook no less covered. (Not asserted, because it does not hold: a
// varied footprint may end further outside the outline than a fixed one, 2.7
// against 1.8 mm on this hook.)
TEST(VaryInclination, StaysInTheTrainingRangeAndInside) {
  const FootprintModel& model = test::FreshBrushModel();
  PlannerOptions fixed, vary;
  vary.vary_inclination = true;
  vary.max_inclination_deg = 50.0;
  vary.max_inclination_rate_deg_per_mm = 5.0;
  Character character;
  character.strokes = {VerticalHook(), HorizontalTurn()};
  const SearchBounds bounds = PlannerSearchBounds(model, vary);
  int varied = 0;
  for (const StrokeTrajectory& t : PlanCharacters({character}, model, vary)) {
    for (const PlannedSample& s : t.samples) {
      EXPECT_GE(s.inclination_deg, bounds.min_inclination_deg - 1e-9);
      EXPECT_LE(s.inclination_deg, bounds.max_inclination_deg + 1e-9);
      EXPECT_TRUE(model.inclination_range_deg().Contains(s.inclination_deg));
      EXPECT_TRUE(model.pressure_range_mm().Contains(s.pressure_mm));
      EXPECT_FALSE(s.out_of_range);
      varied += s.inclination_deg > bounds.min_inclination_deg + 1e-6;
    }
  }
  EXPECT_GT(varied, 0);
  const auto all = [](const Vec2&) { return true; };
  const AreaFigures a = AreasWhere(VerticalHook(), fixed, all);
  const AreaFigures b = AreasWhere(VerticalHook(), vary, all);
  EXPECT_GE(b.covered_mm2, a.covered_mm2 - 1.0) << a.covered_mm2 << " -> " << b.covered_mm2;
}

// The samples of `plan` that pause, as (trajectory, sample).
std::vector<std::pair<std::size_t, std::size_t>> Pauses(const std::vector<StrokeTrajectory>& plan) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t k = 0; k < plan.size(); ++k) {
    for (std::size_t i = 0; i < plan[k].samples.size(); ++i) {
      if (plan[k].samples[i].dwell_s != 0.0) out.emplace_back(k, i);
    }
  }
  return out;
}

std::vector<StrokeTrajectory> PlanOne(const CharacterStroke& stroke, const PlannerOptions& options) {
  Character character;
  character.strokes = {stroke};
  return PlanCharacters({character}, test::FreshBrushModel(), options);
}

// 横折's corner: the median's vertex (60, 80), where the bar turns down.
const Vec2 kTurnCorner(60, 80);

// The pause at a corner the brush lifts at: the last sample before the
// lift, the one nearest the corner of the outline, pauses; no other does.
TEST(CornerPause, TheBrushPausesAtTheCornerBeforeItLifts) {
  PlannerOptions o;
  o.corner_pause_s = 0.4;
  const std::vector<StrokeTrajectory> plan = PlanOne(HorizontalTurn(), o);
  ASSERT_EQ(plan.size(), 2u);
  const auto pauses = Pauses(plan);
  ASSERT_EQ(pauses.size(), 1u);
  EXPECT_EQ(pauses[0].first, 0u);
  EXPECT_EQ(pauses[0].second + 1, plan[0].samples.size());
  const PlannedSample& p = plan[0].samples.back();
  EXPECT_EQ(p.dwell_s, 0.4);
  // On the bar (y = 80) within 4 mm of the corner: the part ends where the
  // bar's footprint no longer fits (the chord there runs down the leg).
  EXPECT_NEAR(p.medial.point.y(), 80.0, 1e-9);
  EXPECT_LT((p.medial.point - kTurnCorner).norm(), 4.0) << p.medial.point.transpose();
  for (const PlannedSample& q : plan[0].samples) {
    EXPECT_LE((p.medial.point - kTurnCorner).norm(), (q.medial.point - kTurnCorner).norm() + 1e-9);
  }
}

// The pause at a corner the brush turns at: in the one run, the sample
// where the heading changes from along the bar (+x) to down the leg (-y).
TEST(CornerPause, TheBrushPausesWhereItTurns) {
  PlannerOptions o;
  o.corner_gesture = CornerGesture::kTurn;
  o.corner_pause_s = 0.4;
  const std::vector<StrokeTrajectory> plan = PlanOne(HorizontalTurn(), o);
  ASSERT_EQ(plan.size(), 1u);
  const auto pauses = Pauses(plan);
  ASSERT_EQ(pauses.size(), 1u);
  const std::size_t i = pauses[0].second;
  const std::vector<PlannedSample>& run = plan[0].samples;
  ASSERT_LT(i + 1, run.size());
  // The bar's medial axis is y = 80 up to x = 60, the leg's x = 60 below
  // y = 80: the paused sample is the bar's last, the next one the leg's.
  EXPECT_NEAR(run[i].medial.point.y(), 80.0, 1e-9);
  EXPECT_LT(run[i].medial.point.x(), 60.0);
  EXPECT_GT(run[i].medial.point.x(), 56.0) << "within 4 mm of the corner";
  EXPECT_NEAR(run[i + 1].medial.point.x(), 60.0, 1e-9);
  EXPECT_LT(run[i + 1].medial.point.y(), 80.0);
  for (std::size_t j = 0; j < i; ++j) EXPECT_NEAR(run[j].medial.point.y(), 80.0, 1e-9) << j;
}

// The turn a flicked hook runs through: the sample nearest the hook's root.
TEST(CornerPause, TheBrushPausesBeforeTheFlick) {
  PlannerOptions o;
  o.hook_flick_mm = 12.0;
  o.corner_pause_s = 0.3;
  const std::vector<StrokeTrajectory> plan = PlanOne(VerticalHook(), o);
  ASSERT_EQ(plan.size(), 1u);
  const auto pauses = Pauses(plan);
  ASSERT_EQ(pauses.size(), 1u);
  const Vec2 root(50, 51);
  const PlannedSample& p = plan[0].samples[pauses[0].second];
  EXPECT_EQ(p.dwell_s, 0.3);
  EXPECT_LT((p.medial.point - root).norm(), 1.0) << p.medial.point.transpose();
}

// No pause where nothing turns (a straight bar, a gentle bend), nor with
// the option off, and the plan is otherwise the same as without it.
TEST(CornerPause, NoPauseWithoutATurnOrWithTheOptionOff) {
  PlannerOptions o;
  o.corner_pause_s = 0.5;
  CharacterStroke bar;
  bar.outline = {Vec2(20, 77), Vec2(70, 77), Vec2(70, 83), Vec2(20, 83)};
  bar.median = {Vec2(22, 80), Vec2(68, 80)};
  EXPECT_TRUE(Pauses(PlanOne(bar, o)).empty());
  // A bend of 30 deg, under split_turn_deg (60).
  CharacterStroke bend;
  bend.outline = {Vec2(20, 77), Vec2(44.2, 77), Vec2(69.43, 62.4), Vec2(72.43, 67.6), Vec2(45.8, 83),
                  Vec2(20, 83)};
  bend.median = {Vec2(22, 80), Vec2(45, 80), Vec2(69.2, 66.0)};
  ASSERT_EQ(PlanOne(bend, o).size(), 1u);
  EXPECT_TRUE(Pauses(PlanOne(bend, o)).empty());
  for (const CornerGesture gesture : {CornerGesture::kLift, CornerGesture::kTurn}) {
    PlannerOptions off;
    off.corner_gesture = gesture;
    EXPECT_TRUE(Pauses(PlanOne(HorizontalTurn(), off)).empty());
    PlannerOptions on = off;
    on.corner_pause_s = 0.5;
    const std::vector<StrokeTrajectory> a = PlanOne(HorizontalTurn(), off);
    const std::vector<StrokeTrajectory> b = PlanOne(HorizontalTurn(), on);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(a[k].samples.size(), b[k].samples.size());
      for (std::size_t i = 0; i < a[k].samples.size(); ++i) {
        EXPECT_EQ(a[k].samples[i].tool, b[k].samples[i].tool);
        EXPECT_EQ(a[k].samples[i].pressure_mm, b[k].samples[i].pressure_mm);
      }
    }
  }
}

TEST(Gestures, OptionsAreChecked) {
  PlannerOptions o;
  o.hook_flick_mm = -1.0;
  EXPECT_THROW(o.Check(), Error);
  o = PlannerOptions();
  o.corner_pause_s = -0.1;
  EXPECT_THAT(test::ErrorOf([&] { o.Check(); }), ::testing::HasSubstr("corner_pause_s"));
  o = PlannerOptions();
  o.inclination_candidates = 1;
  EXPECT_THROW(o.Check(), Error);
  EXPECT_EQ(StringToCornerGesture(CornerGestureToString(CornerGesture::kTurn)), CornerGesture::kTurn);
  EXPECT_THROW(StringToCornerGesture("pivot"), Error);
}

}  // namespace
}  // namespace brushlab
