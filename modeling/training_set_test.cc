#include "modeling/training_set.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "acquisition/grid_plan.h"
#include "datasets/error.h"
#include "datasets/model_file.h"
#include "modeling/model_io.h"
#include "modeling/synthetic.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

Plan SmallPlan(std::vector<double> inclinations = {5, 20, 35},
               std::vector<double> pressures = {1, 4, 8, 12}, int registration_marks = 0) {
  GridOptions grid;
  grid.inclinations_deg = std::move(inclinations);
  grid.pressures_mm = std::move(pressures);
  LayoutOptions layout;
  layout.registration_marks = registration_marks;
  return MakeGridPlan(grid, layout);
}

// Known footprints per planned stroke: a polynomial model's prediction plus
// a per-stroke mark in u1 (stroke number / 1000), so that a row read back
// names its stroke.
FootprintData KnownFootprints(const Plan& plan) {
  FootprintData data = test::PlanPoints(plan);
  SyntheticModelOptions options;
  options.seed = test::Rng()();
  SynthesizeFootprints(SynthesizeModel(options), &data);
  for (std::size_t k = 0; k < data.size(); ++k) {
    data.coordinates_mm(static_cast<Eigen::Index>(k), 0) += 1e-3 * static_cast<double>(k);
  }
  return data;
}

class TrainingSetTest : public ::testing::Test {
 protected:
  test::TempDir dir_;
};

TEST_F(TrainingSetTest, ReadsTheFinalFootprintsWithThePlansPressureAndInclination) {
  const Plan a = SmallPlan(), b = SmallPlan();
  const FootprintData fa = KnownFootprints(a), fb = KnownFootprints(b);
  std::vector<FootprintSource> sources(a.strokes.size(), FootprintSource::kAuto);
  sources[2] = FootprintSource::kRejected;
  sources[5] = FootprintSource::kMissing;
  sources[7] = FootprintSource::kCorrected;
  const std::string id_a = test::WriteSyntheticSession(dir_.File("a.h5"), a, fa, sources);
  const std::string id_b = test::WriteSyntheticSession(dir_.File("b.h5"), b, fb);
  std::vector<std::string> progress;
  const TrainingSet set = ReadTrainingSet(
      {dir_.File("a.h5"), dir_.File("b.h5")}, TrainingSetOptions(),
      [&](std::size_t done, std::size_t all, const std::string& path) {
        progress.push_back(std::to_string(done) + "/" + std::to_string(all) + " " +
                           std::filesystem::path(path).filename().string());
      });
  EXPECT_EQ(progress, (std::vector<std::string>{"1/2 a.h5", "2/2 b.h5"}));
  ASSERT_EQ(set.sessions.size(), 2u);
  EXPECT_EQ(set.sessions[0].session_id, id_a);
  EXPECT_EQ(set.sessions[1].session_id, id_b);
  EXPECT_EQ(set.sessions[0].file_name, "a.h5");
  EXPECT_EQ(set.sessions[0].footprints, 10);
  EXPECT_EQ(set.sessions[1].footprints, 12);
  EXPECT_EQ(set.sessions[0].content_sha256.size(), 64u);
  EXPECT_EQ(set.rejected, 1);
  EXPECT_EQ(set.missing, 1);
  EXPECT_EQ(set.brush, "fresh");
  EXPECT_TRUE(set.warnings.empty());
  EXPECT_FALSE(set.GridsDiffer());
  ASSERT_EQ(set.data.size(), 22u);
  EXPECT_NO_THROW(set.data.Check());
  for (std::size_t row = 0; row < set.data.size(); ++row) {
    const int s = set.data.session[row];
    const auto k = static_cast<std::size_t>(set.data.stroke[row]);
    const Plan& plan = s == 0 ? a : b;
    const FootprintData& truth = s == 0 ? fa : fb;
    EXPECT_FALSE(s == 0 && (k == 2 || k == 5)) << "a rejected or missing footprint was used";
    EXPECT_EQ(set.data.pressure_mm[row], plan.strokes[k].pressure_mm);
    EXPECT_EQ(set.data.inclination_deg[row], plan.strokes[k].inclination_deg);
    for (int c = 0; c < 16; ++c) {
      EXPECT_EQ(set.data.coordinates_mm(static_cast<Eigen::Index>(row), c),
                truth.coordinates_mm(static_cast<Eigen::Index>(k), c));
    }
  }
}

// Registration marks' footprints tell where the robot drew; only the grid
// strokes train the model.
TEST_F(TrainingSetTest, RegistrationMarksAreNotTrainedOn) {
  const Plan plan = SmallPlan({5, 20, 35}, {1, 4, 8, 12}, 1);
  int grid_strokes = 0;
  for (const PlannedStroke& s : plan.strokes) grid_strokes += s.role == StrokeRole::kGrid;
  ASSERT_EQ(grid_strokes, 12);
  ASSERT_GT(plan.strokes.size(), 12u) << "the layout has no registration marks";
  test::WriteSyntheticSession(dir_.File("marks.h5"), plan, KnownFootprints(plan));
  const TrainingSet set = ReadTrainingSet({dir_.File("marks.h5")});
  ASSERT_EQ(set.data.size(), 12u);
  for (int k : set.data.stroke) {
    EXPECT_EQ(plan.strokes[static_cast<std::size_t>(k)].role, StrokeRole::kGrid);
  }
}

