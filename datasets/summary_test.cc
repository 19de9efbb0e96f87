// `dataset info`'s summaries of files whose content is set by hand: the
// counts are those put in, the lines say them.

#include "datasets/summary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/h5.h"
#include "datasets/model_file.h"
#include "datasets/plan_records.h"
#include "datasets/session.h"
#include "tests/small_plan.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SummarizeSession, ANewSessionHasOnlyItsPlan) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  SessionMetadata metadata;
  metadata.operator_name = "ann";
  CreateSessionFile(path, metadata, test::SmallTwoSheetPlan());
  const SessionSummary s = SummarizeSession(path);
  EXPECT_EQ(s.strokes, 6u);
  EXPECT_EQ(s.sheets.size(), 2u);
  EXPECT_FALSE(s.acquired);
  EXPECT_FALSE(s.auto_extracted);
  EXPECT_FALSE(s.final_built);
  EXPECT_EQ(s.photos, 0u);
  const std::string text = FormatSessionSummary(s);
  EXPECT_THAT(text, HasSubstr(path + ": brushlab session (schema v1)"));
  EXPECT_THAT(text, HasSubstr("operator     ann"));
  EXPECT_THAT(text, HasSubstr("grid         2 (5..10 deg) inclinations x 3 (1..3 mm) pressures = 6"));
  EXPECT_THAT(text, HasSubstr("strokes      6 planned on 2 sheets (420 x 297 mm, 2 markers each, DICT_4X4_50)"));
  EXPECT_THAT(text, HasSubstr("acquisition       not run"));
  EXPECT_THAT(text, HasSubstr("auto footprints   not extracted"));
  EXPECT_THAT(text, HasSubstr("final footprints  not built"));
}

TEST(SummarizeSession, CountsThePhotosAndFootprintsPutIn) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  CreateSessionFile(path, {}, test::SmallTwoSheetPlan());
  {
    SessionWriter writer(path);
    writer.Commit([](h5::File& file) {
      RawPhoto photo;
      photo.sheet = 1;
      photo.file_name = "sheet-1.png";
      photo.mime_type = "image/png";
      photo.bytes = {1, 2, 3};
      photo.sha256 = std::string(64, '0');
      AddRawPhoto(file, photo);
      // The same photo again is stored once; another of the same sheet is
      // a second photo.
      AddRawPhoto(file, photo);
      photo.file_name = "sheet-1b.png";
      photo.bytes = {4, 5, 6};
      photo.sha256 = std::string(64, '1');
      AddRawPhoto(file, photo);
      AutoFootprints automatic;
      for (int s = 0; s < 6; ++s) {
        // Strokes 2 and 5 not found; 1, 2 and 5 flagged.
        const double value = s == 2 || s == 5 ? kNaN : 0.5 * s;
        automatic.vertices_mm.insert(automatic.vertices_mm.end(), 16, value);
        automatic.quality.push_back(std::isnan(value) ? kNaN : 1.0);
        automatic.flags.push_back(s == 1 || s == 2 || s == 5 ? 1u : 0u);
      }
      automatic.flag_names = {"missing"};
      WriteAutoFootprints(file, automatic);
      FinalFootprints final_footprints;
      final_footprints.vertices_mm = automatic.vertices_mm;
      final_footprints.source = {FootprintSource::kAuto,      FootprintSource::kCorrected,
                                 FootprintSource::kMissing,   FootprintSource::kAuto,
                                 FootprintSource::kRejected,  FootprintSource::kMissing};
      WriteFinalFootprints(file, final_footprints);
    });
  }
  const SessionSummary s = SummarizeSession(path);
  EXPECT_EQ(s.photos, 2u);
  EXPECT_EQ(s.sheets_photographed, 1u);
  EXPECT_EQ(s.sheets_rectified, 0u);
  EXPECT_EQ(s.auto_found, 4u);
  EXPECT_EQ(s.auto_flagged, 3u);
  EXPECT_EQ(s.final_auto, 2u);
  EXPECT_EQ(s.final_corrected, 1u);
  EXPECT_EQ(s.final_rejected, 1u);
  EXPECT_EQ(s.final_missing, 2u);
  const std::string text = FormatSessionSummary(s);
  EXPECT_THAT(text, HasSubstr("photos            2 photos, 1 of 2 sheets"));
  EXPECT_THAT(text, HasSubstr("auto footprints   4 of 6 found, 3 flagged"));
  EXPECT_THAT(text, HasSubstr("final footprints  2 auto, 1 corrected, 1 rejected, 2 missing"));
  // The hash shown is the one the file carries.
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  EXPECT_THAT(text, HasSubstr("content      sha256 " + ComputeContentHash(file)));
}

