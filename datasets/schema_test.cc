#include "datasets/schema.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/provenance.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::brushlab::test::TempDir;

Plan TinyPlan() {
  Plan plan;
  plan.grid.inclinations_deg = {5, 10};
  plan.grid.pressures_mm = {1, 2};
  for (int n = 0; n < 4; ++n) {
    plan.strokes.push_back({n, plan.grid.inclinations_deg[n / 2], plan.grid.pressures_mm[n % 2],
                            0, 20.0 * (n + 1), 100.0, 90.0, 50.0});
  }
  SheetPlan sheet;
  sheet.width_mm = 420;
  sheet.height_mm = 297;
  sheet.markers = {{0, 20, 20, 20}, {1, 400, 20, 20}, {2, 20, 277, 20}};
  plan.sheets.push_back(sheet);
  plan.layout = {{"stroke_length_mm", 50.0}};
  return plan;
}

class SchemaValidation : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.File("s.h5");
    CreateSessionFile(path_, {}, TinyPlan());
    AutoFootprints f;
    f.vertices_mm.assign(4 * 16, 1.0);
    f.quality.assign(4, 0.5);
    f.flags.assign(4, 0);
    f.flag_names = {"low_contrast"};
    SessionWriter(path_).Commit([&](h5::File& file) { WriteAutoFootprints(file, f); });
  }

  // Changes the file behind brushlab's back; by default the content hash is
  // brought up to date, so that only the intended problem remains.
  void Corrupt(const std::function<void(h5::File&)>& change, bool rehash = true) {
    h5::File file = h5::File::Open(path_, h5::File::Access::kReadWrite);
    change(file);
    if (rehash) file.SetAttribute("content_sha256", ComputeContentHash(file));
    file.Close();
  }

  // The report must be invalid with an error at `path` whose message holds
  // `text`.
  void ExpectError(const std::string& path, const std::string& text) {
    const ValidationReport report = ValidateFile(path_);
    EXPECT_FALSE(report.IsValid());
    bool found = false;
    std::string all;
    for (const ValidationIssue& issue : report.issues) {
      all += issue.ToString() + "\n";
      found |= issue.severity == ValidationIssue::Severity::kError && issue.path == path &&
               issue.message.find(text) != std::string::npos;
    }
    EXPECT_TRUE(found) << "wanted an error at " << path << " containing '" << text
                       << "', got:\n"
                       << all;
  }

  TempDir dir_;
  std::string path_;
};

TEST_F(SchemaValidation, ValidFileHasNoIssues) {
  const ValidationReport report = ValidateFile(path_);
  EXPECT_TRUE(report.readable);
  EXPECT_TRUE(report.IsValid());
  EXPECT_TRUE(report.issues.empty()) << report.issues.front().ToString();
  EXPECT_EQ(report.schema_version, kSessionSchemaVersion);
}

TEST_F(SchemaValidation, MissingDataset) {
  Corrupt([](h5::File& f) { f.Remove("/plan/strokes"); });
  ExpectError("/plan/strokes", "missing dataset");
}

TEST_F(SchemaValidation, MissingGroup) {
  Corrupt([](h5::File& f) { f.Remove("/plan/grid"); });
  ExpectError("/plan/grid", "missing group");
}

TEST_F(SchemaValidation, WrongUnits) {
  Corrupt([](h5::File& f) { f.OpenDataset("/plan/grid/pressures_mm").SetAttribute("units", "cm"); });
  ExpectError("/plan/grid/pressures_mm", "units are 'cm', expected 'mm'");
}

TEST_F(SchemaValidation, MissingUnits) {
  Corrupt([](h5::File& f) { f.OpenDataset("/footprints/auto/quality").DeleteAttribute("units"); });
  ExpectError("/footprints/auto/quality", "missing attribute 'units'");
}

TEST_F(SchemaValidation, WrongShape) {
  Corrupt([](h5::File& f) {
    f.Write<double>("/footprints/auto/vertices", {4, 8, 3}, std::vector<double>(96, 0.0), "mm");
  });
  ExpectError("/footprints/auto/vertices", "dimension 2 is 3, expected 2");
}

TEST_F(SchemaValidation, SizesDisagreeWithTheNumberOfStrokes) {
  Corrupt([](h5::File& f) {
    f.Write<double>("/footprints/auto/quality", {5}, std::vector<double>(5, 0.0), "1");
  });
  ExpectError("/footprints/auto/quality", "N = 4");
}

TEST_F(SchemaValidation, WrongType) {
  Corrupt([](h5::File& f) {
    f.Remove("/plan/grid/inclinations_deg");
    f.WriteStrings("/plan/grid/inclinations_deg", {"5", "10"});
  });
  ExpectError("/plan/grid/inclinations_deg", "expected float64");
}

TEST_F(SchemaValidation, MissingRootAttribute) {
  Corrupt([](h5::File& f) { f.DeleteAttribute("session_id"); });
  ExpectError("/", "missing attribute 'session_id'");
}

TEST_F(SchemaValidation, MissingTableField) {
  Corrupt([](h5::File& f) {
    h5::Table t = f.OpenDataset("/plan/strokes").ReadTable();
    h5::Table without;
    for (const h5::Column& c : t.columns()) {
      if (c.name == "direction_deg") continue;
      std::visit(
          [&](const auto& v) {
            using V = typename std::decay_t<decltype(v)>::value_type;
            if constexpr (std::is_same_v<V, std::string>) without.Add(c.name, v);
            else without.Add(c.name, v, c.units);
          },
          c.values);
    }
    f.WriteTable("/plan/strokes", without);
  });
  ExpectError("/plan/strokes", "missing field 'direction_deg'");
}

