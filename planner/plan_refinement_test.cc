// The refinement of a plan from the assessment of its photo, judged by the
// virtual robot's true ink.

#include "planner/plan_refinement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "datasets/error.h"

#include "planner/assessment.h"
#include "planner/assessment_evaluation.h"
#include "tests/planned_glyph.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

// An assessment of every sample of the plan, each's areas set by
// fill(sample, its index i in its stroke, the stroke's sample count n): what
// a photo would "show".
template <typename Fill>
Assessment AssessEverySample(const PlanFileData& plan, const Fill& fill) {
  Assessment a;
  a.plan_id = plan.plan_id;
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const std::size_t n = plan.strokes[k].samples.size();
    for (std::size_t i = 0; i < n; ++i) {
      SampleAssessment s;
      s.stroke = static_cast<int>(k);
      s.sample = static_cast<int>(i);
      fill(s, i, n);
      a.samples.push_back(s);
    }
  }
  return a;
}

// The worn brush written with the fresh brush's plan; one refinement from
// the assessment of its photo brings the true ink closer to the target.
TEST(Refinement, FromTheAssessedPhotoTheWornBrushsTrueInkGetsCloser) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  VirtualWritingOptions worn;
  worn.brush = "worn";
  const RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  const Mask target = RasteriseTarget(plan.strokes, frame);
  const PhotoOptions photo = test::SmallPhotoConditions().front().photo;
  const VirtualSheet first = WriteAndPhotograph(plan, path, frame, worn, photo);
  const Assessment a = AssessPlanPhoto(plan, PlanSheet(plan, path), first.photo_bytes, "photo.jpg");
  PlanRefinementSummary summary;
  const PlanFileData refined = RefinePlan(plan, path, a, test::FreshBrushModel(), PlanRefinementOptions(), &summary);
  EXPECT_EQ(refined.parent_plan_id, plan.plan_id);
  EXPECT_EQ(refined.refinement, 1);
  EXPECT_GT(summary.changed, 0);
  const std::string refined_path = dir.File("guo-1.h5");
  WritePlanFile(refined_path, refined);
  const PlanFileData read = ReadPlanFile(refined_path);
  EXPECT_EQ(read.parent_plan_id, plan.plan_id);
  // Every sample within the model's training range.
  for (const StrokeTrajectory& s : read.strokes) {
    for (const PlannedSample& p : s.samples) {
      EXPECT_GE(p.pressure_mm, test::FreshBrushModel().pressure_range_mm().min - 1e-9);
      EXPECT_LE(p.pressure_mm, test::FreshBrushModel().pressure_range_mm().max + 1e-9);
      EXPECT_GE(p.inclination_deg, test::FreshBrushModel().inclination_range_deg().min - 1e-9);
    }
  }
  worn.seed = 2;
  const VirtualSheet second = WriteAndPhotograph(read, refined_path, frame, worn, photo);
  const double before = CompareMasks(target, first.true_ink).iou();
  const double after = CompareMasks(target, second.true_ink).iou();
  EXPECT_GT(after, before + 0.03) << "true IoU " << before << " -> " << after << "; "
                                  << summary.BriefReport();
}

