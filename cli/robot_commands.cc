// acquire run (stream a session's program to the robot) and robot sim (the
// virtual robot).

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <set>
#include <sstream>
#include <iostream>
#include <memory>

#include "acquisition/acquisition_run.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/virtual_robot.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "planner/link_evaluation.h"
#include "planner/plan_file.h"
#include "planner/plan_writing.h"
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
  args.options.stop = &g_stop;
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
  args.options.stop = &g_stop;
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

struct SimArgs {
  VirtualRobotOptions robot;
  double latency_ms = 0.0;
  bool no_placement_error = false;
  std::vector<std::string> sheet_placements;
  double repeatability_mm = 0.0;
  std::string session;
  std::string plan_file;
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
  if (!args.plan_file.empty()) {
    // A plan's sheet: where the plan file says it lies.
    const PlanFileData written = ReadPlanFile(args.plan_file);
    if (!written.has_sheet) throw Error(args.plan_file + ": the plan does not say where its sheet lies");
    c.sheet_origin_x_mm = written.sheet_origin_x_mm;
    c.sheet_origin_y_mm = written.sheet_origin_y_mm;
    c.sheet_width_mm = written.sheet_width_mm;
    c.sheet_height_mm = written.sheet_height_mm;
  }
  const VirtualControllerOptions& asked = args.robot.controller;
  c.seed = asked.seed;
  c.drop_at_line = asked.drop_at_line;
  c.error_at_line = asked.error_at_line;
  c.stall_at_line = asked.stall_at_line;
  c.reset_at_line = asked.reset_at_line;
  c.garble_at_line = asked.garble_at_line;
  c.cut_status_at_line = asked.cut_status_at_line;
  c.hard_limit_at_line = asked.hard_limit_at_line;
  c.planner_blocks = asked.planner_blocks;
  c.rx_buffer_bytes = asked.rx_buffer_bytes;
  c.acceleration_mm_per_s2 = asked.acceleration_mm_per_s2;
  if (args.no_placement_error) c.placement_sigma_along_mm = c.placement_sigma_across_mm = 0.0;
  c.repeatability_sigma_mm = args.repeatability_mm;
  for (const std::string& text : args.sheet_placements) {
    c.sheet_placements.push_back(ParseSheetPlacement(text));
  }
  CheckPlacementsForSheets(c.sheet_placements, static_cast<int>(plan.sheets.size()));
  c.Check();
  args.robot.link_latency_s = args.latency_ms / 1000.0;
  args.photo.format = StringToPhotoFormat(args.format);
  args.photo.Check();

  args.robot.controller = c;
  StopOnSignals signals;
  VirtualRobotServer server(
      args.robot, args.pty ? VirtualRobotTransport::kPseudoTerminal : VirtualRobotTransport::kTcp,
      [&](const VirtualController& controller) {
        std::cout << "photographing " << controller.ink().size() << " sheet(s) into "
                  << args.out_dir << std::endl;
        for (const std::string& file :
             WriteSheetPhotosAndTruth(controller, plan.sheets, profile, args.photo, args.out_dir)) {
          std::cout << "wrote " << file << std::endl;
        }
      });
  std::cout << "listening on " << server.bound() << std::endl;
  server.ServeUntil(g_stop);
}

struct EvaluateArgs {
  std::string figures = "starvation,interruptions,time-left";
  std::string plan_file;
  std::string work_dir = "robot-evaluation";
  double latency_ms = 5.0;
  int baud = 115200;
  std::vector<double> feeds = {30.0, 60.0};
  std::vector<std::string> interruption_jobs = {"acquisition", "writing"};
  InterruptionOptions interruptions;
  TimeLeftOptions time_left;
};

std::string SelfExecutable() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw Error("cannot find the brushlab executable: " + error.message());
  return self.string();
}

