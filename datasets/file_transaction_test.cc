#include "datasets/file_transaction.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <filesystem>
#include <fstream>

#include "datasets/error.h"
#include "datasets/provenance.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::brushlab::test::TempDir;

int CountTemporaries(const TempDir& dir) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    n += entry.path().filename().string().find(".tmp-") != std::string::npos;
  }
  return n;
}

TEST(WriteLock, SecondHolderIsRefusedWithTheFirstOnesPid) {
  TempDir dir;
  const std::string path = dir.File("f.h5");
  WriteLock first = WriteLock::Acquire(path);
  EXPECT_TRUE(first.held());
  try {
    WriteLock::Acquire(path);
    FAIL() << "expected the second lock to be refused";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("being written by another brushlab process"), std::string::npos);
    EXPECT_NE(message.find("pid " + std::to_string(::getpid())), std::string::npos) << message;
  }
  first = WriteLock();  // released
  EXPECT_TRUE(WriteLock::Acquire(path).held());
}

TEST(WriteLock, ARefusalJustAfterTheHolderLockedStillNamesIt) {
  TempDir dir;
  const std::string path = dir.File("f.h5");
  // A holder between its flock and the line naming it (the line is written
  // a moment later): the refusal waits for the line.
  const int fd = ::open(dir.File(".f.h5.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  std::thread holder([fd] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::string line = "pid 4242 since 2026-01-01T00:00:00Z\n";
    EXPECT_EQ(::pwrite(fd, line.data(), line.size(), 0), static_cast<ssize_t>(line.size()));
  });
  std::string message;
  try {
    WriteLock::Acquire(path);
  } catch (const Error& e) {
    message = e.what();
  }
  holder.join();
  ::close(fd);
  EXPECT_NE(message.find("pid 4242"), std::string::npos) << message;
}

TEST(WriteTransaction, WritesThroughALinkAndKeepsTheMode) {
  TempDir dir;
  const std::string real = dir.File("real.h5");
  {
    const WriteLock lock = WriteLock::Acquire(real);
    TransactionOptions create;
    create.create = true;
    WriteTransaction(real, lock, [](h5::File& f) { f.SetAttribute("version", std::int64_t{1}); }, create);
  }
  ASSERT_EQ(::chmod(real.c_str(), 0640), 0);
  std::filesystem::create_symlink("real.h5", dir.File("link.h5"));
  {
    const WriteLock lock = WriteLock::Acquire(dir.File("link.h5"));
    WriteTransaction(dir.File("link.h5"), lock, [](h5::File& f) { f.SetAttribute("version", std::int64_t{2}); });
  }
  EXPECT_TRUE(std::filesystem::is_symlink(dir.File("link.h5")));
  EXPECT_EQ(h5::File::Open(real, h5::File::Access::kReadOnly).GetIntAttribute("version"), 2);
  struct stat s {};
  ASSERT_EQ(::stat(real.c_str(), &s), 0);
  EXPECT_EQ(s.st_mode & 07777, 0640u);
  EXPECT_EQ(CountTemporaries(dir), 0);
}

TEST(WriteTransaction, CreatesAndReplacesAtomically) {
  TempDir dir;
  const std::string path = dir.File("f.h5");
  const WriteLock lock = WriteLock::Acquire(path);
  TransactionOptions create;
  create.create = true;
  WriteTransaction(
      path, lock, [](h5::File& f) { f.Write<double>("x", {1}, {1.0}, "1"); }, create);
  EXPECT_THROW(WriteTransaction(
                   path, lock, [](h5::File&) {}, create),
               Error);
  WriteTransaction(path, lock, [](h5::File& f) {
    EXPECT_EQ(f.OpenDataset("x").Read<double>().front(), 1.0);  // starts as a copy
    f.Write<double>("x", {1}, {2.0}, "1");
  });
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  EXPECT_EQ(file.OpenDataset("x").Read<double>().front(), 2.0);
  EXPECT_EQ(CountTemporaries(dir), 0);
}

TEST(WriteTransaction, FailedEditLeavesOldFileAndNoTemporary) {
  TempDir dir;
  const std::string path = dir.File("f.h5");
  const WriteLock lock = WriteLock::Acquire(path);
  TransactionOptions create;
  create.create = true;
  WriteTransaction(
      path, lock, [](h5::File& f) { f.Write<double>("x", {1}, {1.0}, "1"); }, create);
  const auto before = ReadFileBytes(path);
  EXPECT_THROW(WriteTransaction(path, lock,
                                [](h5::File& f) {
                                  f.Write<double>("x", {1}, {3.0}, "1");
                                  throw Error("stop");
                                }),
               Error);
  EXPECT_EQ(ReadFileBytes(path), before);
  EXPECT_EQ(CountTemporaries(dir), 0);
}

TEST(WriteTransaction, EditOfMissingFileFails) {
  TempDir dir;
  const std::string path = dir.File("missing.h5");
  const WriteLock lock = WriteLock::Acquire(path);
  EXPECT_THROW(WriteTransaction(path, lock, [](h5::File&) {}), Error);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(WriteTransaction, StaleTemporariesAreRemovedUnderTheLock) {
  TempDir dir;
  const std::string path = dir.File("f.h5");
  std::ofstream(dir.File(".f.h5.tmp-123-abc")) << "left by a killed writer";
  std::ofstream(dir.File("other.h5")) << "not ours";
  const WriteLock lock = WriteLock::Acquire(path);
  RemoveStaleTemporaries(path, lock);
  EXPECT_EQ(CountTemporaries(dir), 0);
  EXPECT_TRUE(std::filesystem::exists(dir.File("other.h5")));
}

}  // namespace
}  // namespace brushlab