// A pressure that falls fast along a stroke moves the tool point back (the
// footprint's centre lies c_v behind it, and c_v shrinks with d): the robot
// would dwell there and the ink spread into a blob. The refined plan writes
// only samples whose tool point moves forward, measured on its poses.
TEST(Refinement, TheToolPointKeepsMovingForward) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  // The photo "shows" ink missing over the first half of every stroke and
  // overflowing over the second: d steps up, then down at the middle.
  const Assessment a = AssessEverySample(plan, [](SampleAssessment& s, std::size_t i, std::size_t n) {
    (2 * i < n ? s.missed_left_mm2 : s.outlying_left_mm2) = 2.0;
    (2 * i < n ? s.missed_right_mm2 : s.outlying_right_mm2) = 2.0;
  });
  PlanRefinementOptions o;
  o.gain = 1.0;
  o.smoothing_mm = 0.0;
  o.max_pressure_step_mm = 10.0;
  const auto backward_steps = [](const PlanFileData& p) {
    int back = 0;
    for (const auto& poses : p.poses) {
      for (std::size_t i = 2; i < poses.size(); ++i) {
        const Vec2 before(poses[i - 1][0] - poses[i - 2][0], poses[i - 1][1] - poses[i - 2][1]);
        const Vec2 now(poses[i][0] - poses[i - 1][0], poses[i][1] - poses[i - 1][1]);
        back += now.dot(before) < 0.0;
      }
    }
    return back;
  };
  PlanRefinementOptions every = o;
  every.min_advance_mm = -1.0;
  PlanRefinementSummary kept, dropped;
  const PlanFileData all = RefinePlan(plan, path, a, test::FreshBrushModel(), every, &kept);
  const PlanFileData forward = RefinePlan(plan, path, a, test::FreshBrushModel(), o, &dropped);
  EXPECT_EQ(backward_steps(plan), 0);
  ASSERT_GT(backward_steps(all), 0) << "the test's pressure drop does not move the tool back";
  EXPECT_EQ(kept.dropped, 0);
  EXPECT_GT(dropped.dropped, 0);
  EXPECT_EQ(backward_steps(forward), 0) << dropped.BriefReport();

  // A corner pause on a sample that is not written stays in the stroke:
  // the brush pauses at the kept sample before it instead.
  PlanFileData paused = plan;
  std::size_t stroke = 0, sample = 0;
  for (std::size_t k = 0; k < plan.strokes.size() && sample == 0; ++k) {
    if (forward.strokes[k].samples.size() == all.strokes[k].samples.size()) continue;
    for (std::size_t i = 1; i < all.strokes[k].samples.size(); ++i) {
      const Vec2& tool = all.strokes[k].samples[i].tool;
      bool written = false;
      for (const PlannedSample& q : forward.strokes[k].samples) written = written || q.tool == tool;
      if (!written) {
        stroke = k;
        sample = i;
        break;
      }
    }
  }
  ASSERT_GT(sample, 0u) << "no sample was dropped";
  paused.strokes[stroke].samples[sample].dwell_s = 0.7;
  const PlanFileData refined = RefinePlan(paused, path, a, test::FreshBrushModel(), o, nullptr);
  int pauses = 0;
  for (const PlannedSample& q : refined.strokes[stroke].samples) pauses += q.dwell_s == 0.7;
  EXPECT_EQ(pauses, 1) << "stroke " << stroke << " sample " << sample;
}

// The photo "shows" every footprint 4 mm too wide: the samples at the
// strokes' ends, already at the smallest trained pressure, cannot shrink.
// With trim_ends they are not written (only they, and only at the ends),
// and the simulated ink (the swept footprint polygons) lies less outside
// the target.
TEST(Refinement, EndsTooWideAtTheSmallestPressureAreTrimmed) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  const Assessment a = AssessEverySample(plan, [](SampleAssessment& s, std::size_t, std::size_t) {
    s.outlying_left_mm2 = s.outlying_right_mm2 = 1.0;
  });
  PlanRefinementOptions o;
  o.min_advance_mm = -1.0;
  PlanRefinementOptions trim = o;
  trim.trim_ends = true;
  PlanRefinementSummary kept_summary, trimmed_summary;
  const FootprintModel& model = test::FreshBrushModel();
  const PlanFileData kept = RefinePlan(plan, path, a, model, o, &kept_summary);
  const PlanFileData trimmed = RefinePlan(plan, path, a, model, trim, &trimmed_summary);
  EXPECT_EQ(kept_summary.trimmed, 0);
  ASSERT_GT(trimmed_summary.trimmed, 0) << trimmed_summary.BriefReport();
  int dropped = 0;
  for (std::size_t k = 0; k < kept.strokes.size(); ++k) {
    const std::vector<PlannedSample>& all = kept.strokes[k].samples;
    const std::vector<PlannedSample>& some = trimmed.strokes[k].samples;
    ASSERT_GE(some.size(), 2u);
    std::size_t first = 0;
    while (first < all.size() && all[first].tool != some.front().tool) ++first;
    ASSERT_LE(first + some.size(), all.size()) << "stroke " << k << ": not a run of the samples";
    for (std::size_t i = 0; i < some.size(); ++i) EXPECT_EQ(some[i].tool, all[first + i].tool);
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (i >= first && i < first + some.size()) continue;
      ++dropped;
      EXPECT_EQ(all[i].pressure_mm, model.pressure_range_mm().min) << "stroke " << k << " sample " << i;
    }
  }
  EXPECT_EQ(dropped, trimmed_summary.trimmed);
  const RasterFrame frame = FrameFor(plan.strokes, SimulationOptions());
  const Mask target = RasteriseTarget(plan.strokes, frame);
  const CoverageMetrics with = CompareMasks(target, RasteriseSweep(kept.strokes, frame));
  const CoverageMetrics without = CompareMasks(target, RasteriseSweep(trimmed.strokes, frame));
  EXPECT_LT(without.outlying_mm2, with.outlying_mm2);
}