void RunEvaluate(EvaluateArgs& args) {
  std::set<std::string> figures;
  std::stringstream in(args.figures);
  for (std::string name; std::getline(in, name, ',');) {
    if (name != "starvation" && name != "interruptions" && name != "time-left") {
      throw Error("--figures: '" + name + "' is not starvation, interruptions or time-left");
    }
    figures.insert(name);
  }
  const bool need_plan = figures.count("starvation") > 0;
  if (need_plan && args.plan_file.empty()) {
    throw Error("the starvation figure needs --plan PLAN.h5 (from brushlab plan, e.g. of 永)");
  }
  std::cout << std::fixed << std::setprecision(2);
  if (figures.count("starvation")) {
    StarvationOptions options;
    options.feeds_mm_per_s = args.feeds;
    options.latency_s = args.latency_ms / 1000.0;
    options.baud = args.baud;
    options.Check();
    const PlanFileData plan = ReadPlanFile(args.plan_file);
    std::cout << "starvation: " << args.plan_file << " (" << plan.text << ", "
              << plan.strokes.size() << " strokes) written by the virtual robot in virtual time, "
              << args.latency_ms << " ms latency each way, "
              << (args.baud > 0 ? std::to_string(args.baud) + " baud" : "no baud limit")
              << ", GRBL 1.1 buffers (15 blocks, 128 bytes)\n";
    std::cout << "starved: the planner empty with the brush on the paper and more motion to "
                 "come (the brush stands); slowed: segments the brush ran, on the paper, slower "
                 "than more queued path allowed\n";
    std::cout << "feed mm/s | protocol           | starved | standing s | slowed segments | "
                 "slowed s | brush on paper s | beyond a filled planner s | machine s\n";
    for (const StarvationRow& row : EvaluateStarvation(plan, options)) {
      std::cout << std::setw(9) << row.feed_mm_per_s << " | " << std::left << std::setw(18)
                << StreamingProtocolToString(row.protocol) << std::right << " | " << std::setw(7)
                << row.stats.starved_moments << " | " << std::setw(10) << row.stats.starved_s
                << " | " << std::setw(15) << row.stats.slowed_blocks << " | " << std::setw(8)
                << row.stats.slowed_s << " | " << std::setw(16) << row.PaperS() << " | "
                << std::setw(25) << row.SlowedS() << " | " << std::setw(9) << row.machine_s
                << (row.outcome == "completed" ? "" : "  (" + row.outcome + ")") << "\n";
    }
  }
  if (figures.count("interruptions")) {
    InterruptionOptions options = args.interruptions;
    options.brushlab_exe = SelfExecutable();
    // The default grid's session, then the plan when there is one.
    std::vector<std::string> jobs;
    for (const std::string& kind : args.interruption_jobs) {
      if (kind == "acquisition") {
        jobs.push_back("");
      } else if (kind == "writing") {
        if (args.plan_file.empty()) {
          if (args.interruption_jobs.size() == 1) {
            throw Error("--interruption-jobs writing needs --plan PLAN.h5");
          }
          continue;
        }
        jobs.push_back(args.plan_file);
      } else {
        throw Error("--interruption-jobs: '" + kind + "' is not acquisition or writing");
      }
    }
    for (const std::string& plan : jobs) {
      options.work_dir = (std::filesystem::path(args.work_dir) /
                          (plan.empty() ? "acquisition" : "writing")).string();
      std::cout << EvaluateInterruptions(plan, options).BriefReport() << std::endl;
    }
  }
  if (figures.count("time-left")) {
    TimeLeftOptions options = args.time_left;
    options.latency_s = args.latency_ms / 1000.0;
    options.baud = args.baud;
    options.work_dir = (std::filesystem::path(args.work_dir) / "time-left").string();
    std::cout << EvaluateTimeLeft(options).BriefReport() << std::endl;
  }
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
  sim_command->add_option("--plan", sim->plan_file,
                          "Place the sheet where this plan file says (brushlab write).");
  sim_command->add_flag("--no-placement-error", sim->no_placement_error,
                        "Place every stroke exactly (the brush profile's placement error off).");
  sim_command
      ->add_option("--sheet-placement", sim->sheet_placements,
                   "DX,DY,DEG: the sheet laid DX, DY mm off (its centre, machine frame) and "
                   "turned DEG counter-clockwise about its centre; once for all sheets or once "
                   "per sheet in order (a negative first number: --sheet-placement=-1,0.5,0).")
      ->take_all();
  sim_command->add_option("--repeatability", sim->repeatability_mm,
                          "The robot's repeatability: a random shift per stroke, standard "
                          "deviation per axis, mm (seeded by --seed).")
      ->capture_default_str();
  sim_command->add_option("--latency-ms", sim->latency_ms,
                          "Hold every byte this long each way, as a slow link does.")
      ->capture_default_str();
  sim_command->add_option("--planner-blocks", sim->robot.controller.planner_blocks,
                          "Planner buffer (GRBL 1.1: 15 usable; grblHAL: 35 or more).")
      ->capture_default_str();
  sim_command->add_option("--rx-buffer-bytes", sim->robot.controller.rx_buffer_bytes,
                          "Serial receive buffer; bytes beyond it are dropped.")
      ->capture_default_str();
  sim_command->add_option("--acceleration", sim->robot.controller.acceleration_mm_per_s2,
                          "Acceleration along the path, mm/s^2.")
      ->capture_default_str();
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
                          "Fault: stop answering at line N (once), until the client reconnects.")
      ->group("Faults");
  sim_command->add_option("--reset-at-line", sim->robot.controller.reset_at_line,
                          "Fault: reset itself at line N (greeting; ALARM:3 if moving).")
      ->group("Faults");
  sim_command->add_option("--garble-at-line", sim->robot.controller.garble_at_line,
                          "Fault: answer line N with a garbled ok.")
      ->group("Faults");
  sim_command->add_option("--cut-status-at-line", sim->robot.controller.cut_status_at_line,
                          "Fault: cut off the first status report after line N.")
      ->group("Faults");
  sim_command->add_option("--hard-limit-at-line", sim->robot.controller.hard_limit_at_line,
                          "Fault: hit a limit switch at line N (ALARM:1).")
      ->group("Faults");
  sim_command->footer(
      "Examples:\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 --session s.h5 --out photos\n"
      "  brushlab robot sim --listen 127.0.0.1:0 --time-scale 0 --brush worn --drop-at-line 500\n"
      "  brushlab robot sim --listen 127.0.0.1:23000 --session s.h5 --out photos \\\n"
      "      --sheet-placement 1.2,-0.8,0.4 --repeatability 0.02 --brush offset-brush.json");
  sim_command->callback([sim] { RunSim(*sim); });

  // --- robot evaluate --------------------------------------------------------
  auto evaluate = std::make_shared<EvaluateArgs>();
  CLI::App* evaluate_command = robot->add_subcommand(
      "evaluate", "Print the robot link's figures, measured on the virtual robot: starvation of "
                  "the planner, kill -9 and link drops, the time-left estimate.");
  evaluate_command->add_option("--figures", evaluate->figures,
                               "Which: starvation, interruptions, time-left (comma-separated).")
      ->capture_default_str();
  evaluate_command->add_option("--plan", evaluate->plan_file,
                               "A plan file (brushlab plan) to write: starvation, and the "
                               "interruptions of brushlab write.");
  evaluate_command->add_option("--work-dir", evaluate->work_dir,
                               "Folder for the sessions, plan copies and the runs' log.")
      ->capture_default_str();
  evaluate_command->add_option("--latency-ms", evaluate->latency_ms,
                               "starvation, time-left: the link's latency each way.")
      ->capture_default_str();
  evaluate_command->add_option("--baud", evaluate->baud,
                               "starvation, time-left: the serial line's rate, bit/s (0: no "
                               "limit).")
      ->capture_default_str();
  evaluate_command->add_option("--feeds", evaluate->feeds, "starvation: draw feeds, mm/s.")
      ->delimiter(',')
      ->capture_default_str();
  evaluate_command->add_option("--interruptions", evaluate->interruptions.interruptions,
                               "interruptions: how many, per job (acquisition, writing).")
      ->capture_default_str();
  evaluate_command->add_option("--interruption-jobs", evaluate->interruption_jobs,
                               "interruptions: which jobs, acquisition (the default grid) and "
                               "writing (--plan).")
      ->delimiter(',')
      ->capture_default_str();
  evaluate_command->add_option("--writing-time-scale",
                               evaluate->interruptions.writing_time_scale,
                               "interruptions: the virtual robot's time scale when writing (0: "
                               "instant).")
      ->capture_default_str();
  evaluate_command->add_option("--budget-min", evaluate->interruptions.budget_min,
                               "interruptions: wall-clock budget per job kind, min (what was "
                               "done by then is counted).")
      ->capture_default_str();
  evaluate_command->add_option("--seed", evaluate->interruptions.seed,
                               "interruptions: seed of the delays and of kill or drop.")
      ->capture_default_str();
  evaluate_command->add_option("--time-scale", evaluate->time_left.time_scale,
                               "time-left: 0 measures in virtual time; else the virtual robot "
                               "runs in real time at this time scale (0.02: 50 times faster).")
      ->capture_default_str();
  evaluate_command->footer(
      "Examples:\n"
      "  brushlab plan 永 --model model.h5 -o yong.h5\n"
      "  brushlab robot evaluate --plan yong.h5                      # all three figures\n"
      "  brushlab robot evaluate --figures starvation --plan yong.h5 --feeds 30,45,60\n"
      "  brushlab robot evaluate --figures interruptions --interruptions 50\n"
      "  brushlab robot evaluate --figures interruptions --interruption-jobs writing --plan yong.h5\n"
      "  brushlab robot evaluate --figures time-left                 # in virtual time\n"
      "  brushlab robot evaluate --figures time-left --time-scale 0.02   # real time, 50x");
  evaluate_command->callback([evaluate] { RunEvaluate(*evaluate); });

}

}  // namespace brushlab::cli
