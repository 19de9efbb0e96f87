// Calibration against the renderer's ground truth: homography, extraction,
// bad photos, corrections, schema validity of a calibrated session.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "acquisition/virtual/virtual_brush.h"
#include "calibration/calibrate_session.h"
#include "calibration/corrections.h"
#include "calibration/extraction_benchmark.h"
#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "calibration/truth_comparison.h"
#include "datasets/error.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "imaging/photo_io.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

Plan SmallPlan() {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {4, 8, 12};
  // Without registration marks: the footprint frame of a sheet not
  // registered (calibration/sheet_registration_test.cc has the marks).
  LayoutOptions layout;
  layout.registration_marks = 0;
  return MakeGridPlan(grid, layout);
}

PhotoOptions SmallPhoto() {
  PhotoOptions o;
  o.width_px = 4500;
  o.height_px = 3000;
  return o;
}

// One rendered photo of sheet 0 of SmallPlan, shared by the tests.
struct Rendered {
  Plan plan = SmallPlan();
  BrushProfile profile = LoadBrushProfile("fresh");
  RenderedPhoto photo;
  std::vector<std::uint8_t> jpeg;
  Rendered() {
    photo = RenderSheetPhoto(plan.sheets[0], SynthesizePlanInk(plan, 0), profile, SmallPhoto());
    jpeg = EncodePhoto(photo.image, PhotoFormat::kJpeg, 92);
  }
};

const Rendered& Shared() {
  static const Rendered* r = new Rendered();
  return *r;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SheetHomography, MatchesTheRenderersTrueHomography) {
  const Rendered& r = Shared();
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "sheet-0.jpg");
  EXPECT_EQ(h.markers_found.size(), r.plan.sheets[0].markers.size());
  EXPECT_EQ(h.num_inliers, 4 * static_cast<int>(r.plan.sheets[0].markers.size()));
  EXPECT_LT(h.rms_px, 0.6);
  // Over the stroke area, the estimated and the true mapping agree to a
  // fraction of a pixel.
  double worst = 0;
  for (double x = 20; x <= 400; x += 20) {
    for (double y = 20; y <= 280; y += 20) {
      double ex, ey, tx, ty;
      MapPoint(h.image_from_sheet, x, y, &ex, &ey);
      ApplyHomography(r.photo.photo_from_sheet, x, y, &tx, &ty);
      worst = std::max(worst, std::hypot(ex - tx, ey - ty));
    }
  }
  EXPECT_LT(worst, 0.5) << "px";
}

TEST(SheetHomography, BlankPhotoNamesTheMarkersFound) {
  const Rendered& r = Shared();
  Image8 blank;
  blank.width = 1200;
  blank.height = 800;
  blank.pixels.assign(1200 * 800, 200);
  const std::string message =
      ErrorOf([&] { EstimateSheetHomography(blank, r.plan.sheets[0], "blank.png"); });
  EXPECT_NE(message.find("blank.png: found markers none of 0, 1"), std::string::npos) << message;
}

TEST(SheetHomography, PhotoOfAnotherSheetIsRefused) {
  const Rendered& r = Shared();
  SheetPlan other = r.plan.sheets[0];
  for (Marker& m : other.markers) m.id += 20;
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const std::string message = ErrorOf([&] { EstimateSheetHomography(gray, other, "sheet-0.jpg"); });
  EXPECT_NE(message.find("found markers none of 20"), std::string::npos) << message;
  EXPECT_NE(message.find("this sheet does not have"), std::string::npos) << message;
}

TEST(DecodePhoto, TruncatedCorruptAndHugeImagesAreRefused) {
  const Rendered& r = Shared();
  std::vector<std::uint8_t> truncated(r.jpeg.begin(), r.jpeg.begin() + r.jpeg.size() / 2);
  EXPECT_NE(ErrorOf([&] { DecodePhotoGray(truncated, "t.jpg"); }).find("t.jpg: the JPEG is truncated"),
            std::string::npos);
  std::vector<std::uint8_t> garbage(1000, 7);
  EXPECT_NE(ErrorOf([&] { DecodePhotoGray(garbage, "g.jpg"); }).find("g.jpg: not a PNG, JPEG or TIFF"),
            std::string::npos);
  std::vector<std::uint8_t> corrupt = r.jpeg;
  std::fill(corrupt.begin() + 200, corrupt.begin() + 2000, 0xFF);
  EXPECT_FALSE(ErrorOf([&] { DecodePhotoGray(corrupt, "c.jpg"); }).empty());
  DecodeOptions small;
  small.max_pixels = 1'000'000;
  EXPECT_NE(ErrorOf([&] { DecodePhotoGray(r.jpeg, "big.jpg", small); }).find("over the limit"),
            std::string::npos);
}

