// `brushlab report calibration`, run as a user runs it, on a session drawn
// by the virtual robot, photographed by the virtual camera and calibrated
// (tests/calibrated_session.h), with a flagged, a missing and a corrected
// footprint put in. The report's figures are checked against what the
// session holds (its stored residuals, flags, reasons and offsets, read here
// with the datasets readers and an independent homography inverse), against
// an independent reading of the files (tests/report/check_calibration_report.py:
// h5py, numpy, html.parser, no brushlab code) and in a real browser
// (tests/report/check_calibration_report_browser.mjs: Debian's Chromium
// driven by playwright-core).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "calibration/calibrate_session.h"
#include "calibration/corrections.h"
#include "calibration/footprint_extraction.h"
#include "datasets/h5.h"
#include "datasets/session.h"
#include "tests/calibrated_session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

constexpr int kFlaggedStroke = 1;
constexpr int kMissingStroke = 3;
constexpr int kCorrectedStroke = 4;
constexpr char kFlagReason[] = "edges found on 52.0 % of the outline; the outline is ragged";
constexpr char kMissingReason[] = "the dark region at the stroke's end is too small";

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class CalibrationReport : public ::testing::Test {
 protected:
  // One calibrated session for every test (photographing and calibrating
  // takes seconds); each test works on its own copy.
  static void SetUpTestSuite() {
    shared_ = new test::TempDir();
    test::MakeCalibratedSession(shared_->File("calibrated.h5"));
  }
  static void TearDownTestSuite() {
    delete shared_;
    shared_ = nullptr;
  }

  CalibrationReport() {
    fs::copy_file(shared_->File("calibrated.h5"), dir_.File("s.h5"));
    fs::copy_file(shared_->File("sheet-0.jpg"), dir_.File("sheet-0.jpg"));
  }

  // A flag with its reason on one stroke, another not found, a third
  // corrected by hand.
  void PutInProblems() {
    SessionWriter writer(dir_.File("s.h5"));
    writer.Commit([&](h5::File& file) {
      AutoFootprints automatic = *ReadAutoFootprints(file);
      automatic.flags[kFlaggedStroke] |= kFlagIrregularOutline;
      automatic.flag_reasons[kFlaggedStroke] = kFlagReason;
      for (int k = 0; k < 16; ++k) automatic.vertices_mm[kMissingStroke * 16 + k] = std::nan("");
      automatic.quality[kMissingStroke] = std::nan("");
      automatic.flags[kMissingStroke] = kFlagMissing;
      automatic.flag_reasons[kMissingStroke] = kMissingReason;
      WriteAutoFootprints(file, automatic);
      RebuildFinalFootprints(file);
      Correction tip;
      tip.stroke = kCorrectedStroke;
      tip.vertex = 1;
      tip.u_mm = automatic.vertices_mm[kCorrectedStroke * 16] + 0.3;
      tip.v_mm = automatic.vertices_mm[kCorrectedStroke * 16 + 1] - 0.4;
      tip.note = "tip in the blot";
      ApplyCorrections(file, {tip}, "test");
    });
  }

  int Run(const std::string& args, std::string* output) {
    return test::RunCommand("cd '" + dir_.path().string() + "' && " BRUSHLAB_EXE " " + args, output);
  }

  nlohmann::json Summary(const std::string& report) {
    std::ifstream in(dir_.File(report + "/summary.json"));
    return nlohmann::json::parse(in);
  }

  void ExpectIndependentCheckPasses(const std::string& report) {
    std::string output;
    const int status = test::RunCommand(std::string(BRUSHLAB_PYTHON3) + " " CHECK_SCRIPT " --dir '" +
                                            dir_.File(report) + "' --session '" + dir_.File("s.h5") + "'",
                                        &output);
    EXPECT_EQ(status, 0) << output;
    EXPECT_THAT(output, HasSubstr("check_calibration_report: ok")) << output;
  }

  static test::TempDir* shared_;
  test::TempDir dir_;
};

test::TempDir* CalibrationReport::shared_ = nullptr;

