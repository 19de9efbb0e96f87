#include "acquisition/virtual/virtual_controller.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <regex>
#include <sstream>

#include "acquisition/motion_time.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr double kInchMm = 25.4;

struct Words {
  std::map<char, double> values;
  std::vector<int> g_codes;  // G numbers in the block, times 10 (G4 -> 40)
  std::vector<int> m_codes;
  bool Has(char c) const { return values.count(c) > 0; }
};

// Splits a block (upper case, no spaces) into words; returns an error
// number (GRBL 1.1) or 0.
int ParseWords(const std::string& block, Words* words) {
  std::size_t i = 0;
  while (i < block.size()) {
    const char letter = block[i];
    if (!std::isalpha(static_cast<unsigned char>(letter))) return 1;
    ++i;
    double value = 0.0;
    const std::size_t used = ReadGcodeNumber(block, i, &value);
    if (used == 0) return 2;
    i += used;
    if (letter == 'G') {
      const double tenths = value * 10;
      if (std::abs(tenths - std::round(tenths)) > 1e-6) return 20;
      words->g_codes.push_back(static_cast<int>(std::lround(tenths)));
    } else if (letter == 'M') {
      if (std::abs(value - std::round(value)) > 1e-9) return 20;
      words->m_codes.push_back(static_cast<int>(std::lround(value)));
    } else if (letter == 'N') {
      if (value < 0 || std::abs(value - std::round(value)) > 1e-9) return 27;
    } else if (std::string("XYZABCFPST").find(letter) == std::string::npos) {
      return 20;  // a word this machine does not know
    } else {
      if (words->Has(letter)) return 25;
      words->values[letter] = value;
    }
  }
  return 0;
}

std::string Fixed3(double v) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << (std::abs(v) < 5e-4 ? 0.0 : v);
  return out.str();
}

bool IsRealtime(char c) {
  return c == '?' || c == '!' || c == '~' || c == '\x18' || static_cast<unsigned char>(c) >= 0x80;
}

}  // namespace

void VirtualControllerOptions::Check() const {
  if (planner_blocks < 1) throw Error("planner_blocks must be at least 1");
  if (rx_buffer_bytes < 2) throw Error("rx_buffer_bytes must be at least 2");
  if (line_buffer_bytes < 2) throw Error("line_buffer_bytes must be at least 2");
  if (!(acceleration_mm_per_s2 > 0)) throw Error("acceleration_mm_per_s2 must be > 0");
  if (!(rapid_mm_per_min > 0)) throw Error("rapid_mm_per_min must be > 0");
  if (!(junction_deviation_mm >= 0)) throw Error("junction_deviation_mm must be >= 0");
  if (!(time_step_s > 0 && time_step_s <= 0.05)) throw Error("time_step_s must be in (0, 0.05]");
  if (!(sample_step_mm > 0)) throw Error("sample_step_mm must be > 0");
  if (!(repeatability_sigma_mm >= 0 && repeatability_sigma_mm <= 10)) {
    throw Error("repeatability_sigma_mm must be in [0, 10]");
  }
  for (const SheetPlacement& p : sheet_placements) p.Check();
}

VirtualController::VirtualController(const VirtualControllerOptions& options)
    // The repeatability's stream is the seed's, mixed (SplitMix64's
    // increment), so that it does not repeat the placement errors' draws.
    : options_(options), rng_(options.seed), repeat_rng_(options.seed ^ 0x9E3779B97F4A7C15ull) {
  options_.Check();
  pose_.x = options.home_x_mm;
  pose_.y = options.home_y_mm;
  pose_.z = options.home_z_mm;
  planned_ = pose_;
}

int VirtualController::TouchdownsOf(int stroke) const {
  const auto it = strokes_.find(stroke);
  return it == strokes_.end() ? 0 : it->second.touchdowns;
}

bool VirtualController::Busy() const { return !planner_.empty() || hold_; }

