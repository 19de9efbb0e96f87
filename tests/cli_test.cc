// The brushlab program as a user runs it: exit codes, one-line errors, help
// with examples, and files never damaged by bad input.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "datasets/h5.h"
#include "datasets/provenance.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::brushlab::test::TempDir;

using Result = test::CommandResult;

class Cli : public ::testing::Test {
 protected:
  Result Run(const std::string& args, int timeout_s = 120) {
    return test::RunIn(dir_.path(), BRUSHLAB_EXE, args, timeout_s);
  }

  void ExpectOneLineError(const Result& r, const std::string& text) { test::ExpectOneLineError(r, text); }

  TempDir dir_;
};

TEST_F(Cli, Version) {
  const Result r = Run("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out.rfind("brushlab ", 0), 0u) << r.out;
}

TEST_F(Cli, EveryCommandHasHelpWithAnExample) {
  for (const char* command : {"", "session new", "dataset info", "dataset validate",
                              "dataset schema", "demo", "acquire export", "acquire run",
                              "robot sim"}) {
    const Result r = Run(std::string(command) + " --help");
    EXPECT_EQ(r.code, 0) << command;
    EXPECT_NE(r.out.find("Example"), std::string::npos) << command << ":\n" << r.out;
  }
}

// The closed loop refines as `plan refine` does, so it takes every one of
// its refinement options: a value the user can give one must reach the other.
TEST_F(Cli, TheClosedLoopTakesEveryRefinementOption) {
  auto long_options = [](const std::string& help) {
    std::set<std::string> names;
    std::istringstream lines(help);
    for (std::string line; std::getline(lines, line);) {
      std::istringstream words(line);
      std::string word;
      words >> word;
      if (word.rfind("--", 0) == 0 && word != "--help") names.insert(word.substr(0, word.find(',')));
    }
    return names;
  };
  const Result refine = Run("plan refine --help");
  const Result loop = Run("assess loop --help");
  ASSERT_EQ(refine.code, 0) << refine.err;
  ASSERT_EQ(loop.code, 0) << loop.err;
  const std::set<std::string> loop_options = long_options(loop.out);
  // plan refine's own file options, which the loop makes itself.
  const std::set<std::string> file_options = {"--model", "--output", "--force", "--assessed"};
  int refinement_options = 0;
  for (const std::string& name : long_options(refine.out)) {
    if (file_options.count(name) != 0) continue;
    ++refinement_options;
    EXPECT_EQ(loop_options.count(name), 1u) << name << " is missing from assess loop:\n" << loop.out;
  }
  EXPECT_GE(refinement_options, 10) << refine.out;
}

// The benchmark's close-ups go to a folder it makes; one it cannot make is
// an error before any photo is rendered, not photos counted as unfound.
TEST_F(Cli, TheBenchmarksCloseUpsFolderIsMadeOrRefused) {
  std::ofstream(dir_.path() / "a-file") << "not a folder\n";
  const Result refused = Run("calibrate benchmark --scenario default --sheets 1 --dump a-file/close-ups");
  ExpectOneLineError(refused, "--dump a-file/close-ups: cannot make the folder");
  const Result made = Run("calibrate benchmark --scenario default --sheets 1 --dump new/close-ups", 600);
  ASSERT_EQ(made.code, 0) << made.err;
  int pictures = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path() / "new" / "close-ups")) {
    pictures += entry.path().extension() == ".png" ? 1 : 0;
  }
  EXPECT_GT(pictures, 0);
}

TEST_F(Cli, WrongUsageExitsWithTwo) {
  EXPECT_EQ(Run("").code, 2);
  EXPECT_EQ(Run("frobnicate").code, 2);
  EXPECT_EQ(Run("session new").code, 2);  // FILE missing
  EXPECT_EQ(Run("session new s.h5 --no-such-flag").code, 2);
  EXPECT_EQ(Run("session new s.h5 --dwell-s abc").code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir_.File("s.h5")));
}