// Several writings of the plan, each photo "showing" every stroke shifted
// sideways by a shift of its own (centre_mm(writing, stroke), right of
// travel), every edge displaced by it over the stretch the sample stands
// for.
template <typename Shift>
std::vector<Assessment> ShiftedWritings(const PlanFileData& plan, int writings, const Shift& centre_mm) {
  std::vector<Assessment> out;
  for (int w = 0; w < writings; ++w) {
    out.push_back(AssessEverySample(plan, [&](SampleAssessment& s, std::size_t i, std::size_t n) {
      const std::vector<PlannedSample>& samples = plan.strokes[static_cast<std::size_t>(s.stroke)].samples;
      const double before = i > 0 ? samples[i].medial.arc_mm - samples[i - 1].medial.arc_mm : 0.0;
      const double after = i + 1 < n ? samples[i + 1].medial.arc_mm - samples[i].medial.arc_mm : 0.0;
      const double area = centre_mm(w, s.stroke) * std::max(0.25, 0.5 * (before + after));
      (area > 0 ? s.outlying_right_mm2 : s.missed_right_mm2) = std::abs(area);
      (area > 0 ? s.missed_left_mm2 : s.outlying_left_mm2) = std::abs(area);
    }));
  }
  return out;
}

// The mean sideways move of the refined plan's footprint centres, right of
// travel, mm, over the samples kept.
double MeanShiftRight(const PlanFileData& before, const PlanFileData& after) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < before.strokes.size(); ++k) {
    for (const PlannedSample& q : after.strokes[k].samples) {
      for (const PlannedSample& p : before.strokes[k].samples) {
        if (p.medial.arc_mm != q.medial.arc_mm) continue;
        const double h = p.heading_deg * std::numbers::pi / 180.0;
        sum += (q.centre - p.centre).dot(Vec2(std::sin(h), -std::cos(h)));
        ++count;
      }
    }
  }
  return count > 0 ? sum / count : 0.0;
}

// Three writings that agree (every stroke 0.4 mm right of its target each
// time) are corrected as one writing is; three that scatter around the
// target (+-0.4 mm, a different stroke each time, as the robot's placement
// error drawn anew at each writing) move nothing, though each of them
// alone would move the strokes it shows shifted; with the threshold at one
// standard error, a systematic shift under scatter is corrected in part.
TEST(Refinement, SeveralWritingsCorrectWhatRepeatsNotWhatScatters) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  const FootprintModel& model = test::FreshBrushModel();
  PlanRefinementOptions o;
  o.min_advance_mm = -1.0;
  o.scatter_z = 1.0;
  const std::vector<Assessment> agree = ShiftedWritings(plan, 3, [](int, int) { return 0.4; });
  PlanRefinementSummary one_summary, three_summary;
  const PlanFileData one = RefinePlan(plan, path, agree.front(), model, o, &one_summary);
  const PlanFileData three = RefinePlan(plan, path, agree, model, o, &three_summary);
  EXPECT_EQ(three_summary.writings, 3);
  EXPECT_NEAR(MeanShiftRight(plan, one), -o.gain * 0.4, 0.05) << one_summary.BriefReport();
  EXPECT_NEAR(MeanShiftRight(plan, three), MeanShiftRight(plan, one), 0.01) << three_summary.BriefReport();

  const auto scatter = [](int w, int k) {
    return (k + w) % 3 == 0 ? 0.4 : (k + w) % 3 == 1 ? -0.4 : 0.0;
  };
  ASSERT_GE(plan.strokes.size(), 3u);
  const std::vector<Assessment> scattered = ShiftedWritings(plan, 3, scatter);
  PlanRefinementSummary summary;
  const PlanFileData refined = RefinePlan(plan, path, scattered, model, o, &summary);
  EXPECT_EQ(summary.changed, 0) << summary.BriefReport();
  EXPECT_GT(summary.within_scatter, 0);
  const PlanFileData first = RefinePlan(plan, path, scattered.front(), model, o, nullptr);
  double moved = 0.0;
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    for (std::size_t i = 0; i < plan.strokes[k].samples.size(); ++i) {
      moved = std::max(moved, (first.strokes[k].samples[i].centre - plan.strokes[k].samples[i].centre).norm());
      EXPECT_EQ(refined.strokes[k].samples[i].centre, plan.strokes[k].samples[i].centre);
    }
  }
  EXPECT_GT(moved, 0.1) << "one writing alone should have moved its shifted strokes";

  // A systematic 0.4 mm under a scatter of +-0.4 mm: the mean is 0.4, its
  // standard error 0.4 / sqrt(3), so the correction is less than one
  // writing's, in the same direction.
  const std::vector<Assessment> both =
      ShiftedWritings(plan, 3, [&](int w, int k) { return 0.4 + scatter(w, k); });
  const double corrected = MeanShiftRight(plan, RefinePlan(plan, path, both, model, o, nullptr));
  EXPECT_LT(corrected, -0.05);
  EXPECT_GT(corrected, -o.gain * 0.4);
}

