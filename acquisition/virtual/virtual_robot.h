#pragma once

// The virtual robot: a VirtualController served over TCP on loopback with
// the GRBL line protocol, as `brushlab robot sim --listen 127.0.0.1:PORT`.
// It serves one client at a time and keeps its state (position, ink on the
// sheets, fault counters) across connections, so that a client can lose the
// connection and resume. When a program ends (M2/M30), and when the server
// stops with ink not yet photographed, it hands what it drew to `on_photos`.

#include <atomic>
#include <functional>
#include <mutex>
#include <string>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/virtual_controller.h"
#include "datasets/session.h"

namespace brushlab {

struct VirtualRobotOptions {
  // "HOST:PORT" to listen on; port 0 picks a free one. Loopback by default.
  std::string listen = "127.0.0.1:0";
  // Simulated machine time runs this many times slower than real time:
  // 1 = real time, 0 = instant (tests).
  double time_scale = 1.0;
  // Bytes take this long each way, s (a USB-serial adapter's latency, a
  // network): 0 = none.
  double link_latency_s = 0.0;
  VirtualControllerOptions controller;
  // When set, held whenever the server changes the controller's state, so
  // that another thread (a test) can look at it safely under the same lock.
  std::mutex* state_mutex = nullptr;
  // When set, the server closes the client's connection as soon as it turns
  // true (and sets it back): a link drop chosen from outside. The machine
  // runs on with what it has.
  std::atomic<bool>* drop_connection = nullptr;
};

// The controller of a virtual robot for a session's plan (its machine
// limits, sheet placement and size, home at the park position) holding the
// brush of `profile` (its true length and placement error).
VirtualControllerOptions ControllerOptionsFor(const Plan& plan, const BrushProfile& profile);
// The same for a layout alone (the sheet of the layout's size).
VirtualControllerOptions ControllerOptionsFor(const LayoutOptions& layout,
                                              const BrushProfile& profile);

// Serves `controller` until `stop` becomes true. `on_listening` receives the
// bound "HOST:PORT" once the socket listens; `on_photos` gets the controller
// when its ink should be photographed. Throws brushlab::Error if it cannot
// listen. (options.controller is not used here: the caller made `controller`.)
void ServeVirtualRobot(const VirtualRobotOptions& options, VirtualController& controller,
                       const std::atomic<bool>& stop,
                       const std::function<void(const std::string&)>& on_listening,
                       const std::function<void(const VirtualController&)>& on_photos);

// The same over a pseudo-terminal, as a serial port: `on_listening` gets
// "serial:///dev/pts/N" for clients to open.
void ServeVirtualRobotOnTerminal(const VirtualRobotOptions& options, VirtualController& controller,
                                 const std::atomic<bool>& stop,
                                 const std::function<void(const std::string&)>& on_listening,
                                 const std::function<void(const VirtualController&)>& on_photos);

// What the virtual robot leaves for the operator when it photographs: for
// every sheet it drew on, a photo `sheet-K.jpg` (or .png), and `truth.csv`,
// one row per stroke (README, "truth.csv"): how often the brush touched
// down; the true tool point at the dwell (sheet frame, with the placement
// and repeatability errors and the sheet's placement) and the true direction
// of travel there (heading_deg, sheet frame); the true pressure and
// inclination; the true 8 vertices in the footprint frame of that true tool
// point and direction (from the brush profile by the construction of
// datasets/footprint.h, the brush's sideways offset included), and that
// offset; the errors applied; where the robot believed it was (robot frame);
// and the sheet's placement and sheet_from_robot (sheet_placement.h).
// Returns the files written.
std::vector<std::string> WriteSheetPhotosAndTruth(const VirtualController& controller,
                                                  const std::vector<SheetPlan>& sheets,
                                                  const BrushProfile& profile,
                                                  const PhotoOptions& photo,
                                                  const std::string& out_dir);

}  // namespace brushlab
