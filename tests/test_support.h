#pragma once

// Helpers shared by every test: the per-test random generator (reseeded
// before each test by the gtest main, so that every failure reproduces) and
// temporary folders that clean up after themselves.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <random>
#include <string>

namespace brushlab::test {

// The generator of the running test; seeded from the test's full name.
std::mt19937_64& Rng();
void ReseedRng(std::uint64_t seed);

// A fresh folder under the system temporary folder, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// The message of the brushlab::Error `f` throws, or "" if it throws none
// (any other exception propagates).
std::string ErrorOf(const std::function<void()>& f);

// The whole content of the file at `path`, byte for byte; "" if it cannot
// be read.
std::string ReadFileText(const std::string& path);

// Runs a shell command; returns its exit status and fills `output` with what
// it printed on stdout and stderr.
int RunCommand(const std::string& command, std::string* output);

}  // namespace brushlab::test
