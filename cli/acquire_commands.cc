// acquire export: a session's robot program as G-code, and its waypoints.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>

#include "acquisition/motion.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "datasets/session.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  std::string session;
  std::string gcode;
  std::string waypoints;
  bool force = false;
};

std::string SystemError(const std::string& path, const std::string& what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

// Writes `text` to `path` atomically: a temporary file beside it, fsync'ed,
// then linked (never replacing an existing file) or, with `replace`, renamed
// over it; then the folder is fsync'ed. A crash leaves the old file or the
// new one, never a part.
void WriteFileAtomically(const std::string& path, const std::string& text, bool replace) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string temp = (folder / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = mkstemp(temp.data());
  if (fd < 0) throw Error(SystemError(path, "cannot create a file in its folder"));
  const auto fail = [&](const std::string& what) {
    const std::string message = SystemError(path, what);
    ::unlink(temp.c_str());
    throw Error(message);
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      fail("cannot write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0) {
    ::close(fd);
    fail("cannot write");
  }
  if (::close(fd) != 0) fail("cannot write");
  if (replace) {
    if (::rename(temp.c_str(), path.c_str()) != 0) fail("cannot replace");
  } else {
    if (::link(temp.c_str(), path.c_str()) != 0) {
      if (errno == EEXIST) {
        ::unlink(temp.c_str());
        throw Error(path + ": exists; use --force to replace it");
      }
      fail("cannot create");
    }
    ::unlink(temp.c_str());
  }
  const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void RunAcquireExport(const ExportArgs& args) {
  const bool csv = EndsWith(args.waypoints, ".csv");
  if (!args.waypoints.empty() && !csv && !EndsWith(args.waypoints, ".json")) {
    throw Error(args.waypoints + ": --waypoints needs a .csv or .json file name");
  }
  if (!args.waypoints.empty() && fs::path(args.waypoints).lexically_normal() ==
                                     fs::path(args.gcode).lexically_normal()) {
    throw Error(args.gcode + ": -o and --waypoints name the same file");
  }
  // Refuse before writing anything, so that no half of the outputs is left.
  if (!args.force) {
    for (const std::string& out : {args.gcode, args.waypoints}) {
      std::error_code error;
      if (!out.empty() && fs::exists(out, error)) {
        throw Error(out + ": exists; use --force to replace it");
      }
    }
  }

  RobotProgram program;
  {
    const h5::File file = OpenSessionFile(args.session);
    const SessionMetadata metadata = ReadSessionMetadata(file);
    const Plan plan = ReadPlan(file);
    try {
      program = MakeRobotProgram(plan);
    } catch (const Error& e) {
      throw Error(args.session + ": " + e.what());
    }
    program.description = "session " + metadata.session_id + ", " +
                          fs::path(args.session).filename().string();
  }
  const std::string gcode = ToGcode(program);
  WriteFileAtomically(args.gcode, gcode, args.force);
  std::cout << "wrote " << args.gcode << " (" << std::count(gcode.begin(), gcode.end(), '\n')
            << " lines): " << program.BriefReport() << "\n";
  if (!args.waypoints.empty()) {
    WriteFileAtomically(args.waypoints,
                        csv ? WaypointsToCsv(program) : WaypointsToJson(program), args.force);
    std::cout << "wrote " << args.waypoints << " (" << program.waypoints.size()
              << " waypoints)\n";
  }
}

// The `acquire` group, shared with the other acquire subcommands.
CLI::App* AcquireGroup(CLI::App& app) {
  try {
    return app.get_subcommand("acquire");
  } catch (const CLI::OptionNotFound&) {
    CLI::App* acquire =
        app.add_subcommand("acquire", "Acquisition sessions on the robot: program, run.");
    acquire->require_subcommand(1);
    acquire->footer("Run 'brushlab acquire COMMAND --help' for a command's options and examples.");
    return acquire;
  }
}

}  // namespace

void RegisterAcquireCommands(CLI::App& app) {
  CLI::App* acquire = AcquireGroup(app);
  auto args = std::make_shared<ExportArgs>();
  CLI::App* command = acquire->add_subcommand(
      "export",
      "Write a session's robot program as G-code (grblHAL, LinuxCNC), and optionally its 5-DOF "
      "waypoints as CSV or JSON.");
  command->add_option("SESSION", args->session, "The session file (read only).")->required();
  command->add_option("-o,--output", args->gcode, "The G-code file to write (.ngc, .gcode).")
      ->required();
  command->add_option("--waypoints", args->waypoints,
                      "Also write the waypoints: FILE.csv or FILE.json.");
  command->add_flag("--force", args->force, "Replace output files that exist.");
  command->footer(
      "The program draws every stroke of the plan, sheet by sheet, with inking; M0 pauses it\n"
      "for each sheet change. Its header documents axes, units, feed and dwell conventions.\n"
      "Examples:\n"
      "  brushlab acquire export s.h5 -o s.ngc\n"
      "  brushlab acquire export s.h5 -o s.ngc --waypoints s.csv\n"
      "  brushlab acquire export s.h5 -o s.ngc --waypoints s.json --force");
  command->callback([args] { RunAcquireExport(*args); });
}

}  // namespace brushlab::cli
