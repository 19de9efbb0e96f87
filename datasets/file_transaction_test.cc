#include "datasets/file_transaction.h"

#include <gtest/gtest.h>
#include <unistd.h>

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
