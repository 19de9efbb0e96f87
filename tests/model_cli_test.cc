// `brushlab fit`, `model show` and `model predict`, run as a user runs them,
// on session files with synthetic final footprints; and every bad input
// ending in one clear line, exit code 1 and no model file.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "datasets/h5.h"
#include "datasets/model_file.h"
#include "datasets/session.h"
#include "modeling/model_io.h"
#include "modeling/synthetic.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class ModelCli : public ::testing::Test {
 protected:
  ModelCli() : plan_(test::DefaultPlan()) {
    SyntheticModelOptions options;
    options.seed = test::Rng()();
    truth_ = SynthesizeModel(options);
  }

  FootprintData Footprints(double sigma) {
    FootprintData data = test::PlanPoints(plan_);
    SynthesizeFootprints(truth_, &data);
    SynthesizeNoise(sigma, test::Rng()(), &data);
    return data;
  }

  std::string Session(const std::string& name, double sigma = 0.02,
                      std::vector<FootprintSource> sources = {},
                      const std::string& brush = "fresh") {
    const std::string path = dir_.File(name);
    fs::create_directories(fs::path(path).parent_path());
    test::WriteSyntheticSession(path, plan_, Footprints(sigma), std::move(sources), brush);
    return path;
  }

  int Run(const std::string& args, std::string* output) {
    const std::string command = "cd '" + dir_.path().string() + "' && " BRUSHLAB_EXE " " + args;
    return test::RunCommand(command, output);
  }

  // Runs a command that must fail: exit 1, `message` in its output, no model.
  void ExpectRefused(const std::string& args, const std::string& message) {
    std::string output;
    EXPECT_EQ(Run(args + " -o refused.h5", &output), 1) << output;
    EXPECT_THAT(output, HasSubstr(message));
    EXPECT_FALSE(fs::exists(dir_.File("refused.h5"))) << args;
    EXPECT_FALSE(fs::exists(dir_.File("refused.h5.partial")));
  }

  test::TempDir dir_;
  Plan plan_;
  FootprintModel truth_;
};

