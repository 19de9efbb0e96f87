// acquire run (stream a session's program to the robot) and write (a
// plan's program); the `robot` group's sim and evaluate are in
// cli/robot_sim_command.cc and cli/robot_evaluate_command.cc.

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "acquisition/acquisition_run.h"
#include "acquisition/motion.h"
#include "cli/commands.h"
#include "cli/stop_on_signals.h"
#include "datasets/error.h"
#include "datasets/session.h"
#include "planner/plan_writing.h"

namespace brushlab::cli {
namespace {

std::string Duration(double seconds) {
  if (seconds < 0) return "?";
  const long s = static_cast<long>(seconds + 0.5);
  char text[32];
  if (s >= 3600) std::snprintf(text, sizeof(text), "%ldh%02ldm", s / 3600, s / 60 % 60);
  else std::snprintf(text, sizeof(text), "%ldm%02lds", s / 60, s % 60);
  return text;
}

struct RunArgs {
  std::string file;
  RunOptions options;
  std::string protocol = "character-counting";
  bool yes = false;
  bool no_home = false;
};

// Progress on stderr (a bar on a terminal, a line per stroke otherwise) and
// the operator's prompts.
void ConfigureRun(RunArgs& args) {
  args.options.protocol = StringToStreamingProtocol(args.protocol);
  args.options.home_on_resume = !args.no_home;
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  args.options.progress = [terminal](const RunProgress& p) {
    if (terminal) {
      const int width = 30;
      const int filled = p.total ? static_cast<int>(width * p.completed / p.total) : 0;
      std::cerr << "\r  [" << std::string(static_cast<std::size_t>(filled), '#')
                << std::string(static_cast<std::size_t>(width - filled), '-') << "] "
                << p.completed << "/" << p.total << " strokes, " << Duration(p.seconds_left)
                << " left   " << std::flush;
    } else {
      std::cerr << "stroke " << p.stroke << " done: " << p.completed << "/" << p.total
                << " strokes, about " << Duration(p.seconds_left) << " left\n";
    }
  };
  const bool yes = args.yes;
  args.options.confirm = [yes](const std::string& request) {
    std::cerr << (::isatty(STDERR_FILENO) ? "\n" : "") << request << "\n";
    if (yes) return true;
    if (!::isatty(STDIN_FILENO)) {
      throw Error(request + ": no terminal to confirm on; pass --yes to go on unattended");
    }
    std::cerr << "Press Enter to go on, or type q and Enter to stop: " << std::flush;
    std::string answer;
    std::getline(std::cin, answer);
    return answer != "q";
  };
}

void Report(const std::string& file, const RunSummary& summary) {
  if (::isatty(STDERR_FILENO)) std::cerr << "\n";
  for (const std::string& note : summary.notes) std::cerr << "brushlab: note: " << note << "\n";
  std::cout << file << ": " << summary.BriefReport() << "\n";
}

void RunAcquire(RunArgs& args) {
  const std::vector<ProgramLineRecord> program =
      ToProgramRecords(MakeRobotProgram(ReadPlan(OpenSessionFile(args.file))));
  ConfigureRun(args);
  StopOnSignals signals;
  args.options.stop = &StopFlag();
  Report(args.file, RunAcquisition(args.file, program, args.options));
}

void RunWrite(RunArgs& args) {
  ConfigureRun(args);
  if (!args.options.resume) {
    const std::string sheet = PlanSheetPlacement(args.file);
    if (!sheet.empty() && !args.options.confirm("Put the " + sheet + " in place")) {
      throw Error("cancelled by the operator");
    }
  }
  StopOnSignals signals;
  args.options.stop = &StopFlag();
  Report(args.file, WritePlan(args.file, args.options));
}

// The options `acquire run` and `write` share.
void AddRunOptions(CLI::App* command, RunArgs& run) {
  command
      ->add_option("--robot", run.options.robot,
                   "tcp://HOST:PORT or serial:///dev/ttyACM0?baud=115200[&dtr=off] (dtr=off: "
                   "HUPCL cleared, so that closing and reopening the port does not reset an "
                   "Arduino-based controller; see the README).")
      ->required();
  command->add_flag("--resume", run.options.resume,
                    "Continue an interrupted run: home, re-ink, go on with the first pending "
                    "stroke. No stroke is drawn twice.");
  command->add_flag("--no-home", run.no_home,
                    "Resume without homing (you confirm the position instead).");
  command->add_flag("--yes", run.yes,
                    "Answer prompts (sheet changes, resume) with yes: unattended runs.");
  command->add_option("--protocol", run.protocol,
                      "character-counting (lines in flight while they fit in the controller's "
                      "receive buffer) or send-response (wait for each ok).")
      ->capture_default_str();
  command->add_option("--rx-buffer-bytes", run.options.rx_buffer_bytes,
                      "The controller's receive buffer; 0: as its status report says (Bf), "
                      "else 128.")
      ->capture_default_str();
  command->add_option("--acceleration", run.options.motion.acceleration_mm_per_s2,
                      "The machine's acceleration, mm/s^2, for the time-left figure.")
      ->capture_default_str();
  command->add_option("--connect-timeout-s", run.options.connect_timeout_s,
                      "How long to wait for the controller.")
      ->capture_default_str();
  command->add_option("--silence-timeout-s", run.options.silence_timeout_s,
                      "No answer for this long means the controller is gone.")
      ->capture_default_str();
  command->add_option("--lift-mm", run.options.lift_mm,
                      "How far the brush is lifted when a run stops.")
      ->capture_default_str();
}

}  // namespace

void RegisterRobotCommands(CLI::App& app) {
  // --- acquire run ---------------------------------------------------------
  CLI::App* acquire = nullptr;
  try {
    acquire = app.get_subcommand("acquire");
  } catch (const CLI::OptionNotFound&) {
    acquire = app.add_subcommand("acquire", "The robot program of a session.");
    acquire->require_subcommand(1);
  }
  auto run = std::make_shared<RunArgs>();
  CLI::App* run_command = acquire->add_subcommand(
      "run", "Stream a session's program to the robot, recording every completed stroke.");
  run_command->add_option("SESSION", run->file, "The session file.")->required();
  AddRunOptions(run_command, *run);
  run_command->footer(
      "Examples:\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 &      # a virtual robot\n"
      "  brushlab acquire run s.h5 --robot tcp://127.0.0.1:23000\n"
      "  brushlab acquire run s.h5 --robot tcp://127.0.0.1:23000 --resume\n"
      "  brushlab acquire run s.h5 --robot 'serial:///dev/ttyACM0?baud=115200&dtr=off'\n"
      "Ctrl-C holds the feed, lifts the brush and records where the run stopped.");
  run_command->callback([run] { RunAcquire(*run); });

  // --- write ---------------------------------------------------------------
  auto write = std::make_shared<RunArgs>();
  CLI::App* write_command = app.add_subcommand(
      "write", "Write a plan's characters on the robot (the program `brushlab plan` made), "
               "recording every written stroke in the plan file.");
  write_command->add_option("PLAN", write->file, "The plan file (brushlab plan -o PLAN).")
      ->required();
  AddRunOptions(write_command, *write);
  write_command->footer(
      "Asks for the sheet (where the plan file says it lies) first, unless --yes or --resume.\n"
      "Examples:\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 --plan yong.h5 &   # a virtual robot\n"
      "  brushlab write yong.h5 --robot tcp://127.0.0.1:23000\n"
      "  brushlab write yong.h5 --robot tcp://127.0.0.1:23000 --resume   # after a lost link\n"
      "  brushlab write yong.h5 --robot 'serial:///dev/ttyACM0?baud=115200&dtr=off' --yes\n"
      "Ctrl-C holds the feed, lifts the brush and records where the writing stopped.");
  write_command->callback([write] { RunWrite(*write); });


  CLI::App* robot = app.add_subcommand("robot", "The virtual robot.");
  robot->require_subcommand(1);
  AddRobotSimCommand(robot);
  AddRobotEvaluateCommand(robot);
}

}  // namespace brushlab::cli
