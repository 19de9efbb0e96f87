#include "datasets/session_journal.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "datasets/error.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::brushlab::test::TempDir;

// Records of kind "test" append their payload to the root attribute
// "test_log" (a list of strings), so that what was folded in, and how often,
// can be read back.
const bool kTestApplier = [] {
  RegisterJournalApplier("test", [](h5::File& file, const std::string& payload) {
    std::vector<std::string> log;
    if (file.HasAttribute("test_log")) log = file.GetStringsAttribute("test_log");
    log.push_back(payload);
    file.SetAttribute("test_log", log);
  });
  return true;
}();

// Records of kind "batch" count, in the root attributes "batch_calls" and
// "batch_records", how often their applier ran and on how many records.
const bool kBatchApplier = [] {
  RegisterJournalBatchApplier("batch", [](h5::File& file, const std::vector<std::string>& payloads) {
    const auto get = [&](const char* name) { return file.HasAttribute(name) ? file.GetIntAttribute(name) : 0; };
    file.SetAttribute("batch_calls", get("batch_calls") + 1);
    file.SetAttribute("batch_records", get("batch_records") + static_cast<std::int64_t>(payloads.size()));
  });
  return true;
}();

Plan OneStrokePlan() {
  Plan plan;
  plan.grid.inclinations_deg = {10};
  plan.grid.pressures_mm = {2};
  plan.strokes.push_back({0, 10, 2, 0, 50, 50, 90, 50});
  SheetPlan sheet;
  sheet.width_mm = 420;
  sheet.height_mm = 297;
  plan.sheets.push_back(sheet);
  return plan;
}

class SessionJournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(kTestApplier);
    path_ = dir_.File("s.h5");
    session_id_ = CreateSessionFile(path_, {}, OneStrokePlan()).session_id;
  }

  std::vector<std::string> Folded() const {
    const h5::File file = OpenSessionFile(path_);
    return file.HasAttribute("test_log") ? file.GetStringsAttribute("test_log") : std::vector<std::string>{};
  }
  std::int64_t FoldedSequence() const {
    const h5::File file = OpenSessionFile(path_);
    return file.HasAttribute(kJournalSequenceAttribute) ? file.GetIntAttribute(kJournalSequenceAttribute) : 0;
  }
  void WriteRaw(const std::string& bytes) const {
    std::ofstream out(JournalPath(path_), std::ios::binary | std::ios::app);
    out << bytes;
  }
  JournalRecord Record(std::int64_t sequence, const std::string& payload) const {
    return {sequence, session_id_, "test", payload};
  }

  TempDir dir_;
  std::string path_;
  std::string session_id_;
};

TEST_F(SessionJournalTest, ManyRecordsFoldInWithOneApplicationOfTheirKind) {
  ASSERT_TRUE(kBatchApplier);
  {
    SessionWriter writer(path_);
    for (int i = 0; i < 300; ++i) writer.Journal("batch", std::to_string(i));
    writer.Journal("test", "after");
    for (int i = 0; i < 5; ++i) writer.Journal("batch", std::to_string(i));
    writer.FoldJournal();
  }
  const h5::File file = OpenSessionFile(path_);
  // In order, each run of one kind at once: 300, then the other kind, then 5.
  EXPECT_EQ(file.GetIntAttribute("batch_calls"), 2);
  EXPECT_EQ(file.GetIntAttribute("batch_records"), 305);
  EXPECT_EQ(Folded(), std::vector<std::string>{"after"});
  EXPECT_EQ(file.GetIntAttribute(kJournalSequenceAttribute), 306);
}

TEST_F(SessionJournalTest, TheJournalIsASidecarBesideTheLock) {
  EXPECT_EQ(std::filesystem::path(JournalPath(path_)).filename(), ".s.h5.journal");
  EXPECT_EQ(std::filesystem::path(JournalPath(path_)).parent_path(), dir_.path());
}

TEST_F(SessionJournalTest, AppendedRecordsReadBackInOrder) {
  {
    JournalFile journal = JournalFile::Open(JournalPath(path_));
    for (int i = 1; i <= 3; ++i) journal.Append(Record(i, "edit " + std::to_string(i) + std::string(1, '\0') + "x"));
  }
  const auto records = ReadJournal(JournalPath(path_));
  ASSERT_EQ(records.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(records[i].sequence, i + 1);
    EXPECT_EQ(records[i].session_id, session_id_);
    EXPECT_EQ(records[i].kind, "test");
    EXPECT_EQ(records[i].payload, "edit " + std::to_string(i + 1) + std::string(1, '\0') + "x");
  }
  EXPECT_TRUE(ReadJournal(dir_.File("none.journal")).empty());
}