TEST_F(Cli, NewInfoValidateOnTheDefaultGrid) {
  Result r = Run("session new s.h5 --operator Lam --brush 'wolf hair' --paper xuan --ink sumi");
  ASSERT_EQ(r.code, 0) << r.err;
  // The default layout adds registration marks to the grid's 150 strokes;
  // the counts printed are those of the file's /plan/strokes.
  const Plan plan = ReadPlan(OpenSessionFile(dir_.File("s.h5")));
  const std::size_t marks = plan.strokes.size() - plan.grid.size();
  EXPECT_EQ(plan.grid.size(), 150u);
  EXPECT_GT(marks, 0u);
  for (const PlannedStroke& s : plan.strokes) {
    EXPECT_EQ(s.role == StrokeRole::kRegistration, s.stroke >= 150) << "stroke " << s.stroke;
  }
  EXPECT_NE(r.out.find(std::to_string(plan.strokes.size()) + " planned on 3 sheets"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("150 grid strokes, " + std::to_string(marks) + " registration marks"), std::string::npos)
      << r.out;
  r = Run("dataset info s.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* text : {"Lam", "wolf hair", "xuan", "sumi", "10 (5..50 deg) inclinations",
                           "15 (1..15 mm) pressures = 150", "auto footprints   not extracted",
                           "0 of 3 sheets", "sha256"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << " in\n" << r.out;
  }
  r = Run("dataset validate s.h5");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("valid (0 errors, 0 warnings)"), std::string::npos) << r.out;
  // A plan without marks, as sessions planned before them: said once.
  r = Run("session new none.h5 --registration-marks 0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadPlan(OpenSessionFile(dir_.File("none.h5"))).strokes.size(), 150u);
  EXPECT_NE(r.out.find("150 planned on 3 sheets"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("registration marks"), r.out.rfind("registration marks")) << r.out;
  EXPECT_NE(r.out.find(": no registration marks\n"), std::string::npos) << r.out;
}

TEST_F(Cli, OtherGridsAndLayoutFiles) {
  Result r = Run("session new g.h5 --inclinations-deg 10,20 --pressures-mm 2:10:2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("= 10\n"), std::string::npos) << r.out;
  std::ofstream(dir_.File("a4.toml"))
      << "# an A4 layout\nsheet-width-mm = 297\nsheet_height_mm = 210\npressures-mm = \"1:5:1\"\n";
  r = Run("session new a4.h5 --layout a4.toml --pressures-mm 1,2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(297 x 210 mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 (1..2 mm) pressures"), std::string::npos) << "command line wins";
  std::ofstream(dir_.File("typo.toml")) << "sheet-widht-mm = 297\n";
  ExpectOneLineError(Run("session new t.h5 --layout typo.toml"), "unknown option 'sheet-widht-mm'");
  ExpectOneLineError(Run("session new t.h5 --layout none.toml"), "none.toml");
}

TEST_F(Cli, LayoutThatDoesNotFit) {
  const Result r = Run("session new s.h5 --sheet-height-mm 100");
  ExpectOneLineError(r, "mm short");
  EXPECT_FALSE(std::filesystem::exists(dir_.File("s.h5")));
}

TEST_F(Cli, ExistingFileIsNeverOverwritten) {
  ASSERT_EQ(Run("session new s.h5").code, 0);
  const auto before = ReadFileBytes(dir_.File("s.h5"));
  ExpectOneLineError(Run("session new s.h5 --operator other"), "exists already");
  EXPECT_EQ(ReadFileBytes(dir_.File("s.h5")), before);
}

TEST_F(Cli, AFullDiskGetsOneClearLineAndLeavesNoFile) {
  // A file size limit of 4 KB stands for a full disk: a write beyond it
  // fails (EFBIG) as it does with ENOSPC, SIGXFSZ ignored so that the write
  // returns the error. The new session (44 KB) fails when HDF5 flushes it,
  // and its close then fails too; before, HDF5's own cleanup at exit
  // crashed on that file after the error was printed (exit status 139).
  const std::string limited =
      std::string("sh -c 'trap \"\" XFSZ; ulimit -f 8; exec \"$0\" \"$@\"' ") + BRUSHLAB_EXE;
  const Result r = test::RunIn(dir_.path(), limited, "session new s.h5");
  ExpectOneLineError(r, "cannot write s.h5");
  EXPECT_FALSE(std::filesystem::exists(dir_.File("s.h5")));
  // Without the limit the same command makes the session.
  EXPECT_EQ(Run("session new s.h5").code, 0);
}

TEST_F(Cli, CalibratingADamagedSessionGetsOneLine) {
  // calibrate opens the session's writer on a thread of its own while the
  // photo is read: HDF5's own diagnostics must stay silent there too.
  ASSERT_EQ(Run("session new whole.h5").code, 0);
  const std::vector<std::uint8_t> bytes = ReadFileBytes(dir_.File("whole.h5"));
  std::ofstream(dir_.File("half.h5"), std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size() / 2));
  std::ofstream(dir_.File("photo.jpg")) << "not a photo";
  ExpectOneLineError(Run("calibrate half.h5 --sheet 0 --image photo.jpg"), "half.h5");
}

TEST_F(Cli, BadInputGetsOneClearLine) {
  std::ofstream(dir_.File("text.h5")) << "plain text";
  {
    h5::File plain = h5::File::Create(dir_.File("plain.h5"));
    plain.Write<double>("x", {1}, {1.0}, "1");
    plain.Close();
  }
  ASSERT_EQ(Run("session new s.h5").code, 0);
  const auto bytes = ReadFileBytes(dir_.File("s.h5"));
  std::ofstream(dir_.File("cut.h5"), std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size() / 3));
  std::filesystem::copy_file(dir_.File("s.h5"), dir_.File("future.h5"));
  {
    h5::File future = h5::File::Open(dir_.File("future.h5"), h5::File::Access::kReadWrite);
    future.SetAttribute("schema_version", 99);
    future.Close();
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"missing.h5", "no such file"},
      {"text.h5", "not an HDF5 file"},
      {"cut.h5", "truncated or damaged"},
      {"plain.h5", "not a brushlab file"},
      {"future.h5", "written by a newer brushlab: schema_version 99 > 1"},
      {".", "is a folder"},
  };
  for (const auto& [file, message] : cases) {
    SCOPED_TRACE(file);
    const auto before = std::filesystem::exists(dir_.File(file)) &&
                                !std::filesystem::is_directory(dir_.File(file))
                            ? ReadFileBytes(dir_.File(file))
                            : std::vector<std::uint8_t>();
    ExpectOneLineError(Run("dataset info " + file), message);
    const Result v = Run("dataset validate " + file);
    EXPECT_EQ(v.code, 1);
    EXPECT_NE(v.out.find(message), std::string::npos) << v.out;
    if (!before.empty()) {
      EXPECT_EQ(ReadFileBytes(dir_.File(file)), before);
    }
  }
}