TEST_F(CalibrationReport, ACorrectionToARegistrationMarkIsRefused) {
  const Plan plan = ReadPlan(OpenSessionFile(dir_.File("s.h5")));
  int mark = -1;
  for (const PlannedStroke& p : plan.strokes) {
    if (p.role == StrokeRole::kRegistration) {
      mark = p.stroke;
      break;
    }
  }
  ASSERT_GE(mark, 0) << "the session's plan must have registration marks";
  std::ofstream(dir_.File("mark.csv")) << "stroke,vertex,u_mm,v_mm,note\n" << mark << ",1,0.1,-3.0,moved\n";
  std::string output;
  EXPECT_EQ(Run("correct s.h5 --apply mark.csv", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("mark.csv line 2: stroke " + std::to_string(mark) + " is a registration mark"))
      << output;
  EXPECT_FALSE(ReadFinalFootprints(OpenSessionFile(dir_.File("s.h5")))->source.empty());
  EXPECT_TRUE(ReadCorrectionLog(OpenSessionFile(dir_.File("s.h5"))).empty());
}

TEST_F(CalibrationReport, FiguresAreWhatTheSessionHolds) {
  PutInProblems();
  std::string output;
  ASSERT_EQ(Run("report calibration s.h5 -o report", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("calibration report: 6 strokes, "));
  EXPECT_THAT(output, HasSubstr(" missing; 1/1 sheets calibrated"));
  EXPECT_THAT(output, HasSubstr("2 thumbnails"));
  EXPECT_THAT(output, HasSubstr("no lens model"));
  const nlohmann::json s = Summary("report");
  EXPECT_EQ(s["schema"], "brushlab.calibration_report");

  const h5::File file = OpenSessionFile(dir_.File("s.h5"));
  const Plan plan = ReadPlan(file);
  const AutoFootprints automatic = *ReadAutoFootprints(file);
  const FinalFootprints final_footprints = *ReadFinalFootprints(file);
  const std::vector<std::string> names = FootprintFlagNames();

  // The yield, per flag and per stroke, from the stored flags and reasons.
  int found = 0, unflagged = 0;
  std::map<std::string, int> per_flag;
  for (std::size_t i = 0; i < automatic.size(); ++i) {
    // The plan's registration marks are no footprints of the grid.
    if (plan.strokes[i].role != StrokeRole::kGrid) continue;
    const bool has = std::isfinite(automatic.vertices_mm[i * 16]);
    found += has;
    unflagged += has && automatic.flags[i] == 0;
    for (std::size_t b = 0; b < names.size(); ++b) per_flag[names[b]] += (automatic.flags[i] >> b) & 1u;
  }
  EXPECT_EQ(s["yield"]["strokes"], 6);
  EXPECT_EQ(s["yield"]["found"], found);
  EXPECT_EQ(s["yield"]["unflagged"], unflagged);
  EXPECT_EQ(s["yield"]["missing"], 6 - found);
  EXPECT_EQ(s["yield"]["corrected"], 1);
  for (const auto& [name, count] : per_flag) EXPECT_EQ(s["yield"]["per_flag"][name], count) << name;
  ASSERT_EQ(s["strokes"].size(), 6u);
  for (const auto& row : s["strokes"]) {
    const std::size_t i = row["stroke"].get<std::size_t>();
    std::vector<std::string> flags;
    for (std::size_t b = 0; b < names.size(); ++b) {
      if ((automatic.flags[i] >> b) & 1u) flags.push_back(names[b]);
    }
    EXPECT_EQ(row["flags"].get<std::vector<std::string>>(), flags) << i;
    EXPECT_EQ(row["source"], FootprintSourceToString(final_footprints.source[i])) << i;
    EXPECT_EQ(row["inclination_deg"].get<double>(), plan.strokes[i].inclination_deg);
    EXPECT_EQ(row["thumbnail"].get<bool>(), i == kFlaggedStroke || i == kMissingStroke) << i;
  }
  EXPECT_EQ(s["strokes"][kFlaggedStroke]["reasons"], std::vector<std::string>({
      "edges found on 52.0 % of the outline", "the outline is ragged"}));
  EXPECT_EQ(s["strokes"][kMissingStroke]["reasons"], std::vector<std::string>({kMissingReason}));

  // The dwell offsets are the stored ones.
  const h5::Table strokes = file.OpenDataset("/footprints/auto/strokes").ReadTable();
  double along = 0.0;
  for (double a : strokes.Doubles("offset_along_mm")) along += a;
  EXPECT_NEAR(s["dwell_offsets"]["along"]["mean_mm"].get<double>(), along / 6.0, 1e-12);
  EXPECT_EQ(s["strokes"][2]["offset_across_mm"].get<double>(), strokes.Doubles("offset_across_mm")[2]);

  // The sheet: its RMS is the stored one, which is the RMS of the stored
  // inlier residuals; every residual vector is the detected corner minus the
  // planned corner mapped by the inverse of the stored homography, and as
  // long as the residual calibrate stored.
  const h5::Group sheet = file.OpenGroup("/calibration/sheets/0");
  const nlohmann::json& figures = s["sheets"][0];
  EXPECT_TRUE(figures["calibrated"].get<bool>());
  EXPECT_FALSE(figures["lens_model"].get<bool>());
  EXPECT_TRUE(figures["rms_before_distortion_px"].is_null());
  EXPECT_EQ(figures["rms_px"].get<double>(), sheet.GetDoubleAttribute("rms_px"));
  const h5::Table corners = file.OpenDataset("/calibration/sheets/0/corner_residuals").ReadTable();
  const std::vector<double> h_values = file.OpenDataset("/calibration/sheets/0/sheet_from_image").Read<double>();
  const Eigen::Matrix3d image_from_sheet = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(h_values.data()).inverse();
  ASSERT_EQ(figures["corner_residuals"].size(), corners.rows());
  EXPECT_EQ(figures["corners"], static_cast<int>(corners.rows()));
  double ss = 0.0;
  int inliers = 0;
  for (std::size_t c = 0; c < corners.rows(); ++c) {
    const nlohmann::json& row = figures["corner_residuals"][c];
    const Eigen::Vector3d p = image_from_sheet * Eigen::Vector3d(corners.Doubles("sheet_x_mm")[c], corners.Doubles("sheet_y_mm")[c], 1.0);
    const double dx = corners.Doubles("image_x_px")[c] - p.x() / p.z();
    const double dy = corners.Doubles("image_y_px")[c] - p.y() / p.z();
    EXPECT_NEAR(row["dx_px"].get<double>(), dx, 1e-6) << c;
    EXPECT_NEAR(row["dy_px"].get<double>(), dy, 1e-6) << c;
    EXPECT_NEAR(std::hypot(dx, dy), corners.Doubles("residual_px")[c], 1e-6) << c;
    EXPECT_EQ(row["inlier"].get<bool>(), corners.Int32s("inlier")[c] != 0);
    if (corners.Int32s("inlier")[c] != 0) {
      ss += corners.Doubles("residual_px")[c] * corners.Doubles("residual_px")[c];
      ++inliers;
    }
  }
  EXPECT_EQ(figures["inlier_corners"], inliers);
  EXPECT_NEAR(figures["rms_px"].get<double>(), std::sqrt(ss / inliers), 1e-9);
  EXPECT_GT(figures["rms_px"].get<double>(), 0.0);
  EXPECT_LT(figures["rms_px"].get<double>(), 1.5);

  // The page: one cell per stroke, one arrow per corner, a thumbnail (an
  // embedded PNG) for the flagged and the missing footprint with their
  // reasons, the corrected vertices drawn on none of them (stroke 4 is
  // neither flagged nor missing).
  const std::string page = test::ReadFileText(dir_.File("report/index.html"));
  EXPECT_EQ(Count(page, "class=\"grid-cell\""), 6);
  EXPECT_EQ(Count(page, "class=\"residual\""), static_cast<int>(corners.rows()));
  EXPECT_EQ(Count(page, "<figure class=\"thumbnail\""), 2);
  EXPECT_THAT(page, HasSubstr("id=\"stroke-1\""));
  EXPECT_THAT(page, HasSubstr("id=\"stroke-3\""));
  EXPECT_THAT(page, HasSubstr("href=\"#stroke-1\""));
  EXPECT_EQ(Count(page, "href=\"data:image/png;base64,iVBORw0KGgo"), 2);
  EXPECT_THAT(page, HasSubstr("<li>the outline is ragged</li>"));
  EXPECT_THAT(page, HasSubstr("<li>the dark region at the stroke&#39;s end is too small</li>"));
  EXPECT_THAT(page, Not(HasSubstr("<script")));
  ExpectIndependentCheckPasses("report");

  // The same session makes the same files; a second report into the same
  // folder replaces the first.
  ASSERT_EQ(Run("report calibration s.h5 -o again", &output), 0) << output;
  ASSERT_EQ(Run("report calibration s.h5 -o report", &output), 0) << output;
  for (const char* name : {"index.html", "summary.json"}) {
    EXPECT_EQ(test::ReadFileText(dir_.File(std::string("report/") + name)), test::ReadFileText(dir_.File(std::string("again/") + name)))
        << name;
  }
}

TEST_F(CalibrationReport, ShowsTheResidualsBeforeAndAfterALensModel) {
  // A lens model's calibration stores each corner's residual as a vector
  // after the distortion correction and its length before it.
  const std::vector<double> before = {2.1, 1.7, 0.9, 1.3};
  constexpr double kRmsBefore = 1.62;
  std::size_t rows = 0;
  {
    SessionWriter writer(dir_.File("s.h5"));
    writer.Commit([&](h5::File& file) {
      const h5::Group sheet = file.OpenGroup("/calibration/sheets/0");
      h5::Table table = file.OpenDataset("/calibration/sheets/0/corner_residuals").ReadTable();
      rows = table.rows();
      std::vector<double> rx(rows), ry(rows), b(rows);
      for (std::size_t c = 0; c < rows; ++c) {
        rx[c] = 0.01 * static_cast<double>(c);
        ry[c] = -0.02;
        b[c] = before[c % before.size()];
      }
      table.Add("residual_x_px", rx, "px").Add("residual_y_px", ry, "px").Add("residual_before_distortion_px", b, "px");
      sheet.Remove("corner_residuals");
      sheet.WriteTable("corner_residuals", table);
      sheet.SetAttribute("rms_before_distortion_px", kRmsBefore);
    });
  }
  std::string output;
  ASSERT_EQ(Run("report calibration s.h5 -o report", &output), 0) << output;
  EXPECT_THAT(output, Not(HasSubstr("no lens model")));
  const nlohmann::json s = Summary("report");
  const nlohmann::json& sheet = s["sheets"][0];
  EXPECT_TRUE(sheet["lens_model"].get<bool>());
  EXPECT_EQ(sheet["residuals_from"], "lens model");
  EXPECT_DOUBLE_EQ(sheet["rms_before_distortion_px"].get<double>(), kRmsBefore);
  ASSERT_EQ(sheet["corner_residuals"].size(), rows);
  for (std::size_t c = 0; c < rows; ++c) {
    const nlohmann::json& row = sheet["corner_residuals"][c];
    EXPECT_DOUBLE_EQ(row["dx_px"].get<double>(), 0.01 * static_cast<double>(c));
    EXPECT_DOUBLE_EQ(row["dy_px"].get<double>(), -0.02);
    EXPECT_DOUBLE_EQ(row["before_distortion_px"].get<double>(), before[c % before.size()]);
  }
  const std::string page = test::ReadFileText(dir_.File("report/index.html"));
  EXPECT_EQ(Count(page, "class=\"before\""), static_cast<int>(rows));
  EXPECT_THAT(page, HasSubstr("id=\"rms-before-sheet0\""));
  ExpectIndependentCheckPasses("report");
}

TEST_F(CalibrationReport, RendersInChromiumAndPrintsToPdf) {
  PutInProblems();
  std::string output;
  ASSERT_EQ(Run("report calibration s.h5 -o report --pdf --chromium " CHROMIUM_EXE, &output), 0) << output;
  const std::string browser = "cd '" BRUSHLAB_SOURCE_DIR "' && " NODE_EXE " " BROWSER_SCRIPT " '" +
                              dir_.File("report") + "' " CHROMIUM_EXE " '" + dir_.File("screenshot.png") + "'";
  ASSERT_EQ(test::RunCommand(browser, &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("check_calibration_report_browser: ok")) << output;
  EXPECT_THAT(output, HasSubstr("2 thumbnails")) << output;
  std::ifstream pdf(dir_.File("report/report.pdf"), std::ios::binary);
  std::string head(5, '\0');
  pdf.read(head.data(), 5);
  EXPECT_EQ(head, "%PDF-");
}

TEST_F(CalibrationReport, WithoutAFolderItIsTheTextReport) {
  PutInProblems();
  std::string output;
  ASSERT_EQ(Run("report calibration s.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("homography RMS"));
  EXPECT_THAT(output, HasSubstr("to review ("));
  EXPECT_THAT(output, HasSubstr("stroke 3: missing: " + std::string(kMissingReason)));
  EXPECT_FALSE(fs::exists(dir_.File("index.html")));
  ASSERT_EQ(Run("report calibration --help", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("Examples"));
  EXPECT_THAT(output, HasSubstr("-o cal-report/"));
}

TEST_F(CalibrationReport, BadInputIsOneClearLineAndWritesNothing) {
  std::string output;
  EXPECT_EQ(Run("report calibration missing.h5 -o report", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("missing.h5"));
  EXPECT_EQ(Run("report calibration s.h5 --pdf", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("--pdf needs a report folder"));

  // A session whose photos were never calibrated.
  const Plan plan = ReadPlan(OpenSessionFile(dir_.File("s.h5")));
  CreateSessionFile(dir_.File("new.h5"), SessionMetadata{}, plan);
  EXPECT_EQ(Run("report calibration new.h5 -o report", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("new.h5: not calibrated"));
  EXPECT_THAT(output, HasSubstr("brushlab calibrate"));
  EXPECT_FALSE(fs::exists(dir_.File("report")));

  // A sheet calibrated without its top view: no thumbnails can be cut.
  CreateSessionFile(dir_.File("bare.h5"), SessionMetadata{}, plan);
  {
    SessionWriter writer(dir_.File("bare.h5"));
    CalibrateOptions options;
    options.write_top_view = false;
    CalibrateSheetPhoto(writer, 0, dir_.File("sheet-0.jpg"), options);
  }
  EXPECT_EQ(Run("report calibration bare.h5 -o report", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("bare.h5: sheet 0 has no top view"));
  EXPECT_THAT(output, HasSubstr("--no-thumbnails"));
  EXPECT_FALSE(fs::exists(dir_.File("report")));
  EXPECT_EQ(Run("report calibration bare.h5 -o report --no-thumbnails", &output), 0) << output;
  EXPECT_THAT(Summary("report")["strokes"][0]["thumbnail"].get<bool>(), false);

  // A folder that holds something else is never written into.
  fs::create_directories(dir_.File("notes"));
  { std::ofstream(dir_.File("notes/plan.txt")) << "keep me"; }
  EXPECT_EQ(Run("report calibration s.h5 -o notes", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("notes: the folder holds other files than a report's (plan.txt)"));
  EXPECT_FALSE(fs::exists(dir_.File("notes/index.html")));
  EXPECT_EQ(test::ReadFileText(dir_.File("notes/plan.txt")), "keep me");
  { std::ofstream(dir_.File("file")) << "x"; }
  EXPECT_EQ(Run("report calibration s.h5 -o file", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("file: exists and is not a folder"));
}

}  // namespace
}  // namespace brushlab