// A PNG's header gives the size (decoded in place), a TIFF's is not read
// (decoded by OpenCV, then copied): the same pixels either way.
TEST(DecodePhoto, PngAndTiffGiveTheSamePixels) {
  cv::Mat image(37, 53, CV_8U);
  cv::randu(image, 0, 256);
  std::vector<std::uint8_t> png, tiff;
  ASSERT_TRUE(cv::imencode(".png", image, png));
  ASSERT_TRUE(cv::imencode(".tif", image, tiff));
  const std::vector<std::uint8_t> expected(image.data, image.data + image.total());
  const Image8 from_png = DecodePhotoGray(png, "a.png");
  EXPECT_EQ(from_png.height, 37u);
  EXPECT_EQ(from_png.width, 53u);
  EXPECT_EQ(from_png.pixels, expected);
  const Image8 from_tiff = DecodePhotoGray(tiff, "a.tif");
  EXPECT_EQ(from_tiff.height, 37u);
  EXPECT_EQ(from_tiff.width, 53u);
  EXPECT_EQ(from_tiff.pixels, expected);
}

TEST(FootprintExtraction, DwellPositionAndFootprintsAgainstTruth) {
  const Rendered& r = Shared();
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
  const double kRadians = 3.14159265358979323846 / 180.0;
  for (ContactSample& c : trace.samples) {
    c.x_mm += mm * std::cos(stroke.direction_deg * kRadians);
    c.y_mm += mm * std::sin(stroke.direction_deg * kRadians);
  }
}

// Sheet 0 of the shared plan drawn with `traces`, photographed (small
// photo, JPEG) and its footprints extracted.
std::vector<FootprintExtraction> ExtractDrawn(const Rendered& r, const std::vector<InkTrace>& traces) {
  const RenderedPhoto photo = RenderSheetPhoto(r.plan.sheets[0], traces, r.profile, SmallPhoto());
  const Image8 gray = DecodePhotoGray(EncodePhoto(photo.image, PhotoFormat::kJpeg, 92), "drawn.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "drawn.jpg");
  return ExtractFootprints(gray, h, r.plan.strokes, 7.0, 5.0);
}

TEST(FootprintExtraction, AStrokeDrawnTwiceIsFlagged) {
  const Rendered& r = Shared();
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
  const Rendered& r = Shared();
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
  const Rendered& r = Shared();
  const RenderedPhoto blank = RenderSheetPhoto(r.plan.sheets[0], {}, r.profile, SmallPhoto());
  const Image8 gray = DecodePhotoGray(EncodePhoto(blank.image, PhotoFormat::kPng), "blank.png");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "blank.png");
  for (const FootprintExtraction& e : ExtractFootprints(gray, h, r.plan.strokes, 7.0, 5.0)) {
    EXPECT_FALSE(e.found);
    EXPECT_TRUE(e.flags & kFlagMissing);
    EXPECT_TRUE(std::isnan(e.vertices[4].v));
  }
}