std::string VirtualController::StatusReport() {
  std::string state;
  if (alarm_ || wait_reset_) {
    state = "Alarm";
  } else if (!pending_.empty() && pending_.front().kind == Pending::Kind::kHome &&
             pending_.front().started) {
    state = "Home";
  } else if (hold_) {
    state = speed_ > 1e-9 ? "Hold:1" : "Hold:0";
  } else if (!planner_.empty()) {
    state = "Run";
  } else {
    state = "Idle";
  }
  const int free_blocks = options_.planner_blocks - static_cast<int>(planner_.size());
  const int free_rx = options_.rx_buffer_bytes - static_cast<int>(rx_.size());
  std::string report = "<" + state + "|MPos:" + Fixed3(pose_.x) + "," + Fixed3(pose_.y) + "," +
                       Fixed3(pose_.z) + "," + Fixed3(pose_.a) + "," + Fixed3(pose_.b) + "," +
                       Fixed3(pose_.c) + "|Bf:" + std::to_string(free_blocks) + "," +
                       std::to_string(free_rx) + "|FS:" +
                       std::to_string(static_cast<long>(std::lround(speed_ * 60.0))) + ",0>";
  return report;
}

void VirtualController::OnRealtime(char byte) {
  switch (byte) {
    case '?': {
      std::string report = StatusReport();
      if (cut_next_status_) {
        cut_next_status_ = false;
        report = report.substr(0, report.size() / 2);
      }
      Emit(report);
      break;
    }
    case '!':
      if (!alarm_ && !wait_reset_) hold_ = true;
      break;
    case '~':
      if (hold_ && !soft_limit_stop_) hold_ = false;
      break;
    case '\x18':
      SoftReset(false);
      break;
    default:
      break;  // overrides and the other extended real-time bytes: not simulated
  }
}

void VirtualController::Receive(std::string_view bytes) {
  for (const char c : bytes) {
    // A dropped link delivers nothing more until the client is gone.
    if (stalled_ || drop_request_) continue;
    if (IsRealtime(c)) {
      OnRealtime(c);
      continue;
    }
    // A ring buffer of rx_buffer_bytes holds one byte less.
    if (static_cast<int>(rx_.size()) >= options_.rx_buffer_bytes - 1) {
      ++stats_.rx_bytes_dropped;
      continue;
    }
    rx_.push_back(c);
    stats_.rx_max_bytes = std::max(stats_.rx_max_bytes, static_cast<int>(rx_.size()));
    ProcessInput();
  }
}

std::string VirtualController::TakeOutput() {
  std::string out;
  out.swap(output_);
  return out;
}

void VirtualController::OnDisconnect() {
  stalled_ = false;
  // A line the client did not finish is dropped, so that the next client's
  // first line is not glued to it.
  const std::size_t end = rx_.find_last_of("\r\n");
  if (end == std::string::npos) {
    rx_.clear();
    line_.clear();
  } else {
    rx_.erase(end + 1);
  }
  ProcessInput();
}

bool VirtualController::TakeDropRequest() {
  const bool drop = drop_request_;
  drop_request_ = false;
  return drop;
}

void VirtualController::EmitAnswer(const std::string& answer) {
  if (answer == "ok" && garble_next_ok_) {
    garble_next_ok_ = false;
    Emit("o k");
    return;
  }
  Emit(answer);
}

void VirtualController::ProcessInput() {
  while (!stalled_ && !wait_reset_ && !soft_limit_stop_ && !drop_request_) {
    if (!pending_.empty()) {
      if (!ResolvePending()) return;
      continue;
    }
    if (rx_.empty()) return;
    const char c = rx_.front();
    rx_.erase(rx_.begin());
    if (c == '\n' || c == '\r') {
      const std::string line = line_;
      line_.clear();
      HandleLine(line);
    } else {
      line_ += c;
    }
  }
}

bool VirtualController::ResolvePending() {
  Pending& p = pending_.front();
  // A planner that ran empty before a dwell, pause, homing or the end
  // waited for the program, not for the sender.
  if (p.kind != Pending::Kind::kBlock) empty_since_s_.reset();
  switch (p.kind) {
    case Pending::Kind::kBlock:
      if (static_cast<int>(planner_.size()) >= options_.planner_blocks) return false;
      PushBlock(p.block);
      pending_.pop_front();
      EmitAnswer("ok");
      return true;
    case Pending::Kind::kDwell:
      // Counted down by Advance once the planner is empty.
      if (!p.started && planner_.empty()) {
        p.started = true;
        Dwell(p.dwell_s);
      }
      return false;
    case Pending::Kind::kPause:
      if (!planner_.empty()) return false;
      hold_ = true;
      pending_.pop_front();
      EmitAnswer("ok");
      return true;
    case Pending::Kind::kEnd:
      if (!planner_.empty()) return false;
      program_ended_ = true;
      absolute_ = true;
      inverse_time_ = false;
      motion_mode_ = 10;
      pending_.pop_front();
      Emit("[MSG:Pgm End]");
      EmitAnswer("ok");
      return true;
    case Pending::Kind::kHome:
      if (!p.started) {
        if (!planner_.empty()) return false;
        // Up first, then over to the home position: the brush never drags.
        p.started = true;
        Pose6 up = pose_;
        up.z = options_.home_z_mm;
        Pose6 home{options_.home_x_mm, options_.home_y_mm, options_.home_z_mm, 0, 0, pose_.c};
        Block block;
        if (MakeBlock(up, true, &block)) PushBlock(block);
        if (MakeBlock(home, true, &block)) {
          block.from = up;
          PushBlock(block);
        }
        planned_ = home;
        return false;
      }
      if (!planner_.empty()) return false;
      alarm_ = false;
      pending_.pop_front();
      EmitAnswer("ok");
      return true;
    case Pending::Kind::kNone:
      pending_.pop_front();
      return true;
  }
  return false;
}