TEST_F(SessionJournalTest, ATornOrCorruptLastRecordIsIgnored) {
  const std::string a = EncodeJournalRecord(Record(1, "a")), b = EncodeJournalRecord(Record(2, "bb"));
  for (std::size_t cut = 1; cut < b.size(); ++cut) {
    std::filesystem::remove(JournalPath(path_));
    WriteRaw(a + b.substr(0, cut));
    const auto records = ReadJournal(JournalPath(path_));
    ASSERT_EQ(records.size(), 1u) << "cut at " << cut;
    EXPECT_EQ(records[0].payload, "a");
  }
  std::string flipped = b;
  flipped.back() ^= 0x20;
  std::filesystem::remove(JournalPath(path_));
  WriteRaw(a + flipped);
  EXPECT_EQ(ReadJournal(JournalPath(path_)).size(), 1u);
  // A torn tail left by a killed writer: the complete records are folded in.
  SessionWriter writer(path_);
  EXPECT_EQ(Folded(), std::vector<std::string>({"a"}));
  EXPECT_FALSE(std::filesystem::exists(JournalPath(path_)));
}

TEST_F(SessionJournalTest, AppendingAfterATornRecordOverwritesIt) {
  const std::string b = EncodeJournalRecord(Record(2, "torn"));
  WriteRaw(EncodeJournalRecord(Record(1, "a")) + b.substr(0, b.size() - 3));
  {
    JournalFile journal = JournalFile::Open(JournalPath(path_));
    journal.Append(Record(2, "b"));
  }
  const auto records = ReadJournal(JournalPath(path_));
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].payload, "a");
  EXPECT_EQ(records[1].payload, "b");
}

TEST_F(SessionJournalTest, OpeningAWriterFoldsInExactlyThePendingRecordsOnce) {
  {
    SessionWriter writer(path_);
    EXPECT_EQ(writer.Journal("test", "one"), 1);
    writer.FoldJournal();
    EXPECT_EQ(writer.JournalPending(), 0u);
  }
  EXPECT_EQ(Folded(), std::vector<std::string>({"one"}));
  EXPECT_EQ(FoldedSequence(), 1);
  // A journal whose first record is already in the file (a writer killed
  // between its commit and removing the journal), then two new ones.
  WriteRaw(EncodeJournalRecord(Record(1, "one")) + EncodeJournalRecord(Record(2, "two")) +
           EncodeJournalRecord(Record(3, "three")));
  {
    SessionWriter writer(path_);
    EXPECT_EQ(writer.JournalPending(), 0u);
    EXPECT_FALSE(std::filesystem::exists(JournalPath(path_)));
    EXPECT_EQ(writer.Journal("test", "four"), 4);
  }
  EXPECT_EQ(Folded(), std::vector<std::string>({"one", "two", "three", "four"}));
  EXPECT_EQ(FoldedSequence(), 4);
  { SessionWriter writer(path_); }
  EXPECT_EQ(Folded().size(), 4u);
}

TEST_F(SessionJournalTest, ACommitFoldsThePendingRecordsFirst) {
  SessionWriter writer(path_);
  writer.Journal("test", "journaled");
  writer.Commit([](h5::File& file) {
    ASSERT_TRUE(file.HasAttribute("test_log"));
    file.SetAttribute("test_log", std::vector<std::string>{file.GetStringsAttribute("test_log")[0], "committed"});
  });
  EXPECT_EQ(writer.JournalPending(), 0u);
  EXPECT_EQ(Folded(), std::vector<std::string>({"journaled", "committed"}));
  EXPECT_FALSE(std::filesystem::exists(JournalPath(path_)));
}

TEST_F(SessionJournalTest, AWriterKilledBeforeFoldingLosesNothing) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // As kill -9 of a review server: journaled, never folded, no destructor.
    int status = 1;
    try {
      SessionWriter writer(path_);
      writer.Journal("test", "first");
      writer.Journal("test", "second");
      status = 0;
      ::_exit(status);
    } catch (...) {
    }
    ::_exit(status);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_TRUE(Folded().empty());
  EXPECT_EQ(ReadJournal(JournalPath(path_)).size(), 2u);
  SessionWriter writer(path_);
  EXPECT_EQ(Folded(), std::vector<std::string>({"first", "second"}));
  EXPECT_EQ(FoldedSequence(), 2);
  EXPECT_FALSE(std::filesystem::exists(JournalPath(path_)));
}

TEST_F(SessionJournalTest, AnotherSessionsJournalIsRefused) {
  JournalRecord stranger = Record(1, "x");
  stranger.session_id = "00000000-0000-4000-8000-000000000000";
  WriteRaw(EncodeJournalRecord(stranger));
  try {
    SessionWriter writer(path_);
    FAIL() << "opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another session"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(Folded().empty());
}

TEST_F(SessionJournalTest, ARecordOfAnUnknownKindIsAClearError) {
  JournalRecord unknown = Record(1, "x");
  unknown.kind = "no such kind";
  WriteRaw(EncodeJournalRecord(unknown));
  try {
    SessionWriter writer(path_);
    FAIL() << "opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'no such kind'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadJournal(JournalPath(path_)).size(), 1u);
}

}  // namespace
}  // namespace brushlab