TEST_F(Cli, ValidateListsEveryFileAndFailsIfAnyFails) {
  ASSERT_EQ(Run("session new a.h5").code, 0);
  ASSERT_EQ(Run("session new b.h5").code, 0);
  std::ofstream(dir_.File("bad.h5")) << "x";
  Result r = Run("dataset validate a.h5 b.h5");
  EXPECT_EQ(r.code, 0);
  r = Run("dataset validate a.h5 bad.h5 b.h5");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("a.h5: brushlab.session v1, valid"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("b.h5: brushlab.session v1, valid"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad.h5: not readable"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("1 of 3 files failed validation"), std::string::npos) << r.err;
}

TEST_F(Cli, AcquireExportWritesTheProgramOnce) {
  ASSERT_EQ(Run("session new s.h5 --inclinations-deg 10,20 --pressures-mm 2,4").code, 0);
  Result r = Run("acquire export s.h5 -o grid.ngc --waypoints grid.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string program = test::ReadFileText(dir_.File("grid.ngc"));
  EXPECT_NE(program.find("G21"), std::string::npos);
  for (int n = 0; n < 4; ++n) {
    EXPECT_NE(program.find("(stroke " + std::to_string(n) + ":"), std::string::npos) << n;
  }
  const std::string csv = test::ReadFileText(dir_.File("grid.csv"));
  EXPECT_EQ(csv.rfind("index,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg", 0), 0u) << csv.substr(0, 80);
  // Existing outputs are kept unless --force.
  ExpectOneLineError(Run("acquire export s.h5 -o grid.ngc"), "grid.ngc");
  EXPECT_EQ(test::ReadFileText(dir_.File("grid.ngc")), program);
  EXPECT_EQ(Run("acquire export s.h5 -o grid.ngc --force").code, 0);
  ExpectOneLineError(Run("acquire export missing.h5 -o x.ngc"), "no such file");
}

TEST_F(Cli, AcquireRunBadInput) {
  ExpectOneLineError(Run("acquire run missing.h5 --robot tcp://127.0.0.1:1"), "no such file");
  ASSERT_EQ(Run("session new s.h5 --inclinations-deg 10 --pressures-mm 2").code, 0);
  ExpectOneLineError(Run("acquire run s.h5 --robot tcp://127.0.0.1:1"), "cannot connect");
  ExpectOneLineError(Run("acquire run s.h5 --robot robot.local"), "is not tcp://HOST:PORT");
  EXPECT_EQ(Run("acquire run s.h5").code, 2);  // --robot is required
  // The failed connection is on record; the session still validates.
  const Result info = Run("dataset info s.h5");
  // Of every row of the plan: its one grid stroke and its registration marks.
  const std::size_t rows = ReadPlan(OpenSessionFile(dir_.File("s.h5"))).strokes.size();
  EXPECT_NE(info.out.find("0 of " + std::to_string(rows) + " strokes completed"), std::string::npos) << info.out;
  EXPECT_EQ(Run("dataset validate s.h5").code, 0);
  ExpectOneLineError(Run("robot sim --listen nowhere"), "is not HOST:PORT");
}

TEST_F(Cli, SchemaCommandPrintsTheDocument) {
  const Result r = Run("dataset schema");
  EXPECT_EQ(r.code, 0);
  const char* source = std::getenv("BRUSHLAB_SOURCE_DIR");
  ASSERT_NE(source, nullptr);
  EXPECT_EQ(r.out, test::ReadFileText(std::string(source) + "/docs/schema.md"));
}

TEST_F(Cli, DemoMakesAValidSession) {
  const std::string demo = "demo --out out --width-px 900 --height-px 600";
  // The whole pipeline: a bound for a hang, not for speed, on a loaded machine.
  constexpr int kDemoTimeoutS = 600;
  const Result r = Run(demo, kDemoTimeoutS);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir_.File("out/demo-session.h5")));
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(std::filesystem::exists(dir_.File("out/photos/sheet-" + std::to_string(k) + ".jpg")));
  }
  EXPECT_TRUE(std::filesystem::exists(dir_.File("out/photos/truth.csv")));
  // Every row of the plan is drawn: the grid's strokes and the marks.
  const std::string rows =
      std::to_string(ReadPlan(OpenSessionFile(dir_.File("out/demo-session.h5"))).strokes.size());
  EXPECT_NE(r.out.find(rows + " of " + rows + " strokes completed in 1 run"), std::string::npos) << r.out;
  // The footprints counted are the grid's.
  EXPECT_NE(r.out.find(" of 150 found, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("valid (0 errors"), std::string::npos) << r.out;
  // The model fitted from the session's footprints, and its fit report.
  EXPECT_TRUE(std::filesystem::exists(dir_.File("out/demo-model.h5"))) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir_.File("out/fit-report/index.html"))) << r.out;
  EXPECT_NE(r.out.find("fit report: out/fit-report/index.html"), std::string::npos) << r.out;
  // Running it again replaces its own output.
  EXPECT_EQ(Run(demo, kDemoTimeoutS).code, 0);
}

}  // namespace
}  // namespace brushlab
