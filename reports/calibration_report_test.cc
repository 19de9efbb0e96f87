// The calibration report's figures on a calibrated session whose footprints
// and verdicts are then set by hand: the counts are those put in. (The
// report run as a user runs it, against h5py and a browser, is
// tests/calibration_report_test.cc.)

#include "reports/calibration_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "calibration/footprint_extraction.h"
#include "datasets/error.h"
#include "datasets/h5.h"
#include "datasets/session.h"
#include "tests/calibrated_session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

int Bit(std::uint32_t flag) { return __builtin_ctz(flag); }

TEST(CalibrationReport, CountsTheFootprintsFlagsAndVerdictsTheSessionHolds) {
  test::TempDir dir;
  const std::string session = dir.File("s.h5");
  fs::copy_file(test::SharedCalibratedSession(), session);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::size_t n = 0;
  {
    SessionWriter writer(session);
    writer.Commit([&](h5::File& file) {
      AutoFootprints automatic = *ReadAutoFootprints(file);
      n = automatic.size();
      ASSERT_GE(n, 6u);
      // 1 and 3 flagged, 2 missing, the others unflagged; 4 corrected, 5
      // rejected.
      for (std::size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 16; ++k) automatic.vertices_mm[i * 16 + static_cast<std::size_t>(k)] = 0.1 * k - 0.5;
        automatic.flags[i] = 0;
        automatic.flag_reasons[i] = "";
      }
      automatic.flags[1] = kFlagTouchesOtherInk;
      automatic.flags[3] = kFlagTouchesOtherInk | kFlagIrregularOutline;
      automatic.flags[2] = kFlagMissing;
      for (std::size_t i : {1, 2, 3}) automatic.flag_reasons[i] = "set by the test";
      for (int k = 0; k < 16; ++k) automatic.vertices_mm[2 * 16 + static_cast<std::size_t>(k)] = kNaN;
      WriteAutoFootprints(file, automatic);
      FinalFootprints final_footprints;
      final_footprints.vertices_mm = automatic.vertices_mm;
      final_footprints.source.assign(n, FootprintSource::kAuto);
      final_footprints.source[2] = FootprintSource::kMissing;
      final_footprints.source[4] = FootprintSource::kCorrected;
      final_footprints.source[5] = FootprintSource::kRejected;
      WriteFinalFootprints(file, final_footprints);
    });
  }
  CalibrationReportOptions options;
  options.output_dir = dir.File("report");
  const CalibrationReportSummary s = WriteCalibrationReport(session, options);
  // The report counts the grid's footprints, not the registration marks.
  const Plan plan = ReadPlan(OpenSessionFile(session));
  for (std::size_t i = 0; i < 6; ++i) ASSERT_EQ(plan.strokes[i].role, StrokeRole::kGrid);
  const int strokes = static_cast<int>(std::count_if(plan.strokes.begin(), plan.strokes.end(), [](const PlannedStroke& p) {
    return p.role == StrokeRole::kGrid;
  }));
  EXPECT_EQ(s.strokes, strokes);
  EXPECT_EQ(s.found, strokes - 1);
  EXPECT_EQ(s.unflagged, strokes - 3);
  EXPECT_EQ(s.flagged, 2);
  EXPECT_EQ(s.missing, 1);
  EXPECT_EQ(s.corrected, 1);
  EXPECT_EQ(s.rejected, 1);
  EXPECT_DOUBLE_EQ(s.UnflaggedPercent(), 100.0 * (strokes - 3) / strokes);
  ASSERT_GT(s.per_flag.size(), static_cast<std::size_t>(Bit(kFlagIrregularOutline)));
  EXPECT_EQ(s.per_flag[static_cast<std::size_t>(Bit(kFlagTouchesOtherInk))].second, 2);
  EXPECT_EQ(s.per_flag[static_cast<std::size_t>(Bit(kFlagIrregularOutline))].second, 1);
  EXPECT_EQ(s.per_flag[static_cast<std::size_t>(Bit(kFlagMissing))].second, 1);
  EXPECT_EQ(s.thumbnails, 3) << "one per flagged or missing footprint";
  ASSERT_EQ(s.sheets.size(), 1u);
  EXPECT_TRUE(s.sheets[0].calibrated);
  EXPECT_EQ(s.sheets[0].strokes, strokes);
  EXPECT_EQ(s.sheets[0].missing, 1);
  EXPECT_GT(s.sheets[0].inlier_corners, 0);
  // summary.json holds the same yield.
  std::ifstream in(s.summary_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["yield"]["found"].get<int>(), strokes - 1);
  EXPECT_EQ(j["yield"]["flagged"].get<int>(), 2);
  EXPECT_EQ(j["yield"]["missing"].get<int>(), 1);
  EXPECT_EQ(j["yield"]["rejected"].get<int>(), 1);
  EXPECT_TRUE(fs::exists(s.html_path));
  EXPECT_TRUE(s.pdf_path.empty());
}

TEST(CalibrationReport, RefusesBeforeWritingAnything) {
  test::TempDir dir;
  // A session with its plan only.
  const std::string plain = dir.File("plain.h5");
  {
    const h5::File calibrated = OpenSessionFile(test::SharedCalibratedSession());
    CreateSessionFile(plain, {}, ReadPlan(calibrated));
  }
  CalibrationReportOptions options;
  options.output_dir = dir.File("report");
  EXPECT_THAT(ErrorOf([&] { WriteCalibrationReport(plain, options); }),
              HasSubstr("plain.h5: not calibrated: no sheet has a homography"));
  EXPECT_FALSE(fs::exists(options.output_dir));
  // An output folder holding something else.
  fs::create_directories(options.output_dir);
  std::ofstream(dir.File("report/notes.txt")) << "mine\n";
  EXPECT_THAT(ErrorOf([&] { WriteCalibrationReport(test::SharedCalibratedSession(), options); }),
              HasSubstr("report: the folder holds other files than a report's (notes.txt)"));
  EXPECT_FALSE(fs::exists(dir.File("report/index.html")));
  // Options.
  CalibrationReportOptions bad;
  EXPECT_THAT(ErrorOf([&] { bad.Check(); }), HasSubstr("no output folder (-o DIR)"));
  bad.output_dir = "x";
  bad.thumbnail_width_px = 10;
  EXPECT_THAT(ErrorOf([&] { bad.Check(); }), HasSubstr("thumbnail_width_px must be >= 40"));
}

}  // namespace
}  // namespace brushlab
