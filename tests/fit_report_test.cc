// `brushlab report fit` and `brushlab fit --flag-outliers`, run as a user
// runs them on session files with synthetic footprints from a known model
// plus noise of known sigma. The report is checked against the truth (the
// noise and the model it came from), against an independent computation
// (tests/report/check_fit_report.py: h5py and numpy, no brushlab code), and
// in a real browser (tests/report/check_fit_report_browser.mjs: Debian's
// Chromium driven by playwright-core).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "acquisition/grid_plan.h"
#include "datasets/h5.h"
#include "datasets/model_file.h"
#include "datasets/review_requests.h"
#include "datasets/session.h"
#include "modeling/synthetic.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

class FitReport : public ::testing::Test {
 protected:
  FitReport() : plan_(test::DefaultPlan()) {
    SyntheticModelOptions options;
    options.seed = test::Rng()();
    truth_ = SynthesizeModel(options);
  }

  FootprintData Footprints(const Plan& plan, double sigma) {
    FootprintData data = test::PlanPoints(plan);
    SynthesizeFootprints(truth_, &data);
    SynthesizeNoise(sigma, test::Rng()(), &data);
    return data;
  }

  int Run(const std::string& args, std::string* output) {
    const std::string command = "cd '" + dir_.path().string() + "' && " BRUSHLAB_EXE " " + args;
    return test::RunCommand(command, output);
  }

  // The independent check of a report; its output on failure.
  void ExpectIndependentCheckPasses(const std::string& report, const std::string& model,
                                    const std::string& sessions) {
    std::string output;
    const int status = test::RunCommand(std::string(BRUSHLAB_PYTHON3) + " " CHECK_SCRIPT " --dir '" +
                                            dir_.File(report) + "' --model '" + dir_.File(model) +
                                            "' --sessions " + sessions,
                                        &output);
    EXPECT_EQ(status, 0) << output;
    EXPECT_THAT(output, HasSubstr("check_fit_report: ok")) << output;
  }

  nlohmann::json Summary(const std::string& report) {
    std::ifstream in(dir_.File(report + "/summary.json"));
    return nlohmann::json::parse(in);
  }

  test::TempDir dir_;
  Plan plan_;
  FootprintModel truth_;
};