TEST(FootprintExtraction, AStrokeWhoseExtractionFailsIsMissingWithTheReason) {
  const Rendered& r = Shared();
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

TEST(CalibrateSession, CalibratedSessionValidatesAndCorrectionsRoundTrip) {
  const Rendered& r = Shared();
  test::TempDir dir;
  const std::string session = dir.File("s.h5");
  CreateSessionFile(session, {}, r.plan);
  const std::string photo = dir.File("sheet-0.jpg");
  {
    std::ofstream out(photo, std::ios::binary);
    out.write(reinterpret_cast<const char*>(r.jpeg.data()), static_cast<std::streamsize>(r.jpeg.size()));
  }
  SessionWriter writer(session);
  const SheetCalibrationSummary s = CalibrateSheetPhoto(writer, 0, photo);
  EXPECT_EQ(s.strokes, static_cast<int>(r.plan.strokes.size()));
  EXPECT_EQ(s.photo_index, 0);
  {
    const ValidationReport report = ValidateFile(session);
    EXPECT_TRUE(report.IsValid()) << report.BriefReport();
    for (const auto& issue : report.issues) ADD_FAILURE() << issue.ToString();
  }
  // Why each flag was raised: one entry per stroke, "" exactly where there
  // is no flag; the report gives each flagged stroke's reasons.
  {
    const h5::File file = OpenSessionFile(session);
    ASSERT_TRUE(file.IsDataset("/footprints/auto/flag_reasons"));
    EXPECT_EQ(file.OpenDataset("/footprints/auto/flag_reasons").shape(), h5::Shape{r.plan.strokes.size()});
    const auto automatic = ReadAutoFootprints(file);
    ASSERT_TRUE(automatic);
    ASSERT_EQ(automatic->flag_reasons.size(), r.plan.strokes.size());
    const std::string text = FormatCalibrationReport(session);
    int unflagged = 0;
    for (std::size_t i = 0; i < automatic->size(); ++i) {
      if (automatic->flags[i] == 0) {
        ++unflagged;
        EXPECT_EQ(automatic->flag_reasons[i], "") << "stroke " << i;
      } else {
        EXPECT_FALSE(automatic->flag_reasons[i].empty()) << "stroke " << i;
        const std::string line = "  stroke " + std::to_string(i) + ": " +
                                 FootprintFlagsToString(automatic->flags[i]) + ": " +
                                 automatic->flag_reasons[i] + "\n";
        EXPECT_NE(text.find(line), std::string::npos) << line << "\n" << text;
      }
    }
    EXPECT_GT(unflagged, 0);
  }
  // A stroke with an outline to correct.
  int stroke = -1;
  {
    const h5::File file = OpenSessionFile(session);
    const auto automatic = ReadAutoFootprints(file);
    ASSERT_TRUE(automatic);
    for (std::size_t i = 0; i < automatic->size(); ++i) {
      if (std::isfinite(automatic->vertices_mm[i * 16])) stroke = static_cast<int>(i);
    }
    const auto final_footprints = ReadFinalFootprints(file);
    ASSERT_TRUE(final_footprints);
  }
  ASSERT_GE(stroke, 0);
  std::vector<Point2> outline;
  FootprintVertices before;
  {
    const h5::File file = OpenSessionFile(session);
    outline = ReadOutlines(file, r.plan.strokes.size())[static_cast<std::size_t>(stroke)];
    const auto automatic = ReadAutoFootprints(file);
    for (int k = 0; k < 8; ++k) {
      before[k] = {automatic->vertices_mm[(stroke * 8 + k) * 2], automatic->vertices_mm[(stroke * 8 + k) * 2 + 1]};
    }
  }
  const Point2 tip{before[0].u + 0.1, before[0].v + 0.4};
  const std::string csv = dir.File("fix.csv");
  {
    std::ofstream out(csv);
    out << "stroke,vertex,u_mm,v_mm,note\n" << stroke << ",1," << tip.u << "," << tip.v << ",tip moved\n";
  }
  writer.Commit([&](h5::File& file) { ApplyCorrections(file, ReadCorrectionsCsv(csv), "tester"); });
  {
    const h5::File file = OpenSessionFile(session);
    const auto log = ReadCorrectionLog(file);
    ASSERT_EQ(log.size(), 1u);
    EXPECT_EQ(log[0].operator_name, "tester");
    EXPECT_DOUBLE_EQ(log[0].old_u_mm, before[0].u);
    EXPECT_EQ(log[0].note, "tip moved");
    const auto final_footprints = ReadFinalFootprints(file);
    EXPECT_EQ(final_footprints->source[static_cast<std::size_t>(stroke)], FootprintSource::kCorrected);
    const auto expected =
        ConstructVertices(outline, {log[0].new_u_mm, log[0].new_v_mm}, before[4]);
    ASSERT_TRUE(expected);
    for (int k = 0; k < 8; ++k) {
      EXPECT_NEAR(final_footprints->vertices_mm[(stroke * 8 + k) * 2], (*expected)[k].u, 1e-9);
      EXPECT_NEAR(final_footprints->vertices_mm[(stroke * 8 + k) * 2 + 1], (*expected)[k].v, 1e-9);
    }
    // The automatic result is untouched.
    const auto automatic = ReadAutoFootprints(file);
    EXPECT_DOUBLE_EQ(automatic->vertices_mm[stroke * 16], before[0].u);
    const ValidationReport report = ValidateFile(session);
    EXPECT_TRUE(report.IsValid()) << report.BriefReport();
    EXPECT_TRUE(report.issues.empty()) << report.BriefReport();
  }
  // Bad corrections: named by line, nothing written.
  const auto bad = [&](const std::string& body) {
    std::ofstream(csv) << "stroke,vertex,u_mm,v_mm,note\n" << body;
    return ErrorOf([&] {
      writer.Commit([&](h5::File& file) { ApplyCorrections(file, ReadCorrectionsCsv(csv), "t"); });
    });
  };
  EXPECT_NE(bad("999,1,0,0,x\n").find("line 2: unknown stroke 999"), std::string::npos);
  EXPECT_NE(bad(std::to_string(stroke) + ",1,abc,0,x\n").find("line 2: u_mm 'abc' is not a finite number"),
            std::string::npos);
  EXPECT_NE(bad(std::to_string(stroke) + ",9,0,0,x\n").find("line 2: vertex must be 1..8"), std::string::npos);
  EXPECT_NE(bad(std::to_string(stroke) + ",3,100,100,x\n").find("outside the stroke"), std::string::npos);
  {
    const h5::File file = OpenSessionFile(session);
    EXPECT_EQ(ReadCorrectionLog(file).size(), 1u);
  }
  EXPECT_FALSE(FormatCalibrationReport(session).empty());
}

TEST(CalibrateSession, FlagReasonsNameTheFlagsSubjectAndMayBeAbsent) {
  const Rendered& r = Shared();
  test::TempDir dir;
  const auto write = [&](const std::string& name, const std::vector<std::uint8_t>& bytes) {
    std::ofstream out(dir.File(name), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return dir.File(name);
  };
  const std::string photo = write("sheet-0.jpg", r.jpeg);
  // Every footprint found is far from the plan by this limit.
  const std::string session = dir.File("far.h5");
  CreateSessionFile(session, {}, r.plan);
  SessionWriter writer(session);
  CalibrateOptions options;
  options.extraction.max_plan_offset_mm = 1e-9;
  CalibrateSheetPhoto(writer, 0, photo, options);
  int far = 0;
  {
    const h5::File file = OpenSessionFile(session);
    const auto automatic = ReadAutoFootprints(file);
    ASSERT_TRUE(automatic);
    const std::string text = FormatCalibrationReport(session);
    for (std::size_t i = 0; i < automatic->size(); ++i) {
      if (!(automatic->flags[i] & kFlagFarFromPlan)) continue;
      ++far;
      const std::string& why = automatic->flag_reasons[i];
      EXPECT_NE(why.find("plan"), std::string::npos) << "stroke " << i << ": " << why;
      EXPECT_NE(text.find("  stroke " + std::to_string(i) + ": "), std::string::npos) << text;
      EXPECT_NE(text.find(why), std::string::npos) << text;
    }
  }
  EXPECT_GT(far, 0);

  // A photo of the sheet without ink: every footprint missing, each with a
  // reason even where the extraction gave none in words.
  const RenderedPhoto blank = RenderSheetPhoto(r.plan.sheets[0], {}, r.profile, SmallPhoto());
  const std::string blank_photo = write("blank-0.png", EncodePhoto(blank.image, PhotoFormat::kPng));
  const std::string empty = dir.File("blank.h5");
  CreateSessionFile(empty, {}, r.plan);
  {
    SessionWriter blank_writer(empty);
    CalibrateSheetPhoto(blank_writer, 0, blank_photo);
  }
  {
    const h5::File file = OpenSessionFile(empty);
    const auto automatic = ReadAutoFootprints(file);
    ASSERT_TRUE(automatic);
    for (std::size_t i = 0; i < automatic->size(); ++i) {
      EXPECT_TRUE(automatic->flags[i] & kFlagMissing);
      EXPECT_FALSE(automatic->flag_reasons[i].empty()) << "stroke " << i;
    }
  }

  // A session calibrated before the reasons were stored: read as all "",
  // valid, and reported with the flags alone.
  writer.Commit([&](h5::File& file) { file.Remove("/footprints/auto/flag_reasons"); });
  {
    const h5::File file = OpenSessionFile(session);
    ASSERT_FALSE(file.Exists("/footprints/auto/flag_reasons"));
    const auto automatic = ReadAutoFootprints(file);
    ASSERT_TRUE(automatic);
    EXPECT_EQ(automatic->flag_reasons, std::vector<std::string>(automatic->size()));
    const ValidationReport report = ValidateFile(session);
    EXPECT_TRUE(report.IsValid()) << report.BriefReport();
    EXPECT_TRUE(report.issues.empty()) << report.BriefReport();
    const std::string text = FormatCalibrationReport(session);
    for (std::size_t i = 0; i < automatic->size(); ++i) {
      if (automatic->flags[i] == 0) continue;
      const std::string line =
          "  stroke " + std::to_string(i) + ": " + FootprintFlagsToString(automatic->flags[i]) + "\n";
      EXPECT_NE(text.find(line), std::string::npos) << line << "\n" << text;
    }
  }
  // Calibrating it again stores them again.
  CalibrateSheetPhoto(writer, 0, photo, options);
  {
    const h5::File file = OpenSessionFile(session);
    const auto automatic = ReadAutoFootprints(file);
    for (std::size_t i = 0; i < automatic->size(); ++i) {
      EXPECT_EQ(automatic->flags[i] == 0, automatic->flag_reasons[i].empty()) << "stroke " << i;
    }
  }
}

}  // namespace
}  // namespace brushlab