// A brush that writes every footprint wider than the model says, by a line
// in the model's width (0.6 mm at 4 mm wide, 0.2 mm more per mm wider: as a
// worn, splayed brush): the refinement fits that line over the sheet and
// steps d so that this brush writes the planned width, where the gain alone
// on the model's derivative would leave half the error.
TEST(Refinement, TheWidthTheSheetRepeatsIsCorrectedWhole) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  const FootprintModel& model = test::FreshBrushModel();
  const double offset = 0.6, slope = 0.2, at_width = 4.0;
  FootprintEvaluator e(model);
  const auto true_width = [&](double d, double t) {
    e.Evaluate(d, t);
    return e.width_mm() + offset + slope * (e.width_mm() - at_width);
  };
  const Assessment a = AssessEverySample(plan, [&](SampleAssessment& s, std::size_t i, std::size_t n) {
    const std::vector<PlannedSample>& samples = plan.strokes[static_cast<std::size_t>(s.stroke)].samples;
    const PlannedSample& p = samples[i];
    const double before = i > 0 ? p.medial.arc_mm - samples[i - 1].medial.arc_mm : 0.0;
    const double after = i + 1 < n ? samples[i + 1].medial.arc_mm - p.medial.arc_mm : 0.0;
    const double stretch = std::max(0.25, 0.5 * (before + after));
    e.Evaluate(p.pressure_mm, p.inclination_deg);
    const double error = true_width(p.pressure_mm, p.inclination_deg) - e.width_mm();
    s.outlying_left_mm2 = s.outlying_right_mm2 = 0.5 * error * stretch;
  });
  PlanRefinementOptions o;
  o.min_advance_mm = -1.0;
  o.smoothing_mm = 0.0;
  o.max_pressure_step_mm = 5.0;
  PlanRefinementOptions gain_only = o;
  gain_only.fit_width_response = false;
  PlanRefinementSummary summary, gain_summary;
  const PlanFileData fitted = RefinePlan(plan, path, a, model, o, &summary);
  const PlanFileData gained = RefinePlan(plan, path, a, model, gain_only, &gain_summary);
  ASSERT_TRUE(summary.response.fitted) << summary.BriefReport();
  EXPECT_FALSE(gain_summary.response.fitted);
  EXPECT_NEAR(summary.response.slope, slope, 0.01) << summary.BriefReport();
  EXPECT_NEAR(summary.response.Predict(at_width), offset, 0.01) << summary.BriefReport();
  EXPECT_NEAR(summary.derivative_scale, 1.0 + slope, 0.01);
  // What the brush writes after the step, against the width planned,
  // where d was free to move (not at the training range's edge).
  const auto remaining = [&](const PlanFileData& refined) {
    double sum = 0.0;
    int count = 0;
    for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
      for (std::size_t i = 0; i < plan.strokes[k].samples.size(); ++i) {
        const PlannedSample& p = plan.strokes[k].samples[i];
        const PlannedSample& q = refined.strokes[k].samples[i];
        if (q.pressure_mm <= model.pressure_range_mm().min + 1e-6) continue;
        e.Evaluate(p.pressure_mm, p.inclination_deg);
        const double planned = e.width_mm();
        sum += std::abs(true_width(q.pressure_mm, q.inclination_deg) - planned);
        ++count;
      }
    }
    EXPECT_GT(count, 20);
    return sum / std::max(count, 1);
  };
  const double with_fit = remaining(fitted), with_gain = remaining(gained);
  EXPECT_LT(with_fit, 0.05) << summary.BriefReport();
  EXPECT_GT(with_gain, 0.2) << gain_summary.BriefReport();
}

