#include "acquisition/virtual_controller.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <regex>
#include <sstream>

namespace brushlab {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRapidMmPerMin = 3000.0;

struct Words {
  std::map<char, double> values;
  std::vector<int> g_codes;  // G numbers in the block, times 10 (G4 -> 40)
  std::vector<int> m_codes;
  bool Has(char c) const { return values.count(c) > 0; }
};

// Splits a block into words; returns an error number (GRBL 1.1) or 0.
int ParseWords(const std::string& block, Words* words) {
  std::size_t i = 0;
  while (i < block.size()) {
    const char letter = static_cast<char>(std::toupper(static_cast<unsigned char>(block[i])));
    if (std::isspace(static_cast<unsigned char>(letter))) {
      ++i;
      continue;
    }
    if (!std::isalpha(static_cast<unsigned char>(letter))) return 1;
    ++i;
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(block.substr(i), &used);
    } catch (const std::exception&) {
      return 2;
    }
    i += used;
    if (letter == 'G') {
      words->g_codes.push_back(static_cast<int>(std::lround(value * 10)));
    } else if (letter == 'M') {
      words->m_codes.push_back(static_cast<int>(std::lround(value)));
    } else if (letter == 'N') {
      // line number: ignored
    } else if (std::string("XYZABCFP").find(letter) == std::string::npos) {
      return 20;  // a word this machine does not know
    } else {
      if (words->Has(letter)) return 25;  // repeated word
      words->values[letter] = value;
    }
  }
  return 0;
}

std::string Fixed3(double v) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << v;
  return out.str();
}

}  // namespace

VirtualController::VirtualController(const VirtualControllerOptions& options)
    : options_(options), rng_(options.seed) {
  pose_.x = options.home_x_mm;
  pose_.y = options.home_y_mm;
  pose_.z = options.home_z_mm;
}

int VirtualController::TouchdownsOf(int stroke) const {
  const auto it = strokes_.find(stroke);
  return it == strokes_.end() ? 0 : it->second.touchdowns;
}

std::string VirtualController::StatusReport() const {
  std::string state = alarm_ ? "Alarm" : hold_ ? "Hold:0" : "Idle";
  return "<" + state + "|MPos:" + Fixed3(pose_.x) + "," + Fixed3(pose_.y) + "," +
         Fixed3(pose_.z) + "," + Fixed3(pose_.a) + "," + Fixed3(pose_.b) + "," +
         Fixed3(pose_.c) + "|FS:" + Fixed3(feed_mm_per_min_) + ",0>";
}

std::optional<std::string> VirtualController::OnRealtime(char byte) {
  switch (byte) {
    case '?': return StatusReport();
    case '!': hold_ = true; return std::nullopt;
    case '~': hold_ = false; return std::nullopt;
    case '\x18':
      // Soft reset: modal state back to defaults, position kept (the
      // simulated machine is never mid-move between lines), greeting again.
      hold_ = false;
      absolute_ = true;
      inverse_time_ = false;
      feed_mm_per_min_ = 0.0;
      in_contact_ = false;
      return Greeting();
    default: return std::nullopt;
  }
}

ControllerReaction VirtualController::OnLine(const std::string& raw) {
  ControllerReaction reaction;
  ++lines_received_;
  if (options_.drop_at_line > 0 && lines_received_ == options_.drop_at_line && !drop_fired_) {
    drop_fired_ = true;
    reaction.drop_connection = true;
    return reaction;
  }
  if (options_.stall_at_line > 0 && lines_received_ >= options_.stall_at_line && !stall_fired_) {
    stall_fired_ = true;
    reaction.stall = true;
    return reaction;
  }
  if (options_.error_at_line > 0 && lines_received_ == options_.error_at_line && !error_fired_) {
    error_fired_ = true;
    reaction.replies.push_back("error:20");
    return reaction;
  }

  // Comments name the stroke and sheet that follow.
  static const std::regex kStroke(R"(\(\s*stroke\s+([0-9]+)[^)]*sheet\s+([0-9]+))",
                                  std::regex::icase);
  std::smatch m;
  if (std::regex_search(raw, m, kStroke)) {
    StartStroke(std::stoi(m[1].str()), std::stoi(m[2].str()));
  }
  // Strip comments: (...) and ; to the end of the line.
  std::string code;
  int depth = 0;
  for (char c : raw) {
    if (c == ';' && depth == 0) break;
    if (c == '(') ++depth;
    else if (c == ')' && depth > 0) --depth;
    else if (depth == 0) code += c;
  }
  while (!code.empty() && std::isspace(static_cast<unsigned char>(code.back()))) code.pop_back();
  std::size_t start = 0;
  while (start < code.size() && std::isspace(static_cast<unsigned char>(code[start]))) ++start;
  code = code.substr(start);
  if (code.empty()) {
    reaction.replies.push_back("ok");
    return reaction;
  }
  const std::optional<std::string> error = Execute(code, &reaction.busy_s);
  reaction.replies.push_back(error ? *error : "ok");
  return reaction;
}