TEST_F(TrainingSetTest, MixedBrushesAndGridsWarnOrFailWhenStrict) {
  const Plan small = SmallPlan(), other = SmallPlan({10, 30}, {2, 6, 10});
  test::WriteSyntheticSession(dir_.File("a.h5"), small, KnownFootprints(small));
  test::WriteSyntheticSession(dir_.File("worn.h5"), small, KnownFootprints(small), {}, "worn");
  test::WriteSyntheticSession(dir_.File("grid.h5"), other, KnownFootprints(other));
  const TrainingSet mixed = ReadTrainingSet({dir_.File("a.h5"), dir_.File("worn.h5"), dir_.File("grid.h5")});
  ASSERT_EQ(mixed.warnings.size(), 2u);
  EXPECT_THAT(mixed.warnings[0], HasSubstr("brush 'worn' differs from the first session's 'fresh'"));
  EXPECT_THAT(mixed.warnings[1], HasSubstr("grid.h5: grid (2 inclinations 10..30 deg x 3 pressures 2..10 mm)"));
  EXPECT_TRUE(mixed.GridsDiffer());
  EXPECT_EQ(mixed.data.size(), 12u + 12u + 6u);

  TrainingSetOptions strict_brush;
  strict_brush.strict_brush = true;
  EXPECT_THROW(ReadTrainingSet({dir_.File("a.h5"), dir_.File("worn.h5")}, strict_brush), Error);
  TrainingSetOptions strict_grid;
  strict_grid.strict_grid = true;
  try {
    ReadTrainingSet({dir_.File("a.h5"), dir_.File("grid.h5")}, strict_grid);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("--pool-grids"));
  }
}

TEST_F(TrainingSetTest, SessionsWithNothingToFitNameTheFileAndTheStroke) {
  const Plan plan = SmallPlan();
  std::vector<FootprintSource> rejected(plan.strokes.size(), FootprintSource::kRejected);
  test::WriteSyntheticSession(dir_.File("rejected.h5"), plan, KnownFootprints(plan), rejected);
  try {
    ReadTrainingSet({dir_.File("rejected.h5")});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("rejected.h5: all 12 footprints are rejected or missing"));
  }
  FootprintData nan = KnownFootprints(plan);
  nan.coordinates_mm(4, 3) = std::numeric_limits<double>::quiet_NaN();
  test::WriteSyntheticSession(dir_.File("nan.h5"), plan, nan);
  try {
    ReadTrainingSet({dir_.File("nan.h5")});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("nan.h5: /footprints/final/vertices: stroke 4"));
    EXPECT_THAT(e.what(), HasSubstr(ModelCoordinateNames()[3]));
  }
  // A session never calibrated has no final footprints.
  CreateSessionFile(dir_.File("new.h5"), SessionMetadata(), plan);
  try {
    ReadTrainingSet({dir_.File("new.h5")});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("new.h5: /footprints/final is missing"));
  }
  EXPECT_THROW(ReadTrainingSet({}), Error);
}

TEST_F(TrainingSetTest, FoldersStandForTheSessionFilesUnderThemInPathOrder) {
  const Plan plan = SmallPlan();
  std::filesystem::create_directories(dir_.path() / "archive" / "2026" / "b");
  std::filesystem::create_directories(dir_.path() / "empty");
  test::WriteSyntheticSession(dir_.File("archive/2026/b/s2.h5"), plan, KnownFootprints(plan));
  test::WriteSyntheticSession(dir_.File("archive/2026/a.h5"), plan, KnownFootprints(plan));
  test::WriteSyntheticSession(dir_.File("archive/z.h5"), plan, KnownFootprints(plan));
  std::ofstream(dir_.File("archive/notes.h5")) << "not HDF5";
  std::ofstream(dir_.File("archive/readme.txt")) << "text";
  // A model file in the archive is skipped.
  SyntheticModelOptions options;
  WriteModelFile(dir_.File("archive/2026/model.h5"), MakeModelFileData(SynthesizeModel(options), FitSummary()));
  const std::vector<std::string> paths = ExpandSessionPaths({dir_.File("archive"), dir_.File("archive/z.h5")});
  std::vector<std::string> relative;
  for (const std::string& p : paths) relative.push_back(std::filesystem::relative(p, dir_.path()).string());
  EXPECT_EQ(relative, (std::vector<std::string>{"archive/2026/a.h5", "archive/2026/b/s2.h5",
                                                "archive/z.h5", "archive/z.h5"}));
  try {
    ExpandSessionPaths({dir_.File("empty")});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("empty: no session file under this folder"));
  }
  try {
    ExpandSessionPaths({dir_.File("nowhere.h5")});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("nowhere.h5: no such file or folder"));
  }
  EXPECT_THROW(ExpandSessionPaths({}), Error);
}

TEST(DescribeGrid, CountsAndRanges) {
  Grid grid;
  grid.inclinations_deg = {5, 10, 50};
  grid.pressures_mm = {1, 15};
  EXPECT_EQ(DescribeGrid(grid), "3 inclinations 5..50 deg x 2 pressures 1..15 mm");
}

}  // namespace
}  // namespace brushlab
