// The automatic footprints against the renderer's true footprints: a small
// sheet, a default and a hard photo of the default grid, and sheets drawn
// wrong on purpose (a stroke twice, ink touching a footprint, no ink).

#include "calibration/footprint_extraction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "acquisition/virtual/virtual_brush.h"
#include "calibration/extraction_benchmark.h"
#include "calibration/sheet_homography.h"
#include "calibration/truth_comparison.h"
#include "imaging/photo_io.h"
#include "tests/small_sheet_photo.h"

namespace brushlab {
namespace {

using test::SharedSmallSheetPhoto;
using test::SmallSheetPhoto;
using test::SmallSheetPhotoOptions;

TEST(FootprintExtraction, DwellPositionAndFootprintsAgainstTruth) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "sheet-0.jpg");
  const auto extracted = ExtractFootprints(gray, h, r.plan.strokes, 7.0, 5.0);
  ASSERT_EQ(extracted.size(), r.plan.strokes.size());
  TruthComparison comparison(1.0);
  for (std::size_t i = 0; i < extracted.size(); ++i) {
    const FootprintExtraction& e = extracted[i];
    // The synthetic ink has no placement error: the measured dwell position
    // is the planned one.
    if (!(e.flags & kFlagReferenceNotFound)) {
      EXPECT_LT(std::abs(e.offset_along_mm), 0.1) << "stroke " << i;
    }
    EXPECT_LT(std::abs(e.offset_across_mm), 0.1) << "stroke " << i;
    // The fresh brush is symmetric: its body's centre line is the path.
    if (e.found) {
      EXPECT_LT(std::abs(e.body_centre_offset_mm), 0.1) << "stroke " << i;
    }
    if (!e.found) {
      EXPECT_TRUE(e.flags & kFlagMissing);
      EXPECT_TRUE(std::isnan(e.vertices[0].u));
    }
    comparison.Add(static_cast<int>(i), e.vertices, e.flags,
                   TrueVertices(r.profile, r.plan.strokes[i].pressure_mm, r.plan.strokes[i].inclination_deg));
  }
  const TruthComparisonSummary s = comparison.Summary();
  EXPECT_GE(s.found, 4);
  // Never a silent bad footprint.
  EXPECT_EQ(s.silent_bad, 0) << "unflagged footprints with a vertex over 1 mm off";
  EXPECT_LT(s.median_mm, 0.5) << "median vertex error, mm";
}

// Figures of one sheet of the default grid on a default photo (24 MP,
// side view, blur, uneven light, noise, JPEG) and on a hard one (stronger
// perspective, lighting gradient, footprint barely darker than the body),
// against the renderer's true footprints. The bounds are looser than the
// figures `brushlab calibrate benchmark` prints, so that they hold for
// other seeds.
TruthComparisonSummary MeasureSheet(double tilt_deg, double light_gradient, double dwell_contrast,
                                    std::uint64_t seed) {
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  BrushProfile profile = LoadBrushProfile("fresh");
  if (dwell_contrast > 0) profile.ink.dwell_contrast = dwell_contrast;
  PhotoOptions photo;
  photo.tilt_deg = tilt_deg;
  photo.light_gradient = light_gradient;
  photo.seed = seed;
  const SheetMeasurement m = MeasureSheetPhoto(plan, 0, SynthesizePlanInk(plan, 0), profile, photo);
  TruthComparison comparison(0.5);
  for (const FootprintTruthError& e : m.errors) comparison.Add(e);
  return comparison.Summary();
}

TEST(FootprintExtraction, DefaultPhotoAgainstTruth) {
  const TruthComparisonSummary f = MeasureSheet(30.0, 0.0, -1.0, 7);
  EXPECT_EQ(f.strokes, 57);
  EXPECT_GE(f.found, 55);
  EXPECT_GE(f.unflagged, 0.95 * f.strokes);
  EXPECT_EQ(f.silent_bad, 0) << "unflagged footprints with a vertex over 0.5 mm off";
  EXPECT_LT(f.median_mm, 0.045) << "median vertex error, mm";
  EXPECT_LT(f.p95_mm, 0.15) << "95th percentile vertex error, mm";
}

