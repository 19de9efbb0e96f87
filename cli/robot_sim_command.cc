// robot sim: the virtual robot served on TCP or a pseudo-terminal
// (acquisition/virtual/virtual_robot_server.h) until Ctrl-C.

#include <iostream>
#include <memory>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/virtual_robot.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "cli/commands.h"
#include "cli/stop_on_signals.h"
#include "datasets/error.h"
#include "datasets/session.h"
#include "planner/plan_file.h"

namespace brushlab::cli {
namespace {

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
  c.sheet_placements = ParseSheetPlacements(args.sheet_placements, static_cast<int>(plan.sheets.size()));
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
  server.ServeUntil(StopFlag());
}

}  // namespace

void AddRobotSimCommand(CLI::App* robot) {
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
}

}  // namespace brushlab::cli
