// Files as users keep them, with brushlab run as a user runs it: a link to a
// session stays a link and the file keeps its mode; special files are
// refused, not waited on; a file changed outside brushlab is refused by its
// writers and by fit unless accepted knowingly (and then recorded); work
// that changes nothing writes nothing; saved review edits not yet folded in
// are seen by readers and folded in by fit; the messages say what is wrong
// in one line; --force never replaces another kind of file.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "acquisition/virtual/sheet_renderer.h"
#include "calibration/corrections.h"
#include "datasets/brushlab_file.h"
#include "datasets/h5.h"
#include "datasets/model_file.h"
#include "datasets/session.h"
#include "datasets/session_journal.h"
#include "tests/calibrated_session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

using Result = test::CommandResult;

struct FileIdentity {
  ino_t inode = 0;
  timespec modified{};
  mode_t mode = 0;
};

FileIdentity Identity(const std::string& path) {
  struct stat s {};
  EXPECT_EQ(::stat(path.c_str(), &s), 0) << path;
  return {s.st_ino, s.st_mtim, s.st_mode};
}

bool SameVersion(const FileIdentity& a, const FileIdentity& b) {
  return a.inode == b.inode && a.modified.tv_sec == b.modified.tv_sec && a.modified.tv_nsec == b.modified.tv_nsec;
}

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    session_ = dir_.File("s.h5");
    fs::copy_file(test::SharedCalibratedSession(), session_);
    fs::create_directories(dir_.File("photos"));
    fs::copy_file(fs::path(test::SharedCalibratedSession()).parent_path() / "sheet-0.jpg", dir_.File("photos/sheet-0.jpg"));
  }

  Result Run(const std::string& args) { return test::RunIn(dir_.path(), BRUSHLAB_EXE, args); }

  void ExpectOneLineError(const Result& r, const std::string& text) { test::ExpectOneLineError(r, text); }

  void WriteCsv(const std::string& name, const std::string& text) { std::ofstream(dir_.File(name)) << text; }

  std::vector<CorrectionRecord> Log(const std::string& path) { return ReadCorrectionLog(OpenSessionFile(path)); }

  // Changes the session's data as another program would, leaving its stored
  // content hash as it was.
  void EditOutsideBrushlab() {
    h5::File file = h5::File::Open(session_, h5::File::Access::kReadWrite);
    const std::vector<double> quality = file.OpenDataset("/footprints/auto/quality").Read<double>();
    file.Remove("/footprints/auto/quality");
    std::vector<double> changed = quality;
    for (double& q : changed) q = 0.5;
    file.OpenGroup("/footprints/auto").Write<double>("quality", {changed.size()}, changed, "1");
    file.Close();
  }

  test::TempDir dir_;
  std::string session_;
};

TEST_F(Files, ALinkToASessionStaysALinkAndTheFileKeepsItsMode) {
  fs::create_directories(dir_.File("archive"));
  const std::string real = dir_.File("archive/real.h5");
  fs::rename(session_, real);
  ASSERT_EQ(::chmod(real.c_str(), 0600), 0);
  fs::create_symlink("archive/real.h5", dir_.File("link.h5"));
  WriteCsv("reject.csv", "stroke,vertex,u_mm,v_mm,note\n0,0,,,ink blot\n");
  const Result r = Run("correct link.h5 --apply reject.csv");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::is_symlink(dir_.File("link.h5")));
  EXPECT_EQ(fs::read_symlink(dir_.File("link.h5")), "archive/real.h5");
  ASSERT_EQ(Log(real).size(), 1u);
  EXPECT_EQ(Log(real)[0].note, "ink blot");
  EXPECT_EQ(Identity(real).mode & 07777, 0600u);
  // The lock and no leftovers are beside the file itself.
  EXPECT_TRUE(fs::exists(dir_.File("archive/.real.h5.lock")));
  for (const auto& entry : fs::directory_iterator(dir_.path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  }
  EXPECT_EQ(Run("dataset validate link.h5").code, 0);
}

TEST_F(Files, ANamedPipeIsRefusedNotWaitedOn) {
  ASSERT_EQ(::mkfifo(dir_.File("pipe.h5").c_str(), 0600), 0);
  ExpectOneLineError(Run("dataset info pipe.h5"), "named pipe");
  const Result r = Run("dataset validate pipe.h5");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("named pipe"), std::string::npos) << r.out;
  ExpectOneLineError(Run("calibrate s.h5 --sheet 0 --image pipe.h5"), "not a regular file");
}

