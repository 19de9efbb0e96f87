// acquire run (stream a session's program to the robot) and robot sim (the
// virtual robot).

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <memory>

#include "acquisition/acquisition_run.h"
#include "acquisition/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual_robot.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "datasets/session.h"

namespace brushlab::cli {
namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop = true; }

// Ctrl-C (and SIGTERM) set the stop flag for the duration of a command.
class StopOnSignals {
 public:
  StopOnSignals() {
    g_stop = false;
    struct sigaction action {};
    action.sa_handler = OnSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &old_int_);
    sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopOnSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

std::string Duration(double seconds) {
  if (seconds < 0) return "?";
  const long s = static_cast<long>(seconds + 0.5);
  char text[32];
  if (s >= 3600) std::snprintf(text, sizeof(text), "%ldh%02ldm", s / 3600, s / 60 % 60);
  else std::snprintf(text, sizeof(text), "%ldm%02lds", s / 60, s % 60);
  return text;
}

struct RunArgs {
  std::string session;
  RunOptions options;
  bool yes = false;
  bool no_home = false;
};

void RunAcquire(RunArgs& args) {
  std::vector<ProgramLineRecord> program;
  {
    const Plan plan = ReadPlan(OpenSessionFile(args.session));
    for (const ProgramLine& line : ToProgramLines(MakeRobotProgram(plan))) {
      program.push_back({line.text, line.stroke, line.ends_stroke});
    }
  }
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  args.options.home_on_resume = !args.no_home;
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
  StopOnSignals signals;
  args.options.stop = &g_stop;
  const RunSummary summary = RunAcquisition(args.session, program, args.options);
  if (terminal) std::cerr << "\n";
  std::cout << args.session << ": " << summary.BriefReport() << "\n";
}

struct SimArgs {
  VirtualRobotOptions robot;
  std::string session;
  std::string brush = "fresh";
  std::string out_dir = "robot-sim-output";
  PhotoOptions photo;
  std::string format = "jpeg";
  bool pty = false;
};

void RunSim(SimArgs& args) {
  const BrushProfile profile = LoadBrushProfile(args.brush);
  // The sheets on the table come printed with the plan's markers; without a
  // session, those of the default layout.
  Plan plan;
  if (!args.session.empty()) {
    plan = ReadPlan(OpenSessionFile(args.session));
  } else {
    plan = MakeGridPlan(GridOptions(), LayoutOptions());
  }
  VirtualControllerOptions c = ControllerOptionsFor(plan, profile);
  c.seed = args.robot.controller.seed;
  c.drop_at_line = args.robot.controller.drop_at_line;
  c.error_at_line = args.robot.controller.error_at_line;
  c.stall_at_line = args.robot.controller.stall_at_line;
  args.photo.format = StringToPhotoFormat(args.format);
  args.photo.Check();

  StopOnSignals signals;
  VirtualController controller(c);
  (args.pty ? ServeVirtualRobotOnTerminal : ServeVirtualRobot)(
      args.robot, controller, g_stop,
      [](const std::string& bound) {
        std::cout << "listening on " << bound << std::endl;
      },
      [&](const VirtualController& controller) {
        std::cout << "photographing " << controller.ink().size() << " sheet(s) into "
                  << args.out_dir << std::endl;
        for (const std::string& file :
             WriteSheetPhotosAndTruth(controller, plan.sheets, profile, args.photo, args.out_dir)) {
          std::cout << "wrote " << file << std::endl;
        }
      });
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
  run_command->add_option("SESSION", run->session, "The session file.")->required();
  run_command
      ->add_option("--robot", run->options.robot,
                   "tcp://HOST:PORT or serial:///dev/ttyACM0?baud=115200[&dtr=off] "
                   "(dtr=off: opening the port does not reset an Arduino-based controller).")
      ->required();
  run_command->add_flag("--resume", run->options.resume,
                        "Continue an interrupted session: home, re-ink, go on with the first "
                        "pending stroke. No stroke is drawn twice.");
  run_command->add_flag("--no-home", run->no_home,
                        "Resume without homing (you confirm the position instead).");
  run_command->add_flag("--yes", run->yes,
                        "Answer prompts (sheet changes, resume) with yes: unattended runs.");
  run_command->add_option("--connect-timeout-s", run->options.connect_timeout_s,
                          "How long to wait for the controller.")
      ->capture_default_str();
  run_command->add_option("--silence-timeout-s", run->options.silence_timeout_s,
                          "No answer for this long means the controller is gone.")
      ->capture_default_str();
  run_command->footer(
      "Examples:\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 &      # a virtual robot\n"
      "  brushlab acquire run s.h5 --robot tcp://127.0.0.1:23000\n"
      "  brushlab acquire run s.h5 --robot tcp://127.0.0.1:23000 --resume\n"
      "  brushlab acquire run s.h5 --robot 'serial:///dev/ttyACM0?baud=115200&dtr=off'\n"
      "Ctrl-C holds the feed, lifts the brush and records where the run stopped.");
  run_command->callback([run] { RunAcquire(*run); });

  // --- robot sim -----------------------------------------------------------
  CLI::App* robot = app.add_subcommand("robot", "The virtual robot.");
  robot->require_subcommand(1);
  auto sim = std::make_shared<SimArgs>();
  CLI::App* sim_command = robot->add_subcommand(
      "sim", "A GRBL-speaking virtual robot that draws with a known brush and photographs the "
             "sheets when the program ends.");
  sim_command->add_option("--listen", sim->robot.listen, "HOST:PORT (port 0: any free one).")
      ->capture_default_str();
  sim_command->add_flag("--pty", sim->pty,
                        "Serve on a pseudo-terminal instead, as a serial port would "
                        "(prints its serial:///dev/pts/N address).");
  sim_command->add_option("--session", sim->session,
                          "Take the sheets' markers and the machine's limits from this session "
                          "(read only); default: the default layout.");
  sim_command->add_option("--brush", sim->brush, "Brush profile: fresh, worn, or a JSON file.")
      ->capture_default_str();
  sim_command->add_option("--out", sim->out_dir, "Folder for the photos and truth.csv.")
      ->capture_default_str();
  sim_command->add_option("--time-scale", sim->robot.time_scale,
                          "1 = real time, 0 = instant.")
      ->capture_default_str();
  sim_command->add_option("--format", sim->format, "Photo format: jpeg or png.")
      ->capture_default_str();
  sim_command->add_option("--width-px", sim->photo.width_px, "Photo width.")->capture_default_str();
  sim_command->add_option("--height-px", sim->photo.height_px, "Photo height.")
      ->capture_default_str();
  sim_command->add_option("--tilt-deg", sim->photo.tilt_deg, "Camera tilt from the vertical.")
      ->capture_default_str();
  sim_command->add_option("--seed", sim->robot.controller.seed, "Seed of placement errors.")
      ->capture_default_str();
  sim_command->add_option("--drop-at-line", sim->robot.controller.drop_at_line,
                          "Fault: close the connection on receiving line N (once).")
      ->group("Faults");
  sim_command->add_option("--error-at-line", sim->robot.controller.error_at_line,
                          "Fault: answer error:20 to line N (once).")
      ->group("Faults");
  sim_command->add_option("--stall-at-line", sim->robot.controller.stall_at_line,
                          "Fault: stop answering at line N (once).")
      ->group("Faults");
  sim_command->footer(
      "Examples:\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 --session s.h5 --out photos\n"
      "  brushlab robot sim --listen 127.0.0.1:0 --time-scale 0 --brush worn --drop-at-line 500");
  sim_command->callback([sim] { RunSim(*sim); });
}

}  // namespace brushlab::cli
