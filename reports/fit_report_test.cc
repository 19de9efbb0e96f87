// The fit report's figures on a case computed by hand: a constant model
// (orders 0, 0) and a session whose footprints are that constant but for
// one vertex of one stroke, moved by (0.3, 0.4) mm (the percentile itself is
// tested in datasets/statistics_test). (tests/fit_report_test.cc runs
// `brushlab report fit` end to end, against h5py and numpy and a browser.)

#include "reports/fit_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "datasets/model_file.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;

constexpr int kStrokes = 6;

// 2 inclinations x 3 pressures on one sheet.
Plan SmallPlan() {
  Plan plan;
  plan.grid.inclinations_deg = {5, 10};
  plan.grid.pressures_mm = {1, 2, 3};
  int n = 0;
  for (double t : plan.grid.inclinations_deg) {
    for (double d : plan.grid.pressures_mm) {
      plan.strokes.push_back({n, t, d, 0, 20.0 + 20 * n, 100.0, 90.0, 50.0});
      ++n;
    }
  }
  SheetPlan sheet;
  sheet.width_mm = 420;
  sheet.height_mm = 297;
  sheet.dictionary = "DICT_4X4_50";
  sheet.markers = {{0, 20, 20, 20}, {1, 400, 277, 20}};
  plan.sheets.push_back(sheet);
  return plan;
}

// Coordinate r of the constant model.
double Constant(int r) { return (r % 2 == 0 ? -1.0 : 1.0) * (0.5 + 0.25 * r); }

class FitReportFigures : public ::testing::Test {
 protected:
  FitReportFigures() {
    const std::string session = dir_.File("s.h5");
    const SessionMetadata metadata = CreateSessionFile(session, {}, SmallPlan());
    FinalFootprints footprints;
    for (int k = 0; k < kStrokes; ++k) {
      for (int r = 0; r < 16; ++r) footprints.vertices_mm.push_back(Constant(r));
      footprints.source.push_back(FootprintSource::kAuto);
    }
    footprints.vertices_mm[0] += 0.3;  // stroke 0, u1
    footprints.vertices_mm[1] += 0.4;  // stroke 0, v1
    SessionWriter writer(session);
    writer.Commit([&](h5::File& file) { WriteFinalFootprints(file, footprints); });
    session_id_ = metadata.session_id;

    ModelFileData model;
    model.order_d = 0;
    model.order_theta = 0;
    for (int r = 0; r < 16; ++r) model.coefficients.push_back(Constant(r));
    model.pressure_min_mm = 1;
    model.pressure_max_mm = 3;
    model.inclination_min_deg = 5;
    model.inclination_max_deg = 10;
    model.training = {{session_id_, "", "s.h5", kStrokes}};
    model.rms_mm.assign(16, 0.0);
    model.rank = 1;
    model.footprints = kStrokes;
    WriteModelFile(dir_.File("model.h5"), model);
  }

  test::TempDir dir_;
  std::string session_id_;
};

TEST_F(FitReportFigures, AreTheHandComputedOnes) {
  FitReportOptions options;
  options.output_dir = dir_.File("report");
  options.family_size = 2;
  const FitReportSummary s = WriteFitReport(dir_.File("model.h5"), {dir_.File("s.h5")}, options);
  EXPECT_EQ(s.sessions, 1);
  EXPECT_EQ(s.footprints, kStrokes);
  EXPECT_EQ(s.out_of_range, 0);
  // Over 6 x 16 residuals, two nonzero: sqrt((0.3^2 + 0.4^2) / 96).
  EXPECT_NEAR(s.total_rms_mm, std::sqrt(0.25 / 96.0), 1e-12);
  ASSERT_EQ(s.coordinates.size(), 16u);
  EXPECT_NEAR(s.coordinates[0].rms_mm, 0.3 / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(s.coordinates[0].max_mm, 0.3, 1e-12);
  // |residuals| sorted 0 0 0 0 0 0.3: rank 5 x 0.95 = 4.75.
  EXPECT_NEAR(s.coordinates[0].p95_mm, 0.75 * 0.3, 1e-12);
  EXPECT_NEAR(s.coordinates[1].max_mm, 0.4, 1e-12);
  for (int r = 2; r < 16; ++r) EXPECT_NEAR(s.coordinates[static_cast<std::size_t>(r)].max_mm, 0.0, 1e-12) << r;
  ASSERT_EQ(s.vertices.size(), 8u);
  EXPECT_NEAR(s.vertices[0].max_mm, 0.5, 1e-12);
  EXPECT_NEAR(s.vertices[0].rms_mm, 0.5 / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(s.vertices[0].p95_mm, 0.375, 1e-12);
  EXPECT_NEAR(s.vertices[7].max_mm, 0.0, 1e-12);

  // The files hold the same figures.
  std::ifstream in(s.summary_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["errors"]["total_rms_mm"].get<double>(), std::sqrt(0.25 / 96.0), 1e-9);
  std::ifstream csv(s.residuals_path);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 1 + kStrokes * 8) << "a header, then one row per footprint and vertex";
  EXPECT_TRUE(std::filesystem::exists(s.html_path));
  EXPECT_TRUE(s.pdf_path.empty());
}

TEST_F(FitReportFigures, TrainingSessionsAreFoundBesideTheModelByTheirIds) {
  const ModelFileData model = ReadModelFile(dir_.File("model.h5"));
  const std::vector<std::string> found = FindTrainingSessions(dir_.File("model.h5"), model);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_TRUE(std::filesystem::equivalent(found[0], dir_.File("s.h5")));
  ModelFileData other = model;
  other.training.push_back({"no-such-id", "", "gone.h5", 3});
  EXPECT_THAT(ErrorOf([&] { FindTrainingSessions(dir_.File("model.h5"), other); }),
              HasSubstr("training session(s) not found under"));
  EXPECT_THAT(ErrorOf([&] { FindTrainingSessions(dir_.File("model.h5"), other); }),
              HasSubstr("gone.h5 (no-such-id)"));
}

TEST(FitReportOptions, CheckNamesTheViolatedConstraint) {
  FitReportOptions options;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("no output folder (-o DIR)"));
  options.output_dir = "out";
  options.family_size = 1;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("family_size must be >= 2"));
}

}  // namespace
}  // namespace brushlab