TEST_F(Files, AFileChangedOutsideBrushlabIsRefusedUnlessAcceptedKnowingly) {
  EditOutsideBrushlab();
  std::string stale;
  {
    const h5::File file = OpenSessionFile(session_);
    stale = file.GetStringAttribute("content_sha256");
    ASSERT_NE(stale, ComputeContentHash(file));
  }
  const FileIdentity before = Identity(session_);
  WriteCsv("reject.csv", "stroke,vertex,u_mm,v_mm,note\n0,0,,,ink blot\n");
  ExpectOneLineError(Run("correct s.h5 --apply reject.csv"), "--accept-changed");
  ExpectOneLineError(Run("calibrate s.h5 --all photos"), "content_sha256");
  ExpectOneLineError(Run("fit s.h5 -o m.h5 --order 1,1"), "--accept-changed");
  EXPECT_FALSE(fs::exists(dir_.File("m.h5")));
  EXPECT_TRUE(SameVersion(Identity(session_), before));

  // Accepted: the model names the data it was fitted on, and says so.
  Result r = Run("fit s.h5 -o m.h5 --order 1,1 --accept-changed");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  {
    const ModelFileData model = ReadModelFile(dir_.File("m.h5"));
    const h5::File file = OpenSessionFile(session_);
    ASSERT_EQ(model.training.size(), 1u);
    EXPECT_EQ(model.training[0].content_sha256, ComputeContentHash(file));
    EXPECT_NE(model.changed_content_accepted.find(stale), std::string::npos) << model.changed_content_accepted;
  }
  EXPECT_NE(Run("model show m.h5").out.find("changed outside brushlab"), std::string::npos);
  // A writer told to accept it records it, and the file is whole again.
  r = Run("correct s.h5 --apply reject.csv --accept-changed");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  {
    const h5::File file = OpenSessionFile(session_);
    ASSERT_TRUE(file.HasAttribute(kChangedContentAttribute));
    EXPECT_NE(file.GetStringAttribute(kChangedContentAttribute).find(stale), std::string::npos);
    EXPECT_EQ(file.GetStringAttribute("content_sha256"), ComputeContentHash(file));
  }
  EXPECT_EQ(Log(session_).size(), 1u);
  r = Run("dataset validate s.h5");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

TEST_F(Files, WorkThatChangesNothingWritesNothing) {
  WriteCsv("none.csv", "stroke,vertex,u_mm,v_mm,note\n");
  FileIdentity before = Identity(session_);
  Result r = Run("correct s.h5 --apply none.csv");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("nothing changed"), std::string::npos) << r.out;
  EXPECT_TRUE(SameVersion(Identity(session_), before));

  // The same photos twice: each photo is stored once, and the second run
  // leaves the file as it was.
  r = Run("calibrate s.h5 --all photos");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  before = Identity(session_);
  const auto size = fs::file_size(session_);
  r = Run("calibrate s.h5 --all photos");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("left as it was"), std::string::npos) << r.out;
  EXPECT_TRUE(SameVersion(Identity(session_), before));
  EXPECT_EQ(fs::file_size(session_), size);
  const h5::File file = OpenSessionFile(session_);
  EXPECT_EQ(ReadRawPhotoIndex(file).size(), 1u);
}

TEST_F(Files, CalibrateAllSaysWhichSheetsWereCalibrated) {
  // The session has one sheet: a photo of sheet 1 fails after sheet 0 is in.
  std::ofstream(dir_.File("photos/sheet-1.png")) << "not a photo";
  const Result r = Run("calibrate s.h5 --all photos");
  ExpectOneLineError(r, "sheet 0 was calibrated and saved; sheet 1 was not");
  // A missing photo is found before any work.
  const Result missing = Run("calibrate s.h5 --sheet 0 --image photos/none.jpg");
  ExpectOneLineError(missing, "no sheet was calibrated");
}

