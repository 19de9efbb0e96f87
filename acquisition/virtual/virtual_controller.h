#pragma once

// The virtual robot's controller: a GRBL 1.1 controller as its interface and
// commands documents describe it, plus what the brush leaves on the paper.
// No sockets here (virtual_robot.h serves it over TCP or a pseudo-terminal),
// so that it can be tested byte by byte.
//
// The protocol. Bytes arrive through a serial receive buffer of
// rx_buffer_bytes (a ring: one byte less usable) that drops what overflows;
// the real-time bytes `?` `!` `~` and Ctrl-X are picked out as they arrive
// and take no room. The protocol loop takes one line at a time (comments and
// spaces stripped, at most line_buffer_bytes, else error:11), answers `ok`
// once a motion line is parsed into the planner buffer of planner_blocks (a
// line that finds it full waits, and the bytes behind it stay in the receive
// buffer), and `error:N` with GRBL's numbers for what it refuses. G4, M0,
// M2 and $H wait until every motion before them has run (their `ok` comes
// after); M0 then holds the feed until `~`. The greeting comes on connect
// and after every reset; a soft reset while the machine moves raises
// ALARM:3 (the position may be lost), at a standstill it keeps the position.
// Soft limits: a target beyond travel stops the machine under control,
// flushes the planner and raises ALARM:2 ("Reset to continue"). In alarm,
// G-code is refused with error:9 until $X or $H. Status reports follow
// GRBL's format, with the buffer states: `<Run|MPos:...|Bf:12,64|FS:600,0>`.
//
// The motion. Machine time passes only in Advance (or RunUntilIdle); blocks
// run in order at their feed with one acceleration along the path, corners
// taken at GRBL's junction-deviation speed, and the planner can only look
// ahead as far as its buffer: with few blocks queued it must plan to stop at
// the end of the last one. That is how a sender that cannot keep the buffer
// filled starves the machine: the brush slows on the paper although the
// program asks for its feed, and stops on it when the buffer runs dry
// (stats().starved_moments). A block that ends inside a time step hands the
// rest of the step to the next one, so that short segments do not each
// lose part of a step.
//
// The brush follows the pose convention of kinematics.h, every block
// interpolated linearly in X Y Z A B C (as a trivial-kinematics machine
// does); wherever the tip of the undeformed brush (brush_length_mm below the
// tool point along the brush axis) is below the paper (z < 0), the brush is
// in contact with pressure = -tip z, and an ink sample is recorded at the
// tool point's projection. Strokes and sheets are told by the program's
// comments "(stroke N: ..., sheet K)": ink belongs to the stroke named last
// before its block was parsed (stroke -1 and sheet 0 when no comment named
// one: a sender that strips comments still draws). Each stroke gets a random placement error
// (along and across its first direction of travel) applied to everything
// drawn while it is current, so the reference line is drawn where the brush
// really stopped. On top of it comes the robot's own repeatability, an
// isotropic random shift per stroke. The sheets may lie off and turned on
// the bed (sheet_placement.h): the brush draws where the machine frame says
// and its ink lands, in the sheet's own frame, through each sheet's
// sheet_from_robot.

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/kinematics.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/sheet_renderer.h"

