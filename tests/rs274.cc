#include "tests/rs274.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/test_support.h"

namespace brushlab::test {

std::string FindRs274() {
  if (const char* env = std::getenv("BRUSHLAB_RS274"); env != nullptr && *env != '\0') return env;
  if (const char* path = std::getenv("PATH"); path != nullptr) {
    std::stringstream dirs(path);
    for (std::string dir; std::getline(dirs, dir, ':');) {
      const std::string candidate = dir + "/rs274";
      if (!dir.empty() && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
  }
  return ::access("/usr/bin/rs274", X_OK) == 0 ? "/usr/bin/rs274" : "";
}

std::vector<Rs274Call> RunRs274(const std::string& gcode) {
  const std::string rs274 = FindRs274();
  EXPECT_FALSE(rs274.empty())
      << "LinuxCNC's rs274 is not installed: install Debian linuxcnc-uspace (tools/setup)";
  if (rs274.empty()) return {};
  TempDir dir;
  const std::string program = dir.File("program.ngc"), canon = dir.File("canon.txt");
  std::ofstream(program) << gcode;
  std::string output;
  const int status =
      RunCommand("cd '" + dir.path().string() + "' && '" + rs274 + "' -g '" + program + "' '" +
                     canon + "' < /dev/null",
                 &output);
  EXPECT_EQ(status, 0) << "rs274 rejected the program:\n" << output;
  // rs274 prints "executing" and, on a bad line, the error and the line.
  const std::size_t end = output.find_last_not_of(" \n");
  EXPECT_EQ(output.substr(0, end == std::string::npos ? 0 : end + 1), "executing") << output;

  std::vector<Rs274Call> calls;
  std::ifstream in(canon);
  static const std::regex kCall(R"(^\s*\d+\s+N\S*\s+([A-Z0-9_]+)\((.*)\)\s*$)");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_match(line, m, kCall)) {
      ADD_FAILURE() << "unexpected rs274 output line: " << line;
      continue;
    }
    Rs274Call call;
    call.name = m[1].str();
    if (call.name != "COMMENT") {
      std::stringstream args(m[2].str());
      for (std::string arg; std::getline(args, arg, ',');) {
        char* end_of_number = nullptr;
        const double value = std::strtod(arg.c_str(), &end_of_number);
        if (end_of_number != arg.c_str()) call.args.push_back(value);
      }
    }
    calls.push_back(std::move(call));
  }
  return calls;
}

}  // namespace brushlab::test