TEST_F(SchemaValidation, WrongFieldUnits) {
  Corrupt([](h5::File& f) {
    const h5::Dataset d = f.OpenDataset("/plan/strokes");
    std::vector<std::string> units = d.GetStringsAttribute("units");
    units[2] = "cm";  // pressure_mm
    d.SetAttribute("units", units);
  });
  ExpectError("/plan/strokes", "field 'pressure_mm' has units 'cm', expected 'mm'");
}

TEST_F(SchemaValidation, NewerSchemaVersionIsRefused) {
  Corrupt([](h5::File& f) { f.SetAttribute("schema_version", kSessionSchemaVersion + 1); });
  const ValidationReport report = ValidateFile(path_);
  EXPECT_FALSE(report.readable);
  ExpectError("/", "written by a newer brushlab: schema_version 2 > 1");
  EXPECT_THROW(OpenSessionFile(path_), Error);
}

TEST_F(SchemaValidation, OtherSchemaIsRefused) {
  Corrupt([](h5::File& f) { f.SetAttribute("schema", "someone.else"); });
  ExpectError("/", "schema is 'someone.else', not a brushlab file");
}

TEST_F(SchemaValidation, PlainHdf5FileIsRefused) {
  Corrupt([](h5::File& f) { f.DeleteAttribute("schema"); });
  ExpectError("/", "no root attribute 'schema'");
}

TEST_F(SchemaValidation, DataChangedOutsideBrushlab) {
  Corrupt(
      [](h5::File& f) {
        f.Write<double>("/footprints/auto/quality", {4}, {0.5, 0.5, 0.9, 0.5}, "1");
      },
      /*rehash=*/false);
  ExpectError("/", "content_sha256 does not match");
}

TEST_F(SchemaValidation, UnnumberedSheet) {
  Corrupt([](h5::File& f) { f.CreateGroup("/plan/sheets/extra"); });
  ExpectError("/plan/sheets/extra", "expected a numbered child");
}

TEST_F(SchemaValidation, StrokeOnMissingSheet) {
  Corrupt([](h5::File& f) { f.Remove("/plan/sheets/0"); });
  ExpectError("/plan/strokes", "on sheet 0, which /plan/sheets lacks");
}

TEST_F(SchemaValidation, UnknownObjectsAreWarningsOnly) {
  Corrupt([](h5::File& f) { f.Write<double>("/other_tool/x", {1}, {1.0}, "1"); });
  const ValidationReport report = ValidateFile(path_);
  EXPECT_TRUE(report.IsValid());
  ASSERT_EQ(report.NumWarnings(), 2);  // the group and its dataset
  EXPECT_EQ(report.issues[0].severity, ValidationIssue::Severity::kWarning);
}

TEST_F(SchemaValidation, FindsEveryProblemNotJustTheFirst) {
  Corrupt([](h5::File& f) {
    f.OpenDataset("/plan/grid/pressures_mm").SetAttribute("units", "cm");
    f.DeleteAttribute("operator");
    f.Remove("/footprints/auto/flags");
  });
  EXPECT_GE(ValidateFile(path_).NumErrors(), 3);
}

TEST_F(SchemaValidation, TruncatedFile) {
  const auto bytes = ReadFileBytes(path_);
  {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size() / 2));
  }
  const ValidationReport report = ValidateFile(path_);
  EXPECT_FALSE(report.readable);
  ExpectError("/", "truncated or damaged");
}

TEST(SchemaFiles, MissingAndNonHdf5Files) {
  TempDir dir;
  ValidationReport missing = ValidateFile(dir.File("none.h5"));
  EXPECT_FALSE(missing.readable);
  ASSERT_EQ(missing.issues.size(), 1u);
  EXPECT_NE(missing.issues[0].message.find("no such file"), std::string::npos);

  std::ofstream(dir.File("text.h5")) << "not hdf5 at all";
  ValidationReport text = ValidateFile(dir.File("text.h5"));
  EXPECT_FALSE(text.readable);
  EXPECT_NE(text.issues[0].message.find("not an HDF5 file"), std::string::npos);

  std::ofstream(dir.File("empty.h5"));
  EXPECT_FALSE(ValidateFile(dir.File("empty.h5")).readable);

  ValidationReport folder = ValidateFile(dir.path().string());
  EXPECT_NE(folder.issues[0].message.find("is a folder"), std::string::npos);
}

// The schema document in the repository is the one the code generates.
TEST(SchemaDocument, MatchesDocsSchemaMd) {
  const char* source = std::getenv("BRUSHLAB_SOURCE_DIR");
  ASSERT_NE(source, nullptr) << "run through ctest (BRUSHLAB_SOURCE_DIR)";
  const std::string path = std::string(source) + "/docs/schema.md";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(text.str() == SchemaDocument())
      << "docs/schema.md is out of date: run `brushlab dataset schema > docs/schema.md`";
}

// Every documented name appears in the schema table and the other way round
// for the names docs/design.md fixes.
TEST(SchemaDocument, HoldsTheNamesOtherToolsRelyOn) {
  const std::string doc = SchemaDocument();
  for (const char* name :
       {"/plan/strokes", "inclination_deg", "pressure_mm", "`sheet`", "x_mm", "y_mm",
        "direction_deg", "/plan/sheets/<k>/markers", "dictionary", "width_mm", "height_mm",
        "/footprints/auto/vertices", "/footprints/auto/quality", "/footprints/auto/flags",
        "/footprints/final/vertices", "/footprints/final/source", "/model/coefficients",
        "order_d", "order_theta"}) {
    EXPECT_NE(doc.find(name), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace brushlab