TEST(DescribeFile, SaysWhatAModelAndAPlanHold) {
  test::TempDir dir;
  ModelFileData model;
  model.brush = "fresh";
  model.order_d = 1;
  model.order_theta = 2;
  model.coefficients.assign(16 * 6, 0.0);
  model.training = {{"id-a", std::string(64, 'a'), "a.h5", 150}};
  model.footprints = 150;
  model.rms_mm.assign(16, 0.01);
  model.rms_mm[3] = 0.25;
  model.rank = 6;
  WriteModelFile(dir.File("m.h5"), model);
  const std::string m = DescribeFile(dir.File("m.h5"));
  EXPECT_THAT(m, HasSubstr("m.h5: brushlab model"));
  EXPECT_THAT(m, HasSubstr("orders       d^1 x theta^2 (6 terms per coordinate)"));
  EXPECT_THAT(m, HasSubstr("training     150 footprints from 1 session\n"));
  EXPECT_THAT(m, HasSubstr("worst coordinate RMS 0.25 mm"));

  // A plan file as the schema has it: two strokes of 3 and 4 samples.
  {
    h5::File file = h5::File::Create(dir.File("p.h5"));
    file.SetAttribute("text", "永");
    file.SetAttribute("method", "paper");
    const h5::Group strokes = file.CreateGroup("/strokes");
    strokes.SetAttribute("count", std::int64_t{2});
    strokes.CreateGroup("0").Write<double>("arc_mm", {3}, {0, 1, 2}, "mm");
    strokes.CreateGroup("1").Write<double>("arc_mm", {4}, {0, 1, 2, 3}, "mm");
    PlanCharacterTable().Write(file, "characters", {{100, 100, 80}});
    PlanFiguresRecord figures;
    figures.kind = "simulated";
    figures.coverage = 0.95;
    figures.outlying = 0.04;
    figures.iou = 0.9;
    PlanFiguresTable().Write(file, "figures", {figures});
    StampHeader(file, FileKind::kPlan);
    file.Close();
  }
  const std::string p = DescribeFile(dir.File("p.h5"));
  EXPECT_THAT(p, HasSubstr("text         永"));
  EXPECT_THAT(p, HasSubstr("strokes      2 planned for 1 character, 7 samples, 0 outside"));
  EXPECT_THAT(p, HasSubstr("check        simulated (-, brush -): coverage 0.950, outlying 0.040, IoU 0.900"));
  EXPECT_THAT(p, HasSubstr("writing      not written"));
  EXPECT_THAT(p, HasSubstr("gestures     not recorded"));

  // Its gestures: the options it was planned with and the pauses its samples hold.
  {
    h5::File file = h5::File::Open(dir.File("p.h5"), h5::File::Access::kReadWrite);
    const h5::Group options = file.CreateGroup("/options");
    options.SetAttribute("corner_turn", 1.0);
    options.SetAttribute("hook_flick_mm", 10.0);
    options.SetAttribute("corner_pause_s", 0.5);
    options.SetAttribute("vary_inclination", 0.0);
    file.OpenGroup("/strokes/0").Write<double>("dwell_s", {3}, {0, 0.5, 0}, "s");
    file.OpenGroup("/strokes/1").Write<double>("dwell_s", {4}, {0.5, 0, 0, 0.5}, "s");
    file.Close();
  }
  EXPECT_THAT(DescribeFile(dir.File("p.h5")),
              HasSubstr("gestures     corner turn, hook flick within 10 mm, corner pause 0.5 s at 3 "
                        "samples (1.5 s), no inclination gesture\n"));
  EXPECT_EQ(FormatPlanGestures({{"corner_turn", 0.0}, {"hook_flick_mm", 0.0}, {"corner_pause_s", 0.0},
                                {"vary_inclination", 1.0}, {"max_inclination_deg", 30.0}},
                               0, 0.0),
            "corner lift, no hook flick, no corner pause, inclination varied up to 30 deg");

  std::ofstream(dir.File("t.h5")) << "text";
  try {
    DescribeFile(dir.File("t.h5"));
    ADD_FAILURE() << "described";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.h5: not an HDF5 file"));
  }
}

}  // namespace
}  // namespace brushlab