// Every stroke's ink "falls short" of its target's end by 2 mm (the photo
// shows target missed ahead of the last sample, over the footprint's
// width) and "runs past" its start by 2 mm: the last sample moves forward
// by gain x 2 mm and the first forward too (the stroke starts later), at
// most half the way to its neighbour; the samples between stay.
TEST(Refinement, StrokeEndsMoveAlongByWhatLiesBeyondThem) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  const double short_mm = 2.0, past_mm = 2.0;
  FootprintEvaluator e(test::FreshBrushModel());
  const Assessment a = AssessEverySample(plan, [&](SampleAssessment& s, std::size_t i, std::size_t n) {
    const PlannedSample& p = plan.strokes[static_cast<std::size_t>(s.stroke)].samples[i];
    e.Evaluate(p.pressure_mm, p.inclination_deg);
    if (i + 1 == n) s.missed_beyond_mm2 = short_mm * e.width_mm();
    if (i == 0) s.outlying_beyond_mm2 = past_mm * e.width_mm();
  });
  PlanRefinementOptions o;
  o.min_advance_mm = -1.0;
  PlanRefinementSummary summary;
  const PlanFileData refined = RefinePlan(plan, path, a, test::FreshBrushModel(), o, &summary);
  PlanRefinementOptions off = o;
  off.correct_ends = false;
  const PlanFileData still = RefinePlan(plan, path, a, test::FreshBrushModel(), off, nullptr);
  EXPECT_EQ(summary.ends_moved, static_cast<int>(2 * plan.strokes.size())) << summary.BriefReport();
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const std::vector<PlannedSample>& before = plan.strokes[k].samples;
    const std::vector<PlannedSample>& after = refined.strokes[k].samples;
    ASSERT_EQ(after.size(), before.size());
    const auto along = [](const PlannedSample& p, const PlannedSample& q) {
      const double h = p.heading_deg * std::numbers::pi / 180.0;
      return (q.centre - p.centre).dot(Vec2(std::cos(h), std::sin(h)));
    };
    EXPECT_NEAR(along(before.back(), after.back()), o.gain * short_mm, 1e-6) << "stroke " << k;
    const double room = along(before.front(), before[1]);
    EXPECT_NEAR(along(before.front(), after.front()), std::min(o.gain * past_mm, 0.5 * room), 1e-6)
        << "stroke " << k;
    for (std::size_t i = 1; i + 1 < before.size(); ++i) {
      EXPECT_EQ(after[i].centre, before[i].centre) << "stroke " << k << " sample " << i;
    }
    EXPECT_EQ(still.strokes[k].samples.back().centre, before.back().centre);
    EXPECT_EQ(still.strokes[k].samples.front().centre, before.front().centre);
  }
}

TEST(Refinement, AssessmentsOfAnotherPlanAreRefused) {
  test::TempDir dir;
  const std::string path = dir.File("guo.h5");
  const PlanFileData plan = test::PlanGlyphFile(path);
  std::vector<Assessment> writings = ShiftedWritings(plan, 2, [](int, int) { return 0.2; });
  writings.back().plan_id = "another";
  EXPECT_THROW(RefinePlan(plan, path, writings, test::FreshBrushModel(), PlanRefinementOptions(), nullptr),
               Error);
  EXPECT_THROW(RefinePlan(plan, path, std::vector<Assessment>{}, test::FreshBrushModel(),
                          PlanRefinementOptions(), nullptr),
               Error);
}

}  // namespace
}  // namespace brushlab