TEST(FootprintExtraction, HardPhotoHasNoSilentBadFootprint) {
  const TruthComparisonSummary f = MeasureSheet(50.0, 0.4, 0.12, 7);
  EXPECT_EQ(f.silent_bad, 0) << "unflagged footprints with a vertex over 0.5 mm off";
  EXPECT_GE(f.found, 15);
  EXPECT_LT(f.median_mm, 0.15) << "median vertex error of the footprints found, mm";
}

// A trace moved along its stroke's direction by `mm` (ahead: > 0).
void MoveAlong(InkTrace& trace, const PlannedStroke& stroke, double mm) {
  const double kRadians = std::numbers::pi / 180.0;
  for (ContactSample& c : trace.samples) {
    c.x_mm += mm * std::cos(stroke.direction_deg * kRadians);
    c.y_mm += mm * std::sin(stroke.direction_deg * kRadians);
  }
}

// Sheet 0 of the shared plan drawn with `traces`, photographed (small
// photo, JPEG) and its footprints extracted.
std::vector<FootprintExtraction> ExtractDrawn(const SmallSheetPhoto& r, const std::vector<InkTrace>& traces) {
  const RenderedPhoto photo = RenderSheetPhoto(r.plan.sheets[0], traces, r.profile, SmallSheetPhotoOptions());
  const Image8 gray = DecodePhotoGray(EncodePhoto(photo.image, PhotoFormat::kJpeg, 92), "drawn.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "drawn.jpg");
  return ExtractFootprints(gray, h, r.plan.strokes, 7.0, 5.0);
}

TEST(FootprintExtraction, AStrokeDrawnTwiceIsFlagged) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  std::vector<InkTrace> traces = SynthesizePlanInk(r.plan, 0);
  // The first stroke drawn again, 6 mm short of where it should stop: its
  // second footprint lies on the first's body.
  const PlannedStroke& twice = r.plan.strokes[0];
  InkTrace again = traces[0];
  ASSERT_EQ(again.stroke, twice.stroke);
  MoveAlong(again, twice, -6.0);
  traces.push_back(again);
  const auto extracted = ExtractDrawn(r, traces);
  ASSERT_EQ(extracted.size(), r.plan.strokes.size());
  EXPECT_TRUE(extracted[0].flags & kFlagMultipleFootprints)
      << FootprintFlagsToString(extracted[0].flags) << ": " << extracted[0].why;
  EXPECT_NE(extracted[0].why.find("footprint"), std::string::npos) << extracted[0].why;
  for (std::size_t i = 1; i < extracted.size(); ++i) {
    EXPECT_FALSE(extracted[i].flags & kFlagMultipleFootprints) << "stroke " << i << ": " << extracted[i].why;
  }
}

TEST(FootprintExtraction, InkTouchingTheFrontIsCutOffAndFlagged) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  std::vector<InkTrace> traces = SynthesizePlanInk(r.plan, 0);
  // The sheet's last stroke (its largest footprint) and, starting just
  // ahead of its front, a thin stroke (1 mm pressure) along the same line,
  // as a long footprint reaches the next row's stroke.
  const std::size_t k = static_cast<std::size_t>(traces.back().stroke);
  const PlannedStroke& first = r.plan.strokes[k];
  ASSERT_EQ(first.sheet, 0);
  const FootprintVertices truth = TrueVertices(r.profile, first.pressure_mm, first.inclination_deg);
  // Its body (the first of its traces; its reference line follows).
  InkTrace next = *std::find_if(traces.begin(), traces.end(),
                                [&](const InkTrace& t) { return t.stroke == static_cast<int>(k); });
  next.stroke = -1;
  MoveAlong(next, first, first.length_mm + truth[4].v + 0.3);
  for (ContactSample& c : next.samples) c.pressure_mm = std::min(c.pressure_mm, 1.0);
  traces.push_back(next);
  const auto extracted = ExtractDrawn(r, traces);
  ASSERT_EQ(extracted.size(), r.plan.strokes.size());
  const FootprintExtraction& e = extracted[k];
  EXPECT_TRUE(e.flags & kFlagTouchesOtherInk) << FootprintFlagsToString(e.flags) << ": " << e.why;
  ASSERT_TRUE(e.found) << e.why;
  for (int i = 0; i < 8; ++i) {
    EXPECT_LT(std::hypot(e.vertices[i].u - truth[i].u, e.vertices[i].v - truth[i].v), 0.3) << "vertex " << i + 1;
  }
}