void VirtualController::HandleLine(const std::string& raw) {
  const int n = static_cast<int>(++stats_.lines_received);
  const auto fires = [n](int at, bool& fired) {
    if (at > 0 && n == at && !fired) {
      fired = true;
      return true;
    }
    return false;
  };
  if (fires(options_.drop_at_line, drop_fired_)) {
    // The link died with this line: it and what followed never arrived.
    drop_request_ = true;
    rx_.clear();
    return;
  }
  if (fires(options_.stall_at_line, stall_fired_)) {
    stalled_ = true;
    rx_.clear();
    return;
  }
  if (fires(options_.reset_at_line, reset_fired_)) {
    SoftReset(true);
    return;
  }
  if (fires(options_.hard_limit_at_line, limit_fired_)) {
    speed_ = 0.0;
    RaiseAlarm(1, true);
    return;
  }
  if (fires(options_.error_at_line, error_fired_)) {
    EmitAnswer("error:20");
    return;
  }
  if (fires(options_.garble_at_line, garble_fired_)) garble_next_ok_ = true;
  if (fires(options_.cut_status_at_line, cut_fired_)) cut_next_status_ = true;

  // Comments name the stroke and sheet that follow.
  static const std::regex kStroke(R"(\(\s*stroke\s+([0-9]+)[^)]*sheet\s+([0-9]+))",
                                  std::regex::icase);
  std::smatch m;
  if (std::regex_search(raw, m, kStroke)) {
    parse_stroke_ = std::stoi(m[1].str());
    parse_sheet_ = std::stoi(m[2].str());
  }
  // As GRBL reads a line: comments ( ) and ; dropped, spaces dropped, upper
  // case.
  std::string code;
  int depth = 0;
  bool semicolon = false;
  for (char c : raw) {
    if (semicolon) break;
    if (c == ';' && depth == 0) semicolon = true;
    else if (c == '(') ++depth;
    else if (c == ')' && depth > 0) --depth;
    else if (depth == 0 && !std::isspace(static_cast<unsigned char>(c)))
      code += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  if (static_cast<int>(code.size()) + 1 > options_.line_buffer_bytes) {
    EmitAnswer("error:11");
    return;
  }
  if (code.empty()) {
    EmitAnswer("ok");
    return;
  }
  std::optional<std::string> answer;
  if (code.front() == '$') {
    answer = HandleSystemCommand(code);
  } else if (alarm_) {
    answer = "error:9";
  } else {
    answer = HandleGcode(code);
  }
  if (answer) EmitAnswer(*answer);
}

std::optional<std::string> VirtualController::HandleSystemCommand(const std::string& code) {
  if (code == "$X") {
    if (alarm_) Emit("[MSG:Caution: Unlocked]");
    alarm_ = false;
    return "ok";
  }
  if (code == "$G") {
    std::ostringstream gc;
    gc << "[GC:G" << (motion_mode_ == 10 ? 1 : 0) << " G54 G17 " << (inch_ ? "G20" : "G21")
       << " " << (absolute_ ? "G90" : "G91") << " " << (inverse_time_ ? "G93" : "G94")
       << " M5 M9 T0 F" << feed_ << " S0]";
    Emit(gc.str());
    return "ok";
  }
  if (Busy()) return "error:8";
  if (code == "$H") {
    pending_.push_back({Pending::Kind::kHome, {}, 0.0, false});
    return std::nullopt;
  }
  if (code == "$") {
    Emit("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]");
    return "ok";
  }
  if (code == "$$") {
    const auto setting = [&](int number, double value) {
      std::ostringstream s;
      s << "$" << number << "=" << value;
      Emit(s.str());
    };
    setting(0, 10);
    setting(1, 25);
    setting(10, 2);  // status reports with machine position and buffer states
    setting(11, options_.junction_deviation_mm);
    setting(12, 0.002);
    setting(13, 0);
    setting(20, options_.soft_limits ? 1 : 0);
    setting(21, 0);
    setting(22, 1);
    setting(30, 1000);
    setting(31, 0);
    setting(32, 0);
    for (int axis = 0; axis < 3; ++axis) setting(110 + axis, options_.rapid_mm_per_min);
    for (int axis = 0; axis < 3; ++axis) setting(120 + axis, options_.acceleration_mm_per_s2);
    setting(130, options_.max_x_mm - options_.min_x_mm);
    setting(131, options_.max_y_mm - options_.min_y_mm);
    setting(132, options_.max_z_mm - options_.min_z_mm);
    return "ok";
  }
  if (code == "$I") {
    Emit("[VER:1.1h.20190830:]");
    Emit("[OPT:V," + std::to_string(options_.planner_blocks) + "," +
         std::to_string(options_.rx_buffer_bytes) + "]");
    return "ok";
  }
  if (code == "$#") {
    for (const char* name : {"G54", "G55", "G56", "G57", "G58", "G59", "G28", "G30", "G92"}) {
      Emit(std::string("[") + name + ":0.000,0.000,0.000]");
    }
    Emit("[TLO:0.000]");
    Emit("[PRB:0.000,0.000,0.000:0]");
    return "ok";
  }
  if (code == "$N") {
    Emit("$N0=");
    Emit("$N1=");
    return "ok";
  }
  return "error:3";
}

bool VirtualController::WithinTravel(const Pose6& t) const {
  const double e = 1e-9;
  return t.x >= options_.min_x_mm - e && t.x <= options_.max_x_mm + e &&
         t.y >= options_.min_y_mm - e && t.y <= options_.max_y_mm + e &&
         t.z >= options_.min_z_mm - e && t.z <= options_.max_z_mm + e &&
         std::abs(t.a) <= options_.max_tilt_deg + e && std::abs(t.b) <= options_.max_tilt_deg + e;
}

std::optional<std::string> VirtualController::HandleGcode(const std::string& code) {
  Words words;
  if (const int e = ParseWords(code, &words)) return "error:" + std::to_string(e);

  int motion = -1;  // 0, 10 (G0, G1)
  bool dwell = false;
  int motion_words = 0;
  bool inch = inch_, absolute = absolute_, inverse_time = inverse_time_;
  for (int g : words.g_codes) {
    switch (g) {
      case 0: case 10: motion = g; ++motion_words; break;
      case 40: dwell = true; break;
      case 200: inch = true; break;
      case 210: inch = false; break;
      case 900: absolute = true; break;
      case 910: absolute = false; break;
      case 930: inverse_time = true; break;
      case 940: inverse_time = false; break;
      case 170: case 180: case 190: case 400: case 490: case 530: case 540: case 610:
        break;  // planes, no compensation, machine coordinates (no offsets here), exact path
      case 800: motion = -2; ++motion_words; break;
      default: return "error:20";
    }
  }
  if (motion_words > 1) return "error:21";
  std::vector<Pending::Kind> flow;
  for (int mc : words.m_codes) {
    switch (mc) {
      case 0: case 1: flow.push_back(Pending::Kind::kPause); break;
      case 2: case 30: flow.push_back(Pending::Kind::kEnd); break;
      case 3: case 4: case 5: case 7: case 8: case 9: break;  // spindle, coolant: no such things
      default: return "error:20";
    }
  }
  if (words.Has('F') && words.values['F'] < 0) return "error:4";
  const bool has_axis = words.Has('X') || words.Has('Y') || words.Has('Z') || words.Has('A') ||
                        words.Has('B') || words.Has('C');
  if (dwell) {
    if (!words.Has('P')) return "error:28";
    if (words.values['P'] < 0) return "error:4";
    if (has_axis || motion_words > 0) return "error:24";
  }
  // Modal state in GRBL's order: feed mode, feed, units, distance, motion.
  inverse_time_ = inverse_time;
  if (inverse_time_) {
    feed_ = words.Has('F') ? words.values['F'] : 0.0;
  } else if (words.Has('F')) {
    feed_ = words.values['F'] * (inch ? kInchMm : 1.0);
  }
  inch_ = inch;
  absolute_ = absolute;
  if (motion >= 0) motion_mode_ = motion;
  if (motion == -2) motion_mode_ = -1;
  if (dwell) {
    Pending p;
    p.kind = Pending::Kind::kDwell;
    p.dwell_s = words.values['P'];
    pending_.push_back(p);
  }
  if (has_axis) {
    if (motion_mode_ < 0) return "error:31";
    if (motion_mode_ == 10 && !(feed_ > 0)) return "error:22";
    Pose6 target = planned_;
    const double unit = inch_ ? kInchMm : 1.0;
    const auto axis = [&](char letter, double current, double scale) {
      if (!words.Has(letter)) return current;
      const double v = words.values[letter] * scale;
      return absolute_ ? v : current + v;
    };
    target.x = axis('X', planned_.x, unit);
    target.y = axis('Y', planned_.y, unit);
    target.z = axis('Z', planned_.z, unit);
    target.a = axis('A', planned_.a, 1.0);
    target.b = axis('B', planned_.b, 1.0);
    target.c = axis('C', planned_.c, 1.0);
    if (!WithinTravel(target)) {
      if (!options_.soft_limits) {
        speed_ = 0.0;
        RaiseAlarm(1, true);
      } else if (Moving()) {
        // Stop under control (position kept), then the alarm.
        hold_ = true;
        soft_limit_stop_ = true;
      } else {
        RaiseAlarm(2, true);
      }
      return std::nullopt;  // no answer for the line
    }
    Block block;
    if (MakeBlock(target, motion_mode_ == 0, &block)) {
      Pending p;
      p.kind = Pending::Kind::kBlock;
      p.block = block;
      pending_.push_back(p);
    }
    planned_ = target;
  } else if (inverse_time_ && words.Has('F') && motion_mode_ == 10) {
    // G93 with F alone: nothing to move.
  }
  for (Pending::Kind kind : flow) pending_.push_back({kind, {}, 0.0, false});
  if (pending_.empty()) return "ok";
  return std::nullopt;
}

bool VirtualController::MakeBlock(const Pose6& target, bool rapid, Block* block) const {
  const Pose6 from = planned_;
  const double dx = target.x - from.x, dy = target.y - from.y, dz = target.z - from.z;
  const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double turn = std::max({std::abs(target.a - from.a), std::abs(target.b - from.b),
                                std::abs(target.c - from.c)});
  const double length = distance > 1e-9 ? distance : turn;
  if (length < 1e-12) return false;
  Block b;
  b.from = from;
  b.to = target;
  b.length = length;
  // G93 F is 1/minutes; G94 F is mm/min, or deg/min for a turn-only move.
  if (rapid) b.nominal_speed = options_.rapid_mm_per_min / 60.0;
  else if (inverse_time_) b.nominal_speed = length * feed_ / 60.0;
  else b.nominal_speed = feed_ / 60.0;
  if (distance > 1e-9) {
    b.direction[0] = dx / distance;
    b.direction[1] = dy / distance;
    b.direction[2] = dz / distance;
    b.has_direction = true;
  }
  b.moving_xy = std::hypot(dx, dy) > 1e-9;
  b.heading_deg = b.moving_xy ? std::atan2(dy, dx) * 180.0 / std::numbers::pi : 0.0;
  b.samples = std::max(
      1, static_cast<int>(std::ceil(std::max(distance / options_.sample_step_mm, turn / 0.5))));
  b.stroke = parse_stroke_;
  b.sheet = parse_sheet_;
  *block = b;
  return true;
}

void VirtualController::OnBlockQueued() {
  if (empty_since_s_ && BrushOnSheet(pose_)) {
    ++stats_.starved_moments;
    stats_.starved_s += stats_.machine_time_s - *empty_since_s_;
  }
  empty_since_s_.reset();
}

void VirtualController::PushBlock(Block block) {
  if (planner_.empty()) {
    OnBlockQueued();
    block.max_entry_speed = 0.0;
  } else {
    const Block& previous = planner_.back();
    const double junction =
        previous.has_direction && block.has_direction
            ? JunctionSpeed(previous.direction, block.direction, options_.acceleration_mm_per_s2,
                            options_.junction_deviation_mm)
            : 0.0;
    block.max_entry_speed = std::min({junction, previous.nominal_speed, block.nominal_speed});
  }
  planner_.push_back(block);
  stats_.max_blocks_queued = std::max(stats_.max_blocks_queued, static_cast<int>(planner_.size()));
}

double VirtualController::AllowedSpeed(double dt, bool had_more) const {
  const double a = options_.acceleration_mm_per_s2;
  // GRBL plans only what its buffer holds: the machine must be able to stop
  // at the end of the last block queued. Had the sender kept up, a planner
  // with room and no line waiting would hold more path beyond it.
  double exit = 0.0;
  if (had_more && static_cast<int>(planner_.size()) < options_.planner_blocks &&
      pending_.empty()) {
    exit = planner_.back().nominal_speed;
  }
  for (std::size_t k = planner_.size(); k-- > 1;) {
    exit = std::min(planner_[k].max_entry_speed,
                    std::sqrt(exit * exit + 2 * a * planner_[k].length));
  }
  const Block& b = planner_.front();
  const double remaining = std::max(0.0, b.length - b.travelled);
  // The speed v' at the end of the step from which it can still brake in
  // time, the step covering (v + v')/2 dt: v'² = exit² + 2a (remaining -
  // (v + v')/2 dt), solved for v'. On the braking curve it gives v - a dt.
  const double c = exit * exit + 2 * a * remaining - a * speed_ * dt;
  const double brake = 0.5 * (-a * dt + std::sqrt(std::max(0.0, a * a * dt * dt + 4 * c)));
  return std::min(b.nominal_speed, std::max(0.0, brake));
}

Rigid2 VirtualController::SheetFromRobotOf(int sheet) const {
  const std::vector<SheetPlacement>& all = options_.sheet_placements;
  if (all.size() > 1 && (sheet < 0 || static_cast<std::size_t>(sheet) >= all.size())) return {};
  return SheetFromRobot(PlacementOfSheet(all, sheet), options_.sheet_width_mm,
                        options_.sheet_height_mm);
}

bool VirtualController::BrushOnSheet(const Pose6& p) const {
  if (stroke_ < 0) return false;
  const Axis3 axis = BrushAxis({p.a, p.b});
  if (p.z - options_.brush_length_mm * axis.z >= 0.0) return false;
  double x = p.x - options_.sheet_origin_x_mm, y = p.y - options_.sheet_origin_y_mm;
  if (!options_.sheet_placements.empty()) SheetFromRobotOf(sheet_).Apply(x, y, &x, &y);
  return x >= 0 && y >= 0 && x <= options_.sheet_width_mm && y <= options_.sheet_height_mm;
}

double VirtualController::RunMotion(double dt) {
  Block& b = planner_.front();
  if (b.travelled == 0.0 && b.next_sample == 1 && b.stroke >= 0 && b.stroke != stroke_) {
    StartStroke(b.stroke, b.sheet);
  }
  const double a = options_.acceleration_mm_per_s2;
  const bool brush_down = BrushOnSheet(pose_);
  double next_speed = hold_ ? std::max(0.0, speed_ - a * dt)
                            : std::min(speed_ + a * dt, AllowedSpeed(dt, false));
  // Slowed for want of lines: the brush on the paper below the speed that
  // more queued path would have allowed (corners constrain both alike).
  const bool slowed =
      brush_down && !hold_ &&
      next_speed < std::min(speed_ + a * dt, AllowedSpeed(dt, true)) - 1e-6;
  double ds = 0.5 * (speed_ + next_speed) * dt;
  double used = dt;
  const double remaining = b.length - b.travelled;
  if (ds >= remaining) {
    // The block ends within the step: it takes only its share of the step
    // (the speed taken as linear in time), the rest goes to the next block.
    used = ds > 0.0 ? dt * remaining / ds : dt;
    next_speed = speed_ + (next_speed - speed_) * used / dt;
    ds = remaining;
  }
  if (brush_down) stats_.brush_down_s += used;
  if (slowed) {
    stats_.slowed_s += used;
    b.slowed = true;
  }
  stats_.machine_time_s += used;
  speed_ = next_speed;
  b.travelled = std::min(b.length, b.travelled + ds);
  const double f = b.travelled / b.length;
  const auto at = [&](double t) {
    Pose6 p;
    p.x = b.from.x + t * (b.to.x - b.from.x);
    p.y = b.from.y + t * (b.to.y - b.from.y);
    p.z = b.from.z + t * (b.to.z - b.from.z);
    p.a = b.from.a + t * (b.to.a - b.from.a);
    p.b = b.from.b + t * (b.to.b - b.from.b);
    p.c = b.from.c + t * (b.to.c - b.from.c);
    return p;
  };
  while (b.next_sample <= b.samples &&
         static_cast<double>(b.next_sample) / b.samples <= f + 1e-12) {
    Sample(at(static_cast<double>(b.next_sample) / b.samples), b.heading_deg, b.moving_xy);
    ++b.next_sample;
  }
  pose_ = at(f);
  if (b.travelled >= b.length - 1e-12) {
    pose_ = b.to;
    if (b.moving_xy) heading_deg_ = b.heading_deg;
    FinishBlock();
  }
  if (hold_ && speed_ <= 1e-12) {
    speed_ = 0.0;
    if (soft_limit_stop_) {
      soft_limit_stop_ = false;
      hold_ = false;
      RaiseAlarm(2, true);
    }
  }
  return used;
}

void VirtualController::FinishBlock() {
  stats_.slowed_blocks += planner_.front().slowed;
  planner_.pop_front();
  if (planner_.empty()) {
    speed_ = 0.0;
    // Whether it starved shows when the next line is taken.
    if (pending_.empty() && !hold_ && BrushOnSheet(pose_)) {
      empty_since_s_ = stats_.machine_time_s;
    }
  } else {
    speed_ = std::min(speed_, planner_.front().max_entry_speed);
  }
}

void VirtualController::Advance(double seconds) {
  while (seconds > 1e-12) {
    ProcessInput();
    if (stalled_) break;
    if (!pending_.empty() && pending_.front().kind == Pending::Kind::kDwell &&
        pending_.front().started) {
      Pending& p = pending_.front();
      const double used = std::min(seconds, p.dwell_s - p.elapsed_s);
      p.elapsed_s += used;
      stats_.machine_time_s += used;
      seconds -= used;
      if (p.elapsed_s >= p.dwell_s - 1e-12) {
        pending_.pop_front();
        EmitAnswer("ok");
      }
      continue;
    }
    if (!planner_.empty() && !(hold_ && speed_ <= 0.0)) {
      seconds -= RunMotion(std::min(seconds, options_.time_step_s));
      continue;
    }
    break;
  }
  stats_.machine_time_s += std::max(0.0, seconds);
}

double VirtualController::RunUntilIdle() {
  const double start = stats_.machine_time_s;
  // Coarse steps: in instant mode only the path matters (ink is sampled
  // by distance), not the timing.
  const double step = std::max(options_.time_step_s, 0.005);
  for (;;) {
    ProcessInput();
    if (stalled_ || wait_reset_) break;
    if (!pending_.empty() && pending_.front().kind == Pending::Kind::kDwell &&
        pending_.front().started) {
      Pending& p = pending_.front();
      stats_.machine_time_s += p.dwell_s - p.elapsed_s;
      pending_.pop_front();
      EmitAnswer("ok");
      continue;
    }
    if (!planner_.empty() && !(hold_ && speed_ <= 0.0)) {
      RunMotion(step);
      continue;
    }
    break;
  }
  return stats_.machine_time_s - start;
}

std::vector<std::string> VirtualController::ExecuteLine(const std::string& line) {
  const std::string bytes = line + "\n";
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const std::size_t room =
        static_cast<std::size_t>(options_.rx_buffer_bytes - 1) - rx_.size();
    if (room == 0) {
      const double before = stats_.machine_time_s;
      RunUntilIdle();
      if (stats_.machine_time_s == before &&
          rx_.size() >= static_cast<std::size_t>(options_.rx_buffer_bytes - 1)) {
        break;  // held or in alarm: the rest cannot go in
      }
      continue;
    }
    const std::size_t n = std::min(room, bytes.size() - sent);
    Receive(std::string_view(bytes).substr(sent, n));
    sent += n;
  }
  RunUntilIdle();
  std::vector<std::string> lines;
  std::istringstream in(TakeOutput());
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    if (!l.empty()) lines.push_back(l);
  }
  return lines;
}