namespace brushlab {

// Below this inclination the brush's lean azimuth is set by the rounding of
// A and B rather than by a lean (the reference lines are drawn at 0 deg),
// deg.
inline constexpr double kVerticalLeanDeg = 0.5;

struct VirtualControllerOptions {
  // Machine travel, mm and degrees. A target outside is a soft-limit alarm
  // (ALARM:2) when soft_limits is on, else the axes stop at the limits'
  // switches as a hard limit (ALARM:1).
  double min_x_mm = 0.0, max_x_mm = 500.0;
  double min_y_mm = 0.0, max_y_mm = 400.0;
  double min_z_mm = -20.0, max_z_mm = 200.0;
  double max_tilt_deg = 70.0;  // |A|, |B|
  // GRBL $20: soft limits on.
  bool soft_limits = true;
  // Where each sheet's lower-left corner lies in the machine frame, and its
  // size, mm. Contact off the sheet (ink well, blotting pad) leaves no ink.
  double sheet_origin_x_mm = 40.0;
  double sheet_origin_y_mm = 50.0;
  double sheet_width_mm = 420.0;
  double sheet_height_mm = 297.0;
  // Tool point to tip of the real (true) brush, mm.
  double brush_length_mm = 40.0;
  // Placement error of the robot, standard deviation per stroke, mm.
  double placement_sigma_along_mm = 0.0;
  double placement_sigma_across_mm = 0.0;
  // The robot's repeatability: an isotropic random shift per stroke,
  // standard deviation per axis, mm (drawn from its own random stream, so
  // that the placement errors stay those of `seed` without it).
  double repeatability_sigma_mm = 0.0;
  // Where each sheet really lies against the plan's sheet origin
  // (sheet_placement.h): none = every sheet exact, one = every sheet, else
  // per sheet (a sheet beyond the list lies exact).
  std::vector<SheetPlacement> sheet_placements;
  // Ink samples every this much travel of the tool point, mm.
  double sample_step_mm = 0.1;
  // What turns the footprint of a brush moving in contact. A tilted brush's
  // hairs hang from the handle and its tip lies where the axis points, held
  // on the paper by friction: the footprint lies along the way the handle
  // leans (its azimuth, as standing still), and turns as A/B turn through a
  // block (follow_lean = true). false: it turns at once to each block's
  // direction of travel, about the tool point (the footprint's centre, up to
  // 30 mm behind it, jumps sideways within one ink sample: no brush does).
  // A brush within kVerticalLeanDeg of vertical has no lean and takes the
  // direction of travel either way.
  bool follow_lean = true;
  // Home position (after $H), machine frame.
  double home_x_mm = 0.0, home_y_mm = 0.0, home_z_mm = 100.0;

  // Planner blocks the sender can fill: GRBL 1.1 has 16, one kept free, so
  // its status says Bf:15 when empty (grblHAL: 35 or more).
  int planner_blocks = 15;
  // Serial receive buffer, bytes: GRBL 1.1 on an ATmega328p has 128.
  int rx_buffer_bytes = 128;
  // Longest line after comments and spaces are stripped, bytes with its
  // end (GRBL LINE_BUFFER_SIZE 80; grblHAL 256).
  int line_buffer_bytes = 80;
  // Acceleration along the path, mm/s² (deg/s² for a turn-only move).
  double acceleration_mm_per_s2 = 500.0;
  // G0 rate, mm/min.
  double rapid_mm_per_min = 3000.0;
  // GRBL $11, mm.
  double junction_deviation_mm = 0.01;
  // Step of the motion's time integration, s.
  double time_step_s = 0.001;

  std::uint64_t seed = 1;
  // Fault injection, by the number of lines received (1-based; 0 = never),
  // each fired once: close the connection on receiving line N (that line and
  // what follows it in the receive buffer are lost, the planner runs on);
  // answer error:20 to line N; stop answering from line N until the client
  // reconnects; reset itself at line N (as a brown-out: greeting, ALARM:3 if
  // moving); answer line N with a garbled `ok`; cut off the first status
  // report after line N; hit a limit switch at line N (ALARM:1).
  int drop_at_line = 0;
  int error_at_line = 0;
  int stall_at_line = 0;
  int reset_at_line = 0;
  int garble_at_line = 0;
  int cut_status_at_line = 0;
  int hard_limit_at_line = 0;