std::optional<std::string> VirtualController::Execute(const std::string& code, double* busy_s) {
  if (code.front() == '$') {
    if (code == "$H") {
      alarm_ = false;
      in_contact_ = false;
      const double travel = std::hypot(pose_.x - options_.home_x_mm, pose_.y - options_.home_y_mm);
      pose_ = Pose6{options_.home_x_mm, options_.home_y_mm, options_.home_z_mm, 0, 0, pose_.c};
      *busy_s += travel / kRapidMmPerMin * 60.0;
      return std::nullopt;
    }
    if (code == "$X") {
      alarm_ = false;
      return std::nullopt;
    }
    if (code == "$$" || code == "$I" || code == "$G" || code == "$#") return std::nullopt;
    return "error:3";
  }
  if (alarm_) return "error:9";
  Words words;
  if (const int e = ParseWords(code, &words)) return "error:" + std::to_string(e);

  int motion = -1;  // 0, 10 (G0, G1), 40 (G4)
  for (int g : words.g_codes) {
    switch (g) {
      case 0: case 10: motion = g; break;
      case 40: motion = 40; break;
      case 210: break;  // G21 mm
      case 200: return "error:20";  // inches: not on this machine
      case 900: absolute_ = true; break;
      case 910: absolute_ = false; break;
      case 930: inverse_time_ = true; break;
      case 940: inverse_time_ = false; break;
      case 170: case 490: case 540: case 800: break;  // plane, no-op modal codes
      default: return "error:20";
    }
  }
  for (int mc : words.m_codes) {
    switch (mc) {
      case 0: case 1: break;  // program pause (the operator changes the sheet)
      case 2: case 30: program_ended_ = true; break;
      case 3: case 4: case 5: break;
      default: return "error:20";
    }
  }
  if (words.Has('F')) {
    if (!(words.values['F'] > 0)) return "error:2";
    feed_mm_per_min_ = words.values['F'];
  }
  if (motion == 40) {
    if (!words.Has('P') || words.values['P'] < 0) return "error:2";
    Dwell(words.values['P']);
    *busy_s += words.values['P'];
    return std::nullopt;
  }
  const bool has_axis = words.Has('X') || words.Has('Y') || words.Has('Z') || words.Has('A') ||
                        words.Has('B') || words.Has('C');
  if (motion < 0 && has_axis) return "error:20";  // no modal motion kept, on purpose
  if (motion < 0) return std::nullopt;
  Pose6 target = pose_;
  const auto axis = [&](char letter, double current) {
    if (!words.Has(letter)) return current;
    return absolute_ ? words.values[letter] : current + words.values[letter];
  };
  target.x = axis('X', pose_.x);
  target.y = axis('Y', pose_.y);
  target.z = axis('Z', pose_.z);
  target.a = axis('A', pose_.a);
  target.b = axis('B', pose_.b);
  target.c = axis('C', pose_.c);
  if (target.x < options_.min_x_mm || target.x > options_.max_x_mm ||
      target.y < options_.min_y_mm || target.y > options_.max_y_mm ||
      target.z < options_.min_z_mm || target.z > options_.max_z_mm ||
      std::abs(target.a) > options_.max_tilt_deg || std::abs(target.b) > options_.max_tilt_deg) {
    return "error:15";
  }
  if (motion == 10 && feed_mm_per_min_ <= 0) return "error:22";
  MoveTo(target, feed_mm_per_min_, motion == 0, busy_s);
  return std::nullopt;
}

void VirtualController::StartStroke(int stroke, int sheet) {
  stroke_ = stroke;
  sheet_ = sheet;
  stroke_heading_deg_.reset();
  std::normal_distribution<double> along(0.0, 1.0), across(0.0, 1.0);
  error_along_ = options_.placement_sigma_along_mm * along(rng_);
  error_across_ = options_.placement_sigma_across_mm * across(rng_);
  DrawnStroke& drawn = strokes_[stroke];
  drawn.stroke = stroke;
  drawn.sheet = sheet;
}