TEST(FootprintExtraction, BlankSheetIsAllMissing) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  const RenderedPhoto blank = RenderSheetPhoto(r.plan.sheets[0], {}, r.profile, SmallSheetPhotoOptions());
  const Image8 gray = DecodePhotoGray(EncodePhoto(blank.image, PhotoFormat::kPng), "blank.png");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "blank.png");
  for (const FootprintExtraction& e : ExtractFootprints(gray, h, r.plan.strokes, 7.0, 5.0)) {
    EXPECT_FALSE(e.found);
    EXPECT_TRUE(e.flags & kFlagMissing);
    EXPECT_TRUE(std::isnan(e.vertices[4].v));
  }
}

TEST(FootprintExtraction, AStrokeWhoseExtractionFailsIsMissingWithTheReason) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "sheet-0.jpg");
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer aborts on the allocation that fails here instead of failing it";
#endif
  std::vector<PlannedStroke> strokes = r.plan.strokes;
  // A plan no session holds (a stroke 100 km long): its patch (2 TB) cannot
  // be allocated, and OpenCV throws in the worker thread that extracts it.
  strokes[1].length_mm = 1e8;
  std::vector<FootprintExtraction> extracted;
  ASSERT_NO_THROW(extracted = ExtractFootprints(gray, h, strokes, 7.0, 5.0));
  ASSERT_EQ(extracted.size(), strokes.size());
  EXPECT_EQ(extracted[1].stroke, strokes[1].stroke);
  EXPECT_FALSE(extracted[1].found);
  EXPECT_TRUE(extracted[1].flags & kFlagMissing);
  EXPECT_TRUE(std::isnan(extracted[1].vertices[0].u));
  EXPECT_NE(extracted[1].why.find("extraction failed"), std::string::npos) << extracted[1].why;
  // The other strokes are extracted as ever.
  EXPECT_TRUE(extracted[0].found);
  EXPECT_TRUE(extracted[2].found);
}

// The strokes shared out over threads: the same footprints as on one, and
// each thread's CPU time accounted for (the timing's parts add up to the
// threads' sum).
TEST(FootprintExtraction, ThreadsShareTheStrokesAndChangeNoFootprint) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "sheet-0.jpg");
  std::vector<std::vector<FootprintExtraction>> runs;
  for (int threads : {1, 2}) {
    ExtractionOptions options;
    options.threads = threads;
    ExtractionTiming timing;
    runs.push_back(ExtractFootprints(gray, h, r.plan.strokes, 7.0, 5.0, options, &timing));
    EXPECT_EQ(timing.threads, threads);
    ASSERT_EQ(timing.worker_cpu_s.size(), static_cast<std::size_t>(threads));
    double sum = 0.0;
    for (double s : timing.worker_cpu_s) {
      EXPECT_GE(s, 0.0);
      sum += s;
    }
    EXPECT_NEAR(sum, timing.patches_cpu_s + timing.stages_cpu_s + timing.refinement_cpu_s, 1e-6);
    EXPECT_NE(timing.BriefReport().find("per thread"), std::string::npos) << timing.BriefReport();
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  int found = 0;
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    const FootprintExtraction &a = runs[0][i], &b = runs[1][i];
    EXPECT_EQ(a.found, b.found) << "stroke " << i;
    EXPECT_EQ(a.flags, b.flags) << "stroke " << i;
    EXPECT_EQ(a.why, b.why) << "stroke " << i;
    found += a.found;
    if (!a.found || !b.found) continue;
    for (std::size_t k = 0; k < a.vertices.size(); ++k) {
      EXPECT_EQ(a.vertices[k].u, b.vertices[k].u) << "stroke " << i << " vertex " << k + 1;
      EXPECT_EQ(a.vertices[k].v, b.vertices[k].v) << "stroke " << i << " vertex " << k + 1;
    }
  }
  EXPECT_GT(found, 0);
}

}  // namespace
}  // namespace brushlab
