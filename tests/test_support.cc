#include "tests/test_support.h"

#include <stdio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include <algorithm>

#include "datasets/error.h"

namespace brushlab::test {

std::mt19937_64& Rng() {
  static std::mt19937_64 rng(1);
  return rng;
}

void ReseedRng(std::uint64_t seed) { Rng().seed(seed); }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "brushlab-test-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ignored;
  // Restore write permission that a test may have removed, then clean up.
  std::filesystem::permissions(path_, std::filesystem::perms::owner_all,
                               std::filesystem::perm_options::add, ignored);
  std::filesystem::remove_all(path_, ignored);
}

std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("popen failed: " + command);
  std::array<char, 4096> buffer;
  std::string text;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  const int status = pclose(pipe);
  if (output != nullptr) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

CommandResult RunIn(const std::filesystem::path& dir, const std::string& executable,
                    const std::string& args, int timeout_s) {
  const std::string out = (dir / ".out").string(), err = (dir / ".err").string();
  const std::string command = "cd '" + dir.string() + "' && timeout " + std::to_string(timeout_s) + " " +
                              executable + " " + args + " >'" + out + "' 2>'" + err + "' </dev/null";
  CommandResult r;
  r.code = RunCommand("(" + command + ")", nullptr);
  r.out = ReadFileText(out);
  r.err = ReadFileText(err);
  return r;
}

void ExpectOneLineError(const CommandResult& r, const std::string& text) {
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
}

}  // namespace brushlab::test