void VirtualController::MoveTo(const Pose6& target, double feed, bool rapid, double* busy_s) {
  const double dx = target.x - pose_.x, dy = target.y - pose_.y, dz = target.z - pose_.z;
  const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double turn = std::max({std::abs(target.a - pose_.a), std::abs(target.b - pose_.b),
                                std::abs(target.c - pose_.c)});
  // Machine time: G93 F is 1/minutes; G94 F is mm/min, or deg/min for a
  // rotary-only move (as LinuxCNC reads it).
  double minutes;
  if (rapid) {
    minutes = std::max(distance, turn) / kRapidMmPerMin;
  } else if (inverse_time_) {
    minutes = 1.0 / feed;
  } else {
    minutes = (distance > 1e-9 ? distance : turn) / feed;
  }
  *busy_s += minutes * 60.0;

  const bool moving_xy = std::hypot(dx, dy) > 1e-9;
  const double heading = moving_xy ? std::atan2(dy, dx) * 180.0 / kPi : heading_deg_;
  const int steps = std::max(
      1, static_cast<int>(std::ceil(std::max(distance / options_.sample_step_mm, turn / 0.5))));
  const Pose6 from = pose_;
  for (int i = 1; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    Pose6 p;
    p.x = from.x + t * dx;
    p.y = from.y + t * dy;
    p.z = from.z + t * dz;
    p.a = from.a + t * (target.a - from.a);
    p.b = from.b + t * (target.b - from.b);
    p.c = from.c + t * (target.c - from.c);
    Sample(p, heading, moving_xy);
  }
  pose_ = target;
  if (moving_xy) heading_deg_ = heading;
}

void VirtualController::Sample(const Pose6& p, double heading_deg, bool moving_xy) {
  const Axis3 axis = BrushAxis({p.a, p.b});
  const double tip_z = p.z - options_.brush_length_mm * axis.z;
  if (tip_z >= 0.0) {
    in_contact_ = false;
    return;
  }
  const double sheet_x = p.x - options_.sheet_origin_x_mm;
  const double sheet_y = p.y - options_.sheet_origin_y_mm;
  if (stroke_ < 0 || sheet_x < 0 || sheet_y < 0 || sheet_x > options_.sheet_width_mm ||
      sheet_y > options_.sheet_height_mm) {
    in_contact_ = false;  // the ink well or the blotting pad: no ink on the sheet
    return;
  }
  // The heading of a stationary brush is the way it leans.
  const double heading = moving_xy ? heading_deg : (in_contact_ ? heading_deg_ : LeanAzimuthDeg(axis));
  if (!stroke_heading_deg_) stroke_heading_deg_ = heading;
  const double h = *stroke_heading_deg_ * kPi / 180.0;
  const double ex = error_along_ * std::cos(h) + error_across_ * std::sin(h);
  const double ey = error_along_ * std::sin(h) - error_across_ * std::cos(h);
  ContactSample sample;
  sample.x_mm = sheet_x + ex;
  sample.y_mm = sheet_y + ey;
  sample.pressure_mm = -tip_z;
  sample.inclination_deg = InclinationDeg(axis);
  sample.heading_deg = heading;
  sample.dwell_s = 0.0;
  std::vector<InkTrace>& traces = ink_[sheet_];
  if (!in_contact_) {
    traces.push_back(InkTrace{stroke_, {}});
    ++strokes_[stroke_].touchdowns;
    in_contact_ = true;
  }
  traces.back().samples.push_back(sample);
  heading_deg_ = heading;
  DrawnStroke& drawn = strokes_[stroke_];
  drawn.error_along_mm = error_along_;
  drawn.error_across_mm = error_across_;
}

void VirtualController::Dwell(double seconds) {
  if (!in_contact_ || stroke_ < 0) return;
  std::vector<InkTrace>& traces = ink_[sheet_];
  if (traces.empty() || traces.back().samples.empty()) return;
  ContactSample& last = traces.back().samples.back();
  last.dwell_s += seconds;
  DrawnStroke& drawn = strokes_[stroke_];
  if (!drawn.dwelt) {
    drawn.dwelt = true;
    drawn.dwell_x_mm = last.x_mm;
    drawn.dwell_y_mm = last.y_mm;
    drawn.pressure_mm = last.pressure_mm;
    drawn.inclination_deg = last.inclination_deg;
    drawn.heading_deg = last.heading_deg;
  }
  drawn.dwell_s += seconds;
}

}  // namespace brushlab