TEST_F(ModelCli, FitsAFolderOfSessionsAndRecordsTheTrainingSet) {
  Session("archive/a.h5");
  std::vector<FootprintSource> sources(plan_.strokes.size(), FootprintSource::kAuto);
  sources[3] = FootprintSource::kRejected;
  sources[4] = FootprintSource::kMissing;
  sources[5] = FootprintSource::kCorrected;
  Session("archive/sub/b.h5", 0.02, sources);
  std::string output;
  ASSERT_EQ(Run("fit archive -o model.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("2 session(s): 298 footprints used, 1 rejected, 1 missing"));
  const ModelFileData model = ReadModelFile(dir_.File("model.h5"));
  ASSERT_EQ(model.training.size(), 2u);
  EXPECT_EQ(model.training[0].file_name, "a.h5");
  EXPECT_EQ(model.training[1].footprints, 148);
  for (const auto& [name, session] :
       {std::pair{"archive/a.h5", model.training[0]}, {"archive/sub/b.h5", model.training[1]}}) {
    const h5::File file = OpenSessionFile(dir_.File(name));
    EXPECT_EQ(session.content_sha256, file.GetStringAttribute("content_sha256"));
    EXPECT_EQ(session.session_id, file.GetStringAttribute("session_id"));
  }
  EXPECT_EQ(model.footprints, 298);
  EXPECT_EQ(model.rank, 16);
  EXPECT_EQ(model.covariance_unscaled.size(), 256u);
  for (double s : model.sigma_mm) EXPECT_NEAR(s, 0.02, 0.005);

  // A valid file by the schema, with the documented names.
  ASSERT_EQ(Run("dataset validate model.h5", &output), 0) << output;

  ASSERT_EQ(Run("model show model.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("orders (d, theta): (3, 3), 16 terms, fitted by least_squares"));
  EXPECT_THAT(output, HasSubstr(model.training[0].session_id));

  // --at prints the vertices the library predicts.
  ASSERT_EQ(Run("model predict model.h5 --at 5,20", &output), 0) << output;
  const FootprintModel fitted = ModelFromFileData(model);
  const auto p = fitted.Evaluate({5.0}, {20.0});
  std::ostringstream u1;
  u1 << std::fixed << std::setprecision(4) << p.coordinates_mm(0, 0);
  EXPECT_THAT(output, HasSubstr(u1.str()));
  EXPECT_THAT(output, HasSubstr("  8  "));
  ASSERT_EQ(Run("model predict model.h5 --at 20,20", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("outside the training range"));

  // --points: a CSV other tools can read.
  {
    std::ofstream in(dir_.File("points.csv"));
    in << "inclination_deg,pressure_mm\n20,5\n12.5,3.25\n";
  }
  ASSERT_EQ(Run("model predict model.h5 --points points.csv -o out.csv", &output), 0) << output;
  std::ifstream out(dir_.File("out.csv"));
  std::string header, row;
  std::getline(out, header);
  EXPECT_EQ(header.rfind("pressure_mm,inclination_deg,u1_mm,v1_mm,u2_mm", 0), 0u) << header;
  EXPECT_THAT(header, HasSubstr("u8_mm,v8_mm"));
  std::getline(out, row);
  std::stringstream fields(row);
  std::vector<double> values;
  for (std::string f; std::getline(fields, f, ',');) values.push_back(std::stod(f));
  ASSERT_EQ(values.size(), 18u);
  EXPECT_EQ(values[0], 5.0);
  EXPECT_EQ(values[1], 20.0);
  for (int c = 0; c < 16; ++c) EXPECT_NEAR(values[2 + c], p.coordinates_mm(0, c), 1e-8);

  // An existing model is not replaced without --force.
  ASSERT_EQ(Run("fit archive -o model.h5", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("--force"));
  EXPECT_EQ(ReadModelFile(dir_.File("model.h5")).model_id, model.model_id);
  ASSERT_EQ(Run("fit archive/a.h5 -o model.h5 --force --order 2,2", &output), 0) << output;
  EXPECT_EQ(ReadModelFile(dir_.File("model.h5")).order_d, 2);
}

TEST_F(ModelCli, AutoOrderAndCrossValidation) {
  Session("a.h5", 0.01);
  Session("b.h5", 0.01);
  std::string output;
  ASSERT_EQ(Run("fit a.h5 b.h5 -o auto.h5 --order auto --cv 5", &output), 0) << output;
  ModelFileData model = ReadModelFile(dir_.File("auto.h5"));
  EXPECT_EQ(model.cross_validation.size(), 25u);
  EXPECT_EQ(model.cv_method, "kfold");
  EXPECT_EQ(model.order_d, 3) << output;
  EXPECT_EQ(model.order_theta, 3) << output;
  ASSERT_EQ(Run("fit a.h5 b.h5 -o loso.h5 --order auto --cv-method loso", &output), 0) << output;
  model = ReadModelFile(dir_.File("loso.h5"));
  EXPECT_EQ(model.cv_method, "loso");
  EXPECT_EQ(model.cv_folds, 2);
  ASSERT_EQ(Run("model show loso.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("<- fitted"));
}

TEST_F(ModelCli, RobustFitListsOutliers) {
  const std::string path = dir_.File("blotted.h5");
  FootprintData data = Footprints(0.02);
  data.coordinates_mm(17, 1) -= 3.0;  // the tip of stroke 17 found 3 mm off
  const std::string id = test::WriteSyntheticSession(path, plan_, data);
  std::string output;
  ASSERT_EQ(Run("fit blotted.h5 -o robust.h5 --robust cauchy", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("stroke 17"));
  const ModelFileData model = ReadModelFile(dir_.File("robust.h5"));
  EXPECT_EQ(model.fit_method, "cauchy");
  ASSERT_EQ(model.outliers.size(), 1u);
  EXPECT_EQ(model.outliers[0].session_id, id);
  EXPECT_EQ(model.outliers[0].stroke, 17);
  ASSERT_EQ(Run("dataset validate robust.h5", &output), 0) << output;
}

TEST_F(ModelCli, MixedBrushesWarnOrFailWhenStrict) {
  Session("a.h5");
  Session("b.h5", 0.02, {}, "worn");
  std::string output;
  ASSERT_EQ(Run("fit a.h5 b.h5 -o mixed.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("warning: "));
  EXPECT_THAT(output, HasSubstr("brush 'worn' differs"));
  ExpectRefused("fit a.h5 b.h5 --strict", "differs");
}

TEST_F(ModelCli, BadInputIsOneClearLineAndNoModel) {
  fs::create_directories(dir_.File("empty"));
  ExpectRefused("fit empty", "no session file under this folder");
  ExpectRefused("fit nothing.h5", "no such file or folder");

  // A session that was never calibrated.
  CreateSessionFile(dir_.File("raw.h5"), SessionMetadata(), plan_);
  ExpectRefused("fit raw.h5", "/footprints/final is missing");

  Session("rejected.h5", 0.02, std::vector<FootprintSource>(plan_.strokes.size(), FootprintSource::kRejected));
  // The count is of the grid's footprints: the plan's registration marks are none.
  ASSERT_GT(plan_.strokes.size(), plan_.grid.size());
  ExpectRefused("fit rejected.h5",
                "all " + std::to_string(plan_.grid.size()) + " footprints are rejected or missing");

  FootprintData data = Footprints(0.02);
  data.coordinates_mm(9, 6) = std::numeric_limits<double>::quiet_NaN();
  test::WriteSyntheticSession(dir_.File("nan.h5"), plan_, data);
  ExpectRefused("fit nan.h5", "stroke 9 (source auto): u4_mm is NaN or infinite");
  data = Footprints(0.02);
  data.coordinates_mm(2, 0) = std::numeric_limits<double>::infinity();
  test::WriteSyntheticSession(dir_.File("inf.h5"), plan_, data);
  ExpectRefused("fit inf.h5", "stroke 2");

  const std::string newer = Session("newer.h5");
  {
    h5::File file = h5::File::Open(newer, h5::File::Access::kReadWrite);
    file.SetAttribute("schema_version", static_cast<std::int64_t>(99));
  }
  ExpectRefused("fit newer.h5", "newer");

  // A single inclination cannot support order 3 in θ.
  Plan one = plan_;
  std::vector<PlannedStroke> strokes;
  for (const PlannedStroke& s : plan_.strokes) {
    if (s.inclination_deg == 20.0) strokes.push_back(s);
  }
  for (std::size_t k = 0; k < strokes.size(); ++k) strokes[k].stroke = static_cast<int>(k);
  one.strokes = strokes;
  one.grid.inclinations_deg = {20.0};
  FootprintData few = test::PlanPoints(one);
  SynthesizeFootprints(truth_, &few);
  test::WriteSyntheticSession(dir_.File("one.h5"), one, few);
  ExpectRefused("fit one.h5", "rank 4 < p = 16");
  ExpectRefused("fit one.h5", "add strokes at more inclinations");

  ExpectRefused("fit nan.h5 --order 3", "--order '3'");
  ExpectRefused("fit a-model-is-not-a-session.h5", "no such file");

  // A model file from a newer brushlab.
  std::string output;
  Session("good.h5");
  ASSERT_EQ(Run("fit good.h5 -o m.h5", &output), 0) << output;
  {
    h5::File file = h5::File::Open(dir_.File("m.h5"), h5::File::Access::kReadWrite);
    file.SetAttribute("schema_version", static_cast<std::int64_t>(99));
  }
  EXPECT_EQ(Run("model show m.h5", &output), 1);
  EXPECT_THAT(output, HasSubstr("newer"));
  EXPECT_EQ(Run("model predict m.h5 --at 5,20", &output), 1);
}

}  // namespace
}  // namespace brushlab