void VirtualController::RaiseAlarm(int code, bool needs_reset) {
  empty_since_s_.reset();
  planner_.clear();
  pending_.clear();
  speed_ = 0.0;
  planned_ = pose_;
  alarm_ = true;
  Emit("ALARM:" + std::to_string(code));
  if (needs_reset) {
    wait_reset_ = true;
    Emit("[MSG:Reset to continue]");
  }
}

void VirtualController::SoftReset(bool self) {
  (void)self;
  const bool moving = Moving() || (!pending_.empty() && pending_.front().kind ==
                                                            Pending::Kind::kHome &&
                                   pending_.front().started && !planner_.empty());
  if (moving) {
    Emit("ALARM:3");
    alarm_ = true;
  }
  planner_.clear();
  pending_.clear();
  rx_.clear();
  line_.clear();
  speed_ = 0.0;
  hold_ = false;
  soft_limit_stop_ = false;
  wait_reset_ = false;
  empty_since_s_.reset();
  absolute_ = true;
  inverse_time_ = false;
  inch_ = false;
  motion_mode_ = 0;
  feed_ = 0.0;
  planned_ = pose_;
  Emit("");
  Emit(Greeting());
  if (alarm_) Emit("[MSG:'$H'|'$X' to unlock]");
}

void VirtualController::StartStroke(int stroke, int sheet) {
  stroke_ = stroke;
  sheet_ = sheet;
  stroke_heading_deg_.reset();
  std::normal_distribution<double> along(0.0, 1.0), across(0.0, 1.0);
  error_along_ = options_.placement_sigma_along_mm * along(rng_);
  error_across_ = options_.placement_sigma_across_mm * across(rng_);
  repeat_x_ = repeat_y_ = 0.0;
  if (options_.repeatability_sigma_mm > 0.0) {
    std::normal_distribution<double> unit(0.0, 1.0);
    repeat_x_ = options_.repeatability_sigma_mm * unit(repeat_rng_);
    repeat_y_ = options_.repeatability_sigma_mm * unit(repeat_rng_);
  }
  DrawnStroke& drawn = strokes_[stroke];
  drawn.stroke = stroke;
  drawn.sheet = sheet;
}