TEST_F(FitReport, FiguresMatchTheTruthAndAnIndependentComputation) {
  constexpr double kSigma = 0.05;
  test::WriteSyntheticSession(dir_.File("a.h5"), plan_, Footprints(plan_, kSigma));
  test::WriteSyntheticSession(dir_.File("b.h5"), plan_, Footprints(plan_, kSigma));
  std::string output;
  ASSERT_EQ(Run("fit a.h5 b.h5 -o model.h5 --cv 5", &output), 0) << output;
  // The training sessions are found beside the model by their ids.
  ASSERT_EQ(Run("report fit model.h5 -o report", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("fit report: 2 session(s), 300 footprints"));
  for (const char* file : {"index.html", "summary.json", "residuals.csv"}) {
    EXPECT_TRUE(fs::exists(dir_.File(std::string("report/") + file))) << file;
  }
  ExpectIndependentCheckPasses("report", "model.h5", dir_.File("a.h5") + " " + dir_.File("b.h5"));

  // Against the truth: with N = 300 footprints and P = 16 terms the RMS
  // residual of least squares is sigma sqrt((N - P) / N); the 95th
  // percentile of |N(0, sigma^2)| is 1.96 sigma; a vertex's distance error
  // is Rayleigh, RMS sigma sqrt(2).
  const nlohmann::json s = Summary("report");
  const double expected = kSigma * std::sqrt((300.0 - 16.0) / 300.0);
  EXPECT_NEAR(s["errors"]["total_rms_mm"].get<double>(), expected, 0.1 * expected);
  for (const auto& c : s["errors"]["coordinates"]) {
    EXPECT_NEAR(c["rms_mm"].get<double>(), expected, 0.2 * expected) << c["name"];
    EXPECT_NEAR(c["p95_mm"].get<double>(), 1.96 * expected, 0.25 * 1.96 * expected) << c["name"];
    EXPECT_LT(c["max_mm"].get<double>(), 5.0 * kSigma) << c["name"];
  }
  for (const auto& v : s["errors"]["vertices"]) {
    EXPECT_NEAR(v["rms_mm"].get<double>(), std::sqrt(2.0) * expected, 0.2 * expected);
  }
  EXPECT_EQ(s["data"]["pressures_mm"].size(), 15u);
  EXPECT_EQ(s["data"]["inclinations_deg"].size(), 10u);
  EXPECT_EQ(s["cross_validation"]["orders"].size(), 25u);
  EXPECT_FALSE(s["data"]["grids_pooled"].get<bool>());

  // The reported standard errors are honest: the prediction lies within two
  // of them of the true model about 95 % of the time.
  std::ifstream csv(dir_.File("report/residuals.csv"));
  std::string line;
  std::getline(csv, line);
  int within = 0, total = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream in(line);
    for (std::string x; std::getline(in, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 18u) << line;
    const double d = std::stod(f[3]), t = std::stod(f[4]);
    const int vertex = std::stoi(f[5]);
    const auto p = truth_.Evaluate({d}, {t});
    for (int uv = 0; uv < 2; ++uv) {
      const double predicted = std::stod(f[static_cast<std::size_t>(8 + uv)]);
      const double se = std::stod(f[static_cast<std::size_t>(13 + uv)]);
      const double truth = p.coordinates_mm(0, 2 * (vertex - 1) + uv);
      within += std::abs(predicted - truth) <= 2.0 * se;
      ++total;
    }
  }
  EXPECT_GT(static_cast<double>(within) / total, 0.88) << within << " of " << total;
  EXPECT_LT(static_cast<double>(within) / total, 0.995) << within << " of " << total;

  // The same inputs make the same files.
  ASSERT_EQ(Run("report fit model.h5 a.h5 b.h5 -o again", &output), 0) << output;
  for (const char* file : {"index.html", "summary.json", "residuals.csv"}) {
    std::ifstream x(dir_.File(std::string("report/") + file)), y(dir_.File(std::string("again/") + file));
    std::stringstream a, b;
    a << x.rdbuf();
    b << y.rdbuf();
    EXPECT_EQ(a.str(), b.str()) << file;
  }
}

TEST_F(FitReport, RendersInChromiumAndPrintsToPdf) {
  FootprintData data = Footprints(plan_, 0.03);
  data.coordinates_mm(17, 1) -= 3.0;  // the tip of stroke 17 found 3 mm off
  test::WriteSyntheticSession(dir_.File("a.h5"), plan_, data);
  test::WriteSyntheticSession(dir_.File("b.h5"), plan_, Footprints(plan_, 0.03));
  std::string output;
  ASSERT_EQ(Run("fit a.h5 b.h5 -o model.h5 --order auto --robust cauchy", &output), 0) << output;
  ASSERT_EQ(Run("report fit model.h5 -o report --pdf --chromium " CHROMIUM_EXE, &output), 0) << output;
  ASSERT_EQ(Summary("report")["outliers"].size(), 1u);
  ExpectIndependentCheckPasses("report", "model.h5", dir_.File("a.h5") + " " + dir_.File("b.h5"));

  const std::string browser = "cd '" BRUSHLAB_SOURCE_DIR "' && " NODE_EXE " " BROWSER_SCRIPT " '" +
                              dir_.File("report") + "' " CHROMIUM_EXE;
  ASSERT_EQ(test::RunCommand(browser, &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("check_fit_report_browser: ok")) << output;

  std::ifstream pdf(dir_.File("report/report.pdf"), std::ios::binary);
  std::string head(5, '\0');
  pdf.read(head.data(), 5);
  EXPECT_EQ(head, "%PDF-");
  EXPECT_GT(fs::file_size(dir_.File("report/report.pdf")), 20000u);
}

TEST_F(FitReport, NoReviewRequestNamesAModelThatWasNotWritten) {
  FootprintData data = Footprints(plan_, 0.02);
  data.coordinates_mm(17, 1) -= 3.0;
  test::WriteSyntheticSession(dir_.File("blotted.h5"), plan_, data);
  std::string output;
  // The model cannot be written there: the session must get no request.
  EXPECT_EQ(Run("fit blotted.h5 -o no-such-folder/robust.h5 --robust cauchy --flag-outliers", &output), 1)
      << output;
  const h5::File file = OpenSessionFile(dir_.File("blotted.h5"));
  EXPECT_TRUE(ReadReviewRequests(file).empty()) << output;
}

TEST_F(FitReport, OutliersAreSentBackToReviewNeverChanged) {
  FootprintData data = Footprints(plan_, 0.02);
  data.coordinates_mm(17, 1) -= 3.0;
  const std::string id = test::WriteSyntheticSession(dir_.File("blotted.h5"), plan_, data);
  std::vector<double> before;
  {
    const h5::File file = OpenSessionFile(dir_.File("blotted.h5"));
    before = ReadFinalFootprints(file)->vertices_mm;
  }
  std::string output;
  // Without a robust fit there are no outliers to flag: wrong usage.
  EXPECT_EQ(Run("fit blotted.h5 -o plain.h5 --flag-outliers", &output), 2) << output;
  EXPECT_THAT(output, HasSubstr("--robust"));
  EXPECT_FALSE(fs::exists(dir_.File("plain.h5")));

  ASSERT_EQ(Run("fit blotted.h5 -o robust.h5 --robust cauchy --flag-outliers", &output), 0)
      << output;
  EXPECT_THAT(output, HasSubstr("1 outlier(s) sent back to review (1 new request(s)"));
  const ModelFileData model = ReadModelFile(dir_.File("robust.h5"));
  {
    const h5::File file = OpenSessionFile(dir_.File("blotted.h5"));
    const std::vector<ReviewRequest> requests = ReadReviewRequests(file);
    ASSERT_EQ(requests.size(), 1u);
    EXPECT_EQ(requests[0].stroke, 17);
    EXPECT_EQ(requests[0].reason, "model_outlier");
    EXPECT_EQ(requests[0].requested_by, model.model_id);
    EXPECT_GT(requests[0].standardized, 3.5);
    // Nothing changed in the footprints, bit for bit.
    const std::vector<double> after = ReadFinalFootprints(file)->vertices_mm;
    ASSERT_EQ(after.size(), before.size());
    EXPECT_EQ(0, std::memcmp(after.data(), before.data(), after.size() * sizeof(double)));
    // The model records the version of the session that holds the request.
    EXPECT_EQ(model.training[0].content_sha256, file.GetStringAttribute("content_sha256"));
    EXPECT_EQ(model.training[0].session_id, id);
  }
  ASSERT_EQ(Run("dataset validate blotted.h5", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("(0 errors, 0 warnings)")) << output;

  // The same model again asks nothing new; the report marks the outlier.
  ASSERT_EQ(Run("fit blotted.h5 -o robust.h5 --force --robust cauchy --flag-outliers", &output), 0)
      << output;
  EXPECT_THAT(output, HasSubstr("1 new request(s)"));  // a new model, a new id
  {
    const h5::File file = OpenSessionFile(dir_.File("blotted.h5"));
    EXPECT_EQ(ReadReviewRequests(file).size(), 2u);
  }
  ASSERT_EQ(Run("report fit robust.h5 -o report", &output), 0) << output;
  EXPECT_THAT(output, Not(HasSubstr("changed since the fit"))) << output;
  ExpectIndependentCheckPasses("report", "robust.h5", dir_.File("blotted.h5"));
  std::ifstream html(dir_.File("report/index.html"));
  std::stringstream page;
  page << html.rdbuf();
  EXPECT_THAT(page.str(), HasSubstr("href=\"#fp-0-17\""));
  EXPECT_THAT(page.str(), HasSubstr("id=\"fp-0-17\""));
}

TEST_F(FitReport, SessionsOfDifferentGridsAreRefusedOrPooledAndReported) {
  GridOptions coarse;
  coarse.inclinations_deg = {10, 20, 30, 40, 50, 60};
  coarse.pressures_mm = {2, 4, 6, 8, 10, 12, 14, 16};
  const Plan other = MakeGridPlan(coarse, LayoutOptions());
  test::WriteSyntheticSession(dir_.File("fine.h5"), plan_, Footprints(plan_, 0.02));
  test::WriteSyntheticSession(dir_.File("coarse.h5"), other, Footprints(other, 0.02));
  std::string output;
  ASSERT_EQ(Run("fit fine.h5 coarse.h5 -o strict.h5", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("coarse.h5: grid (6 inclinations 10..60 deg x 8 pressures 2..16 mm) "
                                "differs from the first session's (10 inclinations 5..50 deg x 15 "
                                "pressures 1..15 mm); give --pool-grids"));
  EXPECT_FALSE(fs::exists(dir_.File("strict.h5")));
  ASSERT_EQ(Run("fit fine.h5 coarse.h5 -o model.h5 --pool-grids", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("warning: "));
  EXPECT_THAT(output, HasSubstr("pooled over (d, θ)"));
  const ModelFileData model = ReadModelFile(dir_.File("model.h5"));
  EXPECT_EQ(model.footprints, 150 + 48);
  EXPECT_EQ(model.pressure_max_mm, 16.0);
  EXPECT_EQ(model.inclination_max_deg, 60.0);

  ASSERT_EQ(Run("report fit model.h5 -o report", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("sessions of different grids pooled"));
  const nlohmann::json s = Summary("report");
  EXPECT_TRUE(s["data"]["grids_pooled"].get<bool>());
  // The heat maps cover the union of the grids: 16 pressures, 11 inclinations.
  EXPECT_EQ(s["data"]["pressures_mm"].size(), 16u);
  EXPECT_EQ(s["data"]["inclinations_deg"].size(), 11u);
  ExpectIndependentCheckPasses("report", "model.h5",
                               dir_.File("fine.h5") + " " + dir_.File("coarse.h5"));

  // A session the model never saw is held-out data, extrapolated where it
  // leaves the training range.
  GridOptions wide;
  wide.inclinations_deg = {5, 30, 70};
  wide.pressures_mm = {1, 8, 20};
  const Plan far = MakeGridPlan(wide, LayoutOptions());
  fs::create_directories(dir_.File("new"));
  test::WriteSyntheticSession(dir_.File("new/far.h5"), far, Footprints(far, 0.02));
  ASSERT_EQ(Run("report fit model.h5 new -o held-out", &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("not in the model's training set"));
  const nlohmann::json h = Summary("held-out");
  EXPECT_EQ(h["data"]["out_of_range"].get<int>(), 5);
  ExpectIndependentCheckPasses("held-out", "model.h5", dir_.File("new/far.h5"));
}

TEST_F(FitReport, CommandsHaveHelpWithExamples) {
  for (const char* command : {"fit", "model show", "model predict", "report fit"}) {
    std::string output;
    EXPECT_EQ(Run(std::string(command) + " --help", &output), 0) << command;
    EXPECT_THAT(output, HasSubstr("Example")) << command << ":\n" << output;
  }
}

TEST_F(FitReport, BadInputIsOneClearLine) {
  std::string output;
  EXPECT_EQ(Run("report fit missing.h5 -o report", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("missing.h5"));
  EXPECT_EQ(Run("report fit", &output), 2) << output;

  fs::create_directories(dir_.File("fit"));
  test::WriteSyntheticSession(dir_.File("fit/a.h5"), plan_, Footprints(plan_, 0.02));
  ASSERT_EQ(Run("fit fit/a.h5 -o fit/model.h5", &output), 0) << output;
  fs::rename(dir_.File("fit/model.h5"), dir_.File("model.h5"));
  // The model moved away from its sessions: say which are missing and how
  // to name them.
  fs::create_directories(dir_.File("alone"));
  fs::rename(dir_.File("model.h5"), dir_.File("alone/model.h5"));
  EXPECT_EQ(Run("report fit alone/model.h5 -o report", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("training session(s) not found"));
  EXPECT_THAT(output, HasSubstr("a.h5"));
  EXPECT_THAT(output, HasSubstr("brushlab report fit MODEL SESSIONS"));
  EXPECT_FALSE(fs::exists(dir_.File("report/index.html")));
  ASSERT_EQ(Run("report fit alone/model.h5 fit -o report", &output), 0) << output;

  // A model file of a newer brushlab.
  {
    h5::File file = h5::File::Open(dir_.File("alone/model.h5"), h5::File::Access::kReadWrite);
    file.SetAttribute("schema_version", static_cast<std::int64_t>(99));
  }
  EXPECT_EQ(Run("report fit alone/model.h5 fit -o newer", &output), 1) << output;
  EXPECT_THAT(output, HasSubstr("newer"));
  EXPECT_FALSE(fs::exists(dir_.File("newer/index.html")));
}

}  // namespace
}  // namespace brushlab
