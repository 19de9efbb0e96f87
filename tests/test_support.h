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

// What a command printed, stdout and stderr apart, and its exit status.
struct CommandResult {
  int code = 0;
  std::string out;
  std::string err;
};

// Runs `executable args` in the folder `dir` with no input, as a user does
// from a shell; bounded by `timeout_s` so that a command that hangs fails the
// test instead (exit status 124).
CommandResult RunIn(const std::filesystem::path& dir, const std::string& executable,
                    const std::string& args, int timeout_s = 120);

// A failed run as the CLI makes one: exit code 1 and exactly one line on
// stderr, containing `text` (a gtest expectation).
void ExpectOneLineError(const CommandResult& r, const std::string& text);

}  // namespace brushlab::test