  void Check() const;
};

struct Pose6 {
  double x = 0, y = 0, z = 0, a = 0, b = 0, c = 0;
};

// The truth about one drawn stroke, for the ground-truth file.
struct DrawnStroke {
  int stroke = -1;
  int sheet = 0;
  // Times the brush touched down while this stroke was current (the stroke
  // body and its reference line: 2 for a complete grid stroke).
  int touchdowns = 0;
  // Dwell: the tool point's true position (sheet frame) and the true
  // pressure and inclination there; valid once the stroke dwelt in contact.
  bool dwelt = false;
  double dwell_x_mm = 0, dwell_y_mm = 0;
  double pressure_mm = 0, inclination_deg = 0, heading_deg = 0, dwell_s = 0;
  // The placement error applied, mm.
  double error_along_mm = 0, error_across_mm = 0;
  // The repeatability shift applied, sheet frame, mm.
  double repeat_x_mm = 0, repeat_y_mm = 0;
  // Where the robot believed the tool point was at the dwell, and its
  // direction of travel there: robot frame (sheet_placement.h), mm, deg.
  double robot_x_mm = 0, robot_y_mm = 0, robot_heading_deg = 0;
};

// How the link and the planner fared, over the controller's life.
struct ControllerStats {
  double machine_time_s = 0.0;
  // Brush on the sheet while a block runs (dwells, pauses and starved
  // standstills not counted), s.
  double brush_down_s = 0.0;
  // Starvation: the planner ran empty with the brush on the sheet and the
  // next line it took was more motion (not a dwell, pause, homing or the
  // program's end), so the brush stood still on the paper waiting for the
  // sender: how often, and how long it stood in all, s. A corner the
  // planner must stop at is not starvation (the planner is not empty
  // there), nor is the planner running empty before a dwell.
  int starved_moments = 0;
  double starved_s = 0.0;
  // Slowed: the brush on the sheet, moving slower than it could have had
  // the sender queued more path (the planner has room, no line waits, and
  // it must plan to stop at the end of what it holds): the blocks that ran
  // so at some point, and the time in all, s. The mild form of starvation,
  // before the planner runs empty; corners slow the machine either way and
  // are not counted.
  int slowed_blocks = 0;
  double slowed_s = 0.0;
  // Bytes the receive buffer dropped, and its fullest, bytes.
  std::int64_t rx_bytes_dropped = 0;
  int rx_max_bytes = 0;
  int max_blocks_queued = 0;
  std::int64_t lines_received = 0;
};

class VirtualController {
 public:
  explicit VirtualController(const VirtualControllerOptions& options);

  // Bytes from the link, in order. The greeting is not sent here: the
  // server sends Greeting() when a client connects.
  void Receive(std::string_view bytes);
  // Lets `seconds` of machine time pass.
  void Advance(double seconds);
  // Runs until the machine waits for input, for `~` or for a reset,
  // regardless of time (the virtual robot's instant mode). Returns the
  // machine time that passed, s.
  double RunUntilIdle();
  // What the controller sent since the last call, lines ended by "\r\n".
  std::string TakeOutput();
  // The client went away (the stall fault ends with it, and so does a line
  // it left unfinished).
  void OnDisconnect();

  // Sends `line` and its line end as fast as the receive buffer takes it,
  // runs until idle and returns what the controller said (its `ok` or
  // `error:N`, messages): the protocol in process, for tests and for
  // writing a program in one go.
  std::vector<std::string> ExecuteLine(const std::string& line);

  std::string StatusReport();
  static std::string Greeting() { return "Grbl 1.1h ['$' for help]"; }

  const VirtualControllerOptions& options() const { return options_; }
  const Pose6& pose() const { return pose_; }
  int lines_received() const { return static_cast<int>(stats_.lines_received); }
  bool program_ended() const { return program_ended_; }
  // The drop fault fired: the server closes the connection. Cleared by the
  // call.
  bool TakeDropRequest();
  const ControllerStats& stats() const { return stats_; }
  // sheet_from_robot of `sheet` (sheet_placement.h) under the options.
  Rigid2 SheetFromRobotOf(int sheet) const;
  // Blocks in the planner now (the one running included).
  int blocks_queued() const { return static_cast<int>(planner_.size()); }
  // Nothing to run and no line waiting (machine time may jump ahead).
  bool Idle() const { return planner_.empty() && pending_.empty(); }
  // Ink per sheet, per stroke (contact runs of strokes, in drawing order).
  const std::map<int, std::vector<InkTrace>>& ink() const { return ink_; }
  const std::map<int, DrawnStroke>& strokes() const { return strokes_; }
  // Lifetime counts, to check resumption: total touch-downs per stroke.
  int TouchdownsOf(int stroke) const;

 private:
  struct Block {
    Pose6 from, to;
    double length = 0.0;         // mm, or deg for a turn-only move
    double nominal_speed = 0.0;  // per s
    double direction[3] = {0, 0, 0};
    bool has_direction = false;
    double travelled = 0.0;
    int samples = 1;       // ink samples along the block
    int next_sample = 1;   // the next one to take, 1-based
    double heading_deg = 0.0;
    bool moving_xy = false;
    int stroke = -1, sheet = 0;
    // The entry speed its junction with the block before allows, per s.
    double max_entry_speed = 0.0;
    // Run slower, at some step, than more queued path would have allowed.
    bool slowed = false;
  };
  // A line the protocol loop has taken but not yet answered.
  struct Pending {
    enum class Kind { kNone, kBlock, kDwell, kPause, kEnd, kHome };
    Kind kind = Kind::kNone;
    Block block;
    double dwell_s = 0.0;
    bool started = false;  // kDwell: counting down; kHome: moving
    double elapsed_s = 0.0;  // kDwell
  };

