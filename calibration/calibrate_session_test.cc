// A session calibrated from a photo with a known answer: valid against the
// schema, flag reasons stored and reported, corrections applied and logged,
// bad corrections refused by line.

#include "calibration/calibrate_session.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "acquisition/virtual/sheet_renderer.h"
#include "calibration/corrections.h"
#include "calibration/footprint_extraction.h"
#include "datasets/error.h"
#include "datasets/h5.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "imaging/photo_io.h"
#include "tests/small_sheet_photo.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using test::SharedSmallSheetPhoto;
using test::SmallSheetPhoto;
using test::SmallSheetPhotoOptions;

TEST(CalibrateSession, CalibratedSessionValidatesAndCorrectionsRoundTrip) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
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
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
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
  const RenderedPhoto blank = RenderSheetPhoto(r.plan.sheets[0], {}, r.profile, SmallSheetPhotoOptions());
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

// The session's writer opened beside the first photo's measurement: the
// same footprints as with the writer opened first, and the same errors, the
// writer's (a file changed outside brushlab) before a photo's, with the
// session left as it was.
TEST(CalibrateSession, TheWriterOpenedBesideTheFirstPhotoChangesNeitherResultsNorErrors) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  test::TempDir dir;
  const std::string photo = dir.File("sheet-0.jpg");
  {
    std::ofstream out(photo, std::ios::binary);
    out.write(reinterpret_cast<const char*>(r.jpeg.data()), static_cast<std::streamsize>(r.jpeg.size()));
  }
  const std::string first = dir.File("first.h5"), beside = dir.File("beside.h5");
  CreateSessionFile(first, {}, r.plan);
  CreateSessionFile(beside, {}, r.plan);
  {
    SessionWriter writer(first);
    CalibrateSheetPhotos(writer, {{0, photo}}, CalibrateOptions());
  }
  const std::vector<SheetCalibrationSummary> sheets =
      CalibrateSessionPhotos(beside, SessionWriterOptions(), {{0, photo}}, CalibrateOptions());
  ASSERT_EQ(sheets.size(), 1u);
  EXPECT_TRUE(sheets[0].written);
  const auto footprints = [](const std::string& path) {
    const h5::File file = OpenSessionFile(path);
    return ReadAutoFootprints(file);
  };
  const auto a = footprints(first), b = footprints(beside);
  ASSERT_TRUE(a && b);
  EXPECT_GT(sheets[0].found, 0);
  for (std::size_t i = 0; i < a->vertices_mm.size(); ++i) {
    const double x = a->vertices_mm[i], y = b->vertices_mm[i];
    EXPECT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << i << ": " << x << " vs " << y;
  }
  EXPECT_EQ(a->flags, b->flags);
  EXPECT_EQ(a->flag_reasons, b->flag_reasons);

  // A session changed outside brushlab: the writer's error, as when it is
  // opened first, whether the photo is good or not a photo at all.
  {
    h5::File file = h5::File::Open(beside, h5::File::Access::kReadWrite);
    const std::vector<double> quality = file.OpenDataset("/footprints/auto/quality").Read<double>();
    file.Remove("/footprints/auto/quality");
    file.OpenGroup("/footprints/auto").Write<double>("quality", {quality.size()}, std::vector<double>(quality.size(), 0.5), "1");
  }
  const std::string not_a_photo = dir.File("sheet-1.jpg");
  { std::ofstream(not_a_photo) << "not a photo"; }
  const std::string before = test::ReadFileText(beside);
  std::string opened_first;
  try {
    SessionWriter writer(beside);
  } catch (const Error& e) {
    opened_first = e.what();
  }
  ASSERT_NE(opened_first.find("content_sha256"), std::string::npos) << opened_first;
  for (const std::string& path : {photo, not_a_photo}) {
    EXPECT_EQ(ErrorOf([&] { CalibrateSessionPhotos(beside, SessionWriterOptions(), {{0, path}}, CalibrateOptions()); }),
              opened_first)
        << path;
  }
  EXPECT_EQ(test::ReadFileText(beside), before);
  // A good session and a bad photo: the photo's error, with the sheets'
  // state, as through a writer opened first.
  std::string through_writer;
  {
    SessionWriter writer(first);
    through_writer = ErrorOf([&] { CalibrateSheetPhotos(writer, {{0, not_a_photo}}, CalibrateOptions()); });
  }
  EXPECT_NE(through_writer.find("no sheet was calibrated"), std::string::npos) << through_writer;
  EXPECT_EQ(ErrorOf([&] { CalibrateSessionPhotos(first, SessionWriterOptions(), {{0, not_a_photo}}, CalibrateOptions()); }),
            through_writer);
}

}  // namespace
}  // namespace brushlab