TEST_F(Files, ReadersSeeSavedEditsNotFoldedInAndFitFoldsThemFirst) {
  std::size_t used_before = 0;
  int stroke = -1;
  {
    const h5::File file = OpenSessionFile(session_);
    const std::vector<FootprintSource> sources = ReadFinalFootprints(file)->source;
    // The model is fitted from the grid's footprints, not the plan's
    // registration marks.
    const Plan plan = ReadPlan(file);
    for (std::size_t s = 0; s < sources.size(); ++s) {
      if (sources[s] != FootprintSource::kAuto || plan.strokes[s].role != StrokeRole::kGrid) continue;
      ++used_before;
      if (stroke < 0) stroke = static_cast<int>(s);
    }
  }
  ASSERT_GE(used_before, 3u);
  // As a review server killed with kill -9: an edit journaled, never folded.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int status = 1;
    try {
      SessionWriter writer(session_);
      CorrectionRecord reject;
      reject.stroke = stroke;
      reject.vertex = kCodeReject;
      reject.old_u_mm = reject.old_v_mm = reject.new_u_mm = reject.new_v_mm = std::nan("");
      reject.operator_name = "operator";
      reject.time_utc = "2026-01-01T00:00:00Z";
      reject.note = "ink blot";
      JournalCorrectionRecords(writer, {reject});
      ::_exit(0);  // before the writer's destructor could fold it in
    } catch (...) {
    }
    ::_exit(status);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  ASSERT_TRUE(Log(session_).empty());

  Result r = Run("dataset info s.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1 saved review edit in"), std::string::npos) << r.out;
  r = Run("dataset validate s.h5");
  EXPECT_NE(r.out.find("not folded into the file"), std::string::npos) << r.out;
  r = Run("fit s.h5 -o m.h5 --order 1,0");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("folded in from its journal"), std::string::npos) << r.out;
  ASSERT_EQ(Log(session_).size(), 1u);
  // Fitted with the edit: the rejected footprint is not in the model.
  const ModelFileData model = ReadModelFile(dir_.File("m.h5"));
  EXPECT_EQ(model.footprints, static_cast<std::int64_t>(used_before - 1));
  r = Run("dataset validate s.h5");
  EXPECT_EQ(r.out.find("not folded"), std::string::npos) << r.out;
}

TEST_F(Files, MessagesSayWhatIsWrongInOneLine) {
  // A spreadsheet's byte-order mark is no part of the header.
  WriteCsv("bom.csv", "\xEF\xBB\xBFstroke,vertex,u_mm,v_mm,note\n0,0,,,ink blot\n");
  Result r = Run("correct s.h5 --apply bom.csv");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(Log(session_).size(), 1u);
  // A stroke number beyond any integer is named as given.
  WriteCsv("huge.csv", "stroke,vertex,u_mm,v_mm,note\n1e10,0,,,x\n");
  r = Run("correct s.h5 --apply huge.csv");
  ExpectOneLineError(r, "stroke '1e10'");
  EXPECT_EQ(r.err.find("-2147483648"), std::string::npos) << r.err;
  // A folder given as a photo.
  r = Run("calibrate s.h5 --sheet 0 --image photos");
  ExpectOneLineError(r, "is a folder");
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  // A damaged PNG: brushlab's line only (libpng has its own to print).
  Image8 gray = AllocateImage(120, 160, 1);
  for (std::size_t i = 0; i < gray.pixels.size(); ++i) gray.pixels[i] = static_cast<std::uint8_t>(i * 7919 % 251);
  std::vector<std::uint8_t> png = EncodePhoto(gray, PhotoFormat::kPng);
  const std::string bytes(png.begin(), png.end());
  const std::size_t idat = bytes.find("IDAT");
  ASSERT_NE(idat, std::string::npos);
  png[idat + 4 + 40] ^= 0x5a;
  std::ofstream(dir_.File("damaged.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  ExpectOneLineError(Run("calibrate s.h5 --sheet 0 --image damaged.png"), "the PNG is damaged");
  // A command that does not exist is wrong usage, even with --help.
  r = Run("nosuchcommand --help");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("nosuchcommand"), std::string::npos) << r.err;
}

TEST_F(Files, ForceNeverReplacesAnotherKindOfFile) {
  fs::copy_file(session_, dir_.File("other.h5"));
  const FileIdentity before = Identity(dir_.File("other.h5"));
  ExpectOneLineError(Run("fit s.h5 -o other.h5 --order 1,1 --force"), "is a brushlab.session file");
  std::ofstream(dir_.File("notes.txt")) << "my notes";
  ExpectOneLineError(Run("fit s.h5 -o notes.txt --order 1,1 --force"), "not a brushlab file");
  ASSERT_EQ(Run("fit s.h5 -o m.h5 --order 1,1").code, 0);
  ExpectOneLineError(Run("plan 永 --model m.h5 -o other.h5 --force"), "is a brushlab.session file");
  ExpectOneLineError(Run("plan 永 --model m.h5 -o m.h5 --force"), "is a brushlab.model file");
  EXPECT_TRUE(SameVersion(Identity(dir_.File("other.h5")), before));
  EXPECT_EQ(test::ReadFileText(dir_.File("notes.txt")), "my notes");
  // A model replaces a model.
  EXPECT_EQ(Run("fit s.h5 -o m.h5 --order 1,1 --force").code, 0);
}

}  // namespace
}  // namespace brushlab