void VirtualController::Sample(const Pose6& p, double heading_deg, bool moving_xy) {
  const Axis3 axis = BrushAxis({p.a, p.b});
  const double tip_z = p.z - options_.brush_length_mm * axis.z;
  if (tip_z >= 0.0) {
    in_contact_ = false;
    return;
  }
  const double robot_x = p.x - options_.sheet_origin_x_mm;
  const double robot_y = p.y - options_.sheet_origin_y_mm;
  // The heading (machine frame): the way the brush leans under follow_lean;
  // else the direction of travel, a stationary brush keeping the one it had
  // in contact and touching down the way it leans.
  const bool follows_lean = options_.follow_lean && InclinationDeg(axis) >= kVerticalLeanDeg;
  const double robot_heading =
      follows_lean ? LeanAzimuthDeg(axis)
      : moving_xy  ? heading_deg
                   : (in_contact_ ? heading_deg_ : LeanAzimuthDeg(axis));
  double sheet_x = robot_x, sheet_y = robot_y, heading = robot_heading;
  if (!options_.sheet_placements.empty()) {
    const Rigid2 sheet_from_robot = SheetFromRobotOf(sheet_);
    sheet_from_robot.Apply(robot_x, robot_y, &sheet_x, &sheet_y);
    heading = sheet_from_robot.ApplyToHeading(robot_heading);
  }
  if (sheet_x < 0 || sheet_y < 0 || sheet_x > options_.sheet_width_mm ||
      sheet_y > options_.sheet_height_mm) {
    in_contact_ = false;  // the ink well or the blotting pad: no ink on the sheet
    return;
  }
  if (!stroke_heading_deg_) stroke_heading_deg_ = heading;
  const double h = *stroke_heading_deg_ * std::numbers::pi / 180.0;
  const double ex = error_along_ * std::cos(h) + error_across_ * std::sin(h);
  const double ey = error_along_ * std::sin(h) - error_across_ * std::cos(h);
  ContactSample sample;
  sample.x_mm = sheet_x + ex + repeat_x_;
  sample.y_mm = sheet_y + ey + repeat_y_;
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
  heading_deg_ = robot_heading;
  last_robot_x_ = robot_x;
  last_robot_y_ = robot_y;
  last_robot_heading_deg_ = robot_heading;
  DrawnStroke& drawn = strokes_[stroke_];
  drawn.error_along_mm = error_along_;
  drawn.error_across_mm = error_across_;
  drawn.repeat_x_mm = repeat_x_;
  drawn.repeat_y_mm = repeat_y_;
}

void VirtualController::Dwell(double seconds) {
  if (!in_contact_) return;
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
    drawn.robot_x_mm = last_robot_x_;
    drawn.robot_y_mm = last_robot_y_;
    drawn.robot_heading_deg = last_robot_heading_deg_;
  }
  drawn.dwell_s += seconds;
}

}  // namespace brushlab
