#pragma once

// The virtual robot's controller: what a GRBL controller does with each line
// and real-time byte, plus what the brush leaves on the paper. No sockets
// here (virtual_robot.h serves it over TCP), so that it can be tested line by
// line.
//
// Motion follows the pose convention of kinematics.h. Every G0/G1 is
// interpolated linearly in X Y Z A B C (as a trivial-kinematics machine
// does); wherever the tip of the undeformed brush (brush_length_mm below the
// tool point along the brush axis) is below the paper (z < 0), the brush is
// in contact with pressure = -tip z, and an ink sample is recorded at the
// tool point's projection. Strokes and sheets are told by the program's
// comments "(stroke N: ..., sheet K)": ink belongs to the stroke named last.
// Each stroke gets a random placement error (along and across its first
// direction of travel) applied to everything drawn while it is current, so
// the reference line is drawn where the brush really stopped.

#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "acquisition/kinematics.h"
#include "acquisition/sheet_renderer.h"

namespace brushlab {

struct VirtualControllerOptions {
  // Machine travel, mm and degrees; a target outside is refused with
  // error:15 (target exceeds machine travel).
  double min_x_mm = 0.0, max_x_mm = 500.0;
  double min_y_mm = 0.0, max_y_mm = 400.0;
  double min_z_mm = -20.0, max_z_mm = 200.0;
  double max_tilt_deg = 70.0;  // |A|, |B|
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
  // Ink samples every this much travel of the tool point, mm.
  double sample_step_mm = 0.1;
  // Home position (after $H), machine frame.
  double home_x_mm = 0.0, home_y_mm = 0.0, home_z_mm = 100.0;
  std::uint64_t seed = 1;
  // Fault injection, by the number of lines received (1-based; 0 = never):
  // close the connection on receiving line N; answer error:20 to line N;
  // stop answering from line N on. Each fires once.
  int drop_at_line = 0;
  int error_at_line = 0;
  int stall_at_line = 0;
};

struct Pose6 {
  double x = 0, y = 0, z = 0, a = 0, b = 0, c = 0;
};

// What the controller does with one line.
struct ControllerReaction {
  // Lines to send back ("ok", "error:N", ...), after `busy_s` of simulated
  // machine time (motion and dwell) has passed.
  std::vector<std::string> replies;
  double busy_s = 0.0;
  // Fault injection: close the connection / never answer.
  bool drop_connection = false;
  bool stall = false;
};

// The truth about one drawn stroke, for the ground-truth file.
struct DrawnStroke {
  int stroke = -1;
  int sheet = 0;
  // Times the brush touched down while this stroke was current (the stroke
  // body and its reference line: 2 for a complete stroke).
  int touchdowns = 0;
  // Dwell: the tool point's true position (sheet frame) and the true
  // pressure and inclination there; valid once the stroke dwelt in contact.
  bool dwelt = false;
  double dwell_x_mm = 0, dwell_y_mm = 0;
  double pressure_mm = 0, inclination_deg = 0, heading_deg = 0, dwell_s = 0;
  // The placement error applied, mm.
  double error_along_mm = 0, error_across_mm = 0;
};

class VirtualController {
 public:
  explicit VirtualController(const VirtualControllerOptions& options);

  // One received line (without its line end).
  ControllerReaction OnLine(const std::string& line);
  // A real-time byte: '?' returns a status report to send; '!' holds, '~'
  // resumes, 0x18 resets (flushes the modal state, keeps the position).
  std::optional<std::string> OnRealtime(char byte);
  std::string StatusReport() const;
  static std::string Greeting() { return "Grbl 1.1h ['$' for help]"; }

  const Pose6& pose() const { return pose_; }
  int lines_received() const { return lines_received_; }
  bool program_ended() const { return program_ended_; }
  // Ink per sheet, per stroke (contact runs of strokes, in drawing order).
  const std::map<int, std::vector<InkTrace>>& ink() const { return ink_; }
  const std::map<int, DrawnStroke>& strokes() const { return strokes_; }
  // Lifetime counts, to check resumption: total touch-downs per stroke.
  int TouchdownsOf(int stroke) const;

 private:
  std::optional<std::string> Execute(const std::string& code, double* busy_s);
  void MoveTo(const Pose6& target, double feed_mm_per_min, bool rapid, double* busy_s);
  void Sample(const Pose6& p, double heading_deg, bool moving_xy);
  void Dwell(double seconds);
  void StartStroke(int stroke, int sheet);

  VirtualControllerOptions options_;
  std::mt19937_64 rng_;
  Pose6 pose_;
  bool absolute_ = true;
  bool inverse_time_ = false;
  double feed_mm_per_min_ = 0.0;
  bool hold_ = false;
  bool alarm_ = false;
  bool program_ended_ = false;
  int lines_received_ = 0;
  bool drop_fired_ = false, error_fired_ = false, stall_fired_ = false;
  // The stroke and sheet ink goes to.
  int stroke_ = -1;
  int sheet_ = 0;
  bool in_contact_ = false;
  double heading_deg_ = 90.0;
  std::optional<double> stroke_heading_deg_;
  double error_along_ = 0.0, error_across_ = 0.0;
  std::map<int, std::vector<InkTrace>> ink_;
  std::map<int, DrawnStroke> strokes_;
};

}  // namespace brushlab