  void OnRealtime(char byte);
  void Emit(const std::string& line) { output_ += line + "\r\n"; }
  // `ok` and `error:N`: the answers a sender counts.
  void EmitAnswer(const std::string& answer);
  // Takes lines while it can; returns when it waits (planner full, sync,
  // alarm, stall) or has no complete line.
  void ProcessInput();
  bool ResolvePending();
  void HandleLine(const std::string& raw);
  std::optional<std::string> HandleSystemCommand(const std::string& code);
  std::optional<std::string> HandleGcode(const std::string& code);
  bool MakeBlock(const Pose6& target, bool rapid, Block* block) const;
  bool WithinTravel(const Pose6& p) const;
  void PushBlock(Block block);
  // The fastest the running block may go at the end of a step of `dt` so
  // that the machine can still stop by the end of the planned path;
  // `had_more`: as if, where the planner has room and no line waits, the
  // sender had queued more path at the last block's feed.
  double AllowedSpeed(double dt, bool had_more) const;
  // Runs the front block for at most `dt`; returns the time used (less
  // when the block ends within it).
  double RunMotion(double dt);
  // Starvation bookkeeping when a block enters an empty planner.
  void OnBlockQueued();
  void FinishBlock();
  void SoftReset(bool self);
  void RaiseAlarm(int code, bool needs_reset);
  bool BrushOnSheet(const Pose6& p) const;
  void Sample(const Pose6& p, double heading_deg, bool moving_xy);
  void Dwell(double seconds);
  void StartStroke(int stroke, int sheet);
  bool Moving() const { return !planner_.empty() && speed_ > 1e-9; }
  bool Busy() const;

  VirtualControllerOptions options_;
  std::mt19937_64 rng_;
  std::mt19937_64 repeat_rng_;
  Pose6 pose_;
  // Where the parsed program has brought the machine (the end of the last
  // planned block): targets of relative moves start here.
  Pose6 planned_;
  // Modal state.
  bool absolute_ = true;
  bool inverse_time_ = false;
  bool inch_ = false;
  int motion_mode_ = 0;
  double feed_ = 0.0;  // mm/min, or 1/min in G93
  // Buffers.
  std::string rx_;
  // The line the protocol loop is reading (raw, with its comments).
  std::string line_;
  std::string output_;
  std::deque<Block> planner_;
  // Lines taken and not yet answered, in order (a line may hold a move and
  // then a pause).
  std::deque<Pending> pending_;
  double speed_ = 0.0;  // along the running block, per s
  // Machine time at which the planner ran empty with the brush on the
  // sheet, while it is not yet known whether motion or a dwell follows.
  std::optional<double> empty_since_s_;
  // States.
  bool hold_ = false;           // feed hold (decelerating, or complete)
  bool alarm_ = false;          // G-code locked until $X / $H
  bool wait_reset_ = false;     // after ALARM:1/2: nothing until Ctrl-X
  bool soft_limit_stop_ = false;  // stopping under control for ALARM:2
  bool program_ended_ = false;
  bool stalled_ = false;
  bool drop_request_ = false;
  bool cut_next_status_ = false;
  bool garble_next_ok_ = false;
  bool drop_fired_ = false, error_fired_ = false, stall_fired_ = false, reset_fired_ = false,
       garble_fired_ = false, cut_fired_ = false, limit_fired_ = false;
  // The stroke and sheet named last by the parsed program, and the one ink
  // goes to now.
  int parse_stroke_ = -1;
  int parse_sheet_ = 0;
  int stroke_ = -1;
  int sheet_ = 0;
  bool in_contact_ = false;
  double heading_deg_ = 90.0;
  std::optional<double> stroke_heading_deg_;
  double error_along_ = 0.0, error_across_ = 0.0;
  double repeat_x_ = 0.0, repeat_y_ = 0.0;
  // The last ink sample in the robot frame (position, heading).
  double last_robot_x_ = 0.0, last_robot_y_ = 0.0, last_robot_heading_deg_ = 0.0;
  std::map<int, std::vector<InkTrace>> ink_;
  std::map<int, DrawnStroke> strokes_;
  ControllerStats stats_;
};

}  // namespace brushlab
