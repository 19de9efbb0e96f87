#include "acquisition/motion_time.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>

#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr double kUnbounded = 1e12;
constexpr double kInchMm = 25.4;

// What one line asks of the machine.
struct Step {
  enum class Kind { kNothing, kMove, kDwell, kStop };
  Kind kind = Kind::kNothing;
  double length = 0.0;         // mm, or deg for a turn-only move
  double nominal_speed = 0.0;  // per s
  double direction[3] = {0, 0, 0};
  bool has_direction = false;
  double dwell_s = 0.0;
};

// The interpreter's modal state and the known position.
class Interpreter {
 public:
  Step Read(const std::string& raw) {
    Step step;
    std::string code;
    int depth = 0;
    for (char c : raw) {
      if (c == ';' && depth == 0) break;
      if (c == '(') ++depth;
      else if (c == ')' && depth > 0) --depth;
      else if (depth == 0 && !std::isspace(static_cast<unsigned char>(c)))
        code += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    if (code.empty()) return step;
    if (code.front() == '$') {
      // Homing and the other system commands wait for the machine to stop.
      if (code == "$H") {
        step.kind = Step::Kind::kStop;
        known_.fill(false);
      }
      return step;
    }
    std::map<char, double> words;
    std::vector<int> g, m;
    std::size_t i = 0;
    while (i < code.size()) {
      const char letter = code[i++];
      double value = 0.0;
      const std::size_t used = ReadGcodeNumber(code, i, &value);
      if (used == 0) return step;  // not G-code it can read: no time
      i += used;
      if (letter == 'G') g.push_back(static_cast<int>(std::lround(value * 10)));
      else if (letter == 'M') m.push_back(static_cast<int>(std::lround(value)));
      else words[letter] = value;
    }
    bool dwell = false;
    for (int c : g) {
      switch (c) {
        case 0: case 10: motion_ = c; break;
        case 40: dwell = true; break;
        case 200: inch_ = true; break;
        case 210: inch_ = false; break;
        case 900: absolute_ = true; break;
        case 910: absolute_ = false; break;
        case 930: inverse_time_ = true; break;
        case 940: inverse_time_ = false; break;
        default: break;
      }
    }
    const double unit = inch_ ? kInchMm : 1.0;
    if (words.count('F')) feed_ = words['F'] * (inverse_time_ ? 1.0 : unit);
    for (int c : m) {
      if (c == 0 || c == 1 || c == 2 || c == 30) step.kind = Step::Kind::kStop;
    }
    if (dwell) {
      step.kind = Step::Kind::kDwell;
      step.dwell_s = words.count('P') ? std::max(0.0, words['P']) : 0.0;
      return step;
    }
    static const char kAxes[] = "XYZABC";
    std::array<double, 6> target = position_;
    std::array<bool, 6> named{};
    bool any = false;
    for (int a = 0; a < 6; ++a) {
      const auto it = words.find(kAxes[a]);
      if (it == words.end()) continue;
      const double v = it->second * (a < 3 ? unit : 1.0);
      target[a] = absolute_ || !known_[a] ? v : position_[a] + v;
      named[a] = any = true;
    }
    if (!any || step.kind == Step::Kind::kStop) return step;
    double d[3] = {0, 0, 0};
    double distance = 0.0, turn = 0.0;
    for (int a = 0; a < 6; ++a) {
      if (!named[a] || !known_[a]) continue;
      const double delta = target[a] - position_[a];
      if (a < 3) {
        d[a] = delta;
        distance += delta * delta;
      } else {
        turn = std::max(turn, std::abs(delta));
      }
    }
    distance = std::sqrt(distance);
    for (int a = 0; a < 6; ++a) {
      if (named[a]) {
        position_[a] = target[a];
        known_[a] = true;
      }
    }
    step.kind = Step::Kind::kMove;
    step.length = distance > 1e-9 ? distance : turn;
    if (step.length <= 1e-12) {
      step.kind = Step::Kind::kNothing;
      return step;
    }
    if (distance > 1e-9) {
      for (int k = 0; k < 3; ++k) step.direction[k] = d[k] / distance;
      step.has_direction = true;
    }
    if (motion_ == 0) {
      step.nominal_speed = rapid_mm_per_min_ / 60.0;
    } else if (inverse_time_) {
      step.nominal_speed = feed_ > 0 ? step.length * feed_ / 60.0 : 0.0;
    } else {
      step.nominal_speed = feed_ / 60.0;
    }
    if (!(step.nominal_speed > 0)) step.kind = Step::Kind::kNothing;  // the controller refuses it
    return step;
  }

  explicit Interpreter(double rapid_mm_per_min) : rapid_mm_per_min_(rapid_mm_per_min) {}

 private:
  double rapid_mm_per_min_;
  std::array<double, 6> position_{};
  std::array<bool, 6> known_{};
  int motion_ = 0;
  bool absolute_ = true;
  bool inverse_time_ = false;
  bool inch_ = false;
  double feed_ = 0.0;
};

}  // namespace

std::size_t ReadGcodeNumber(const std::string& text, std::size_t at, double* value) {
  std::size_t i = at;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  const std::size_t digits_start = i;
  bool point = false;
  while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) ||
                             (text[i] == '.' && !point))) {
    point = point || text[i] == '.';
    ++i;
  }
  if (i == digits_start || (i == digits_start + 1 && point)) return 0;
  *value = std::strtod(text.substr(at, i - at).c_str(), nullptr);
  return i - at;
}

void MotionTimeOptions::Check() const {
  if (!(acceleration_mm_per_s2 > 0)) throw Error("acceleration_mm_per_s2 must be > 0");
  if (!(rapid_mm_per_min > 0)) throw Error("rapid_mm_per_min must be > 0");
  if (!(junction_deviation_mm >= 0)) throw Error("junction_deviation_mm must be >= 0");
}

double TrapezoidSeconds(double length, double entry, double exit, double nominal, double a) {
  if (length <= 0) return 0.0;
  const double accelerate = std::max(0.0, (nominal * nominal - entry * entry) / (2 * a));
  const double decelerate = std::max(0.0, (nominal * nominal - exit * exit) / (2 * a));
  if (accelerate + decelerate <= length) {
    return (nominal - entry) / a + (nominal - exit) / a +
           (length - accelerate - decelerate) / nominal;
  }
  const double peak =
      std::sqrt(std::max(0.0, (2 * a * length + entry * entry + exit * exit) / 2));
  return std::max(0.0, peak - entry) / a + std::max(0.0, peak - exit) / a;
}

double JunctionSpeed(const double from[3], const double to[3], double a, double deviation) {
  const double cos_theta = -(from[0] * to[0] + from[1] * to[1] + from[2] * to[2]);
  if (cos_theta > 0.999999) return 0.0;
  if (cos_theta < -0.999999) return kUnbounded;
  const double sin_half = std::sqrt(0.5 * (1.0 - cos_theta));
  return std::sqrt(a * deviation * sin_half / (1.0 - sin_half));
}

std::vector<double> EstimateLineSeconds(const std::vector<std::string>& lines,
                                        const MotionTimeOptions& options) {
  options.Check();
  const double a = options.acceleration_mm_per_s2;
  Interpreter interpreter(options.rapid_mm_per_min);
  std::vector<double> seconds(lines.size(), 0.0);
  // Moves between two stops, planned together.
  struct Move {
    std::size_t line;
    Step step;
  };
  std::vector<Move> run;
  const auto plan = [&] {
    const std::size_t n = run.size();
    if (n == 0) return;
    // entry[k]: the speed at which move k starts; entry[n] = 0 (stop).
    std::vector<double> limit(n + 1, 0.0), entry(n + 1, 0.0);
    for (std::size_t k = 1; k < n; ++k) {
      const Step& p = run[k - 1].step;
      const Step& q = run[k].step;
      const double junction = p.has_direction && q.has_direction
                                  ? JunctionSpeed(p.direction, q.direction, a,
                                                  options.junction_deviation_mm)
                                  : 0.0;
      limit[k] = std::min({junction, p.nominal_speed, q.nominal_speed});
    }
    // Backward: every move can stop by the end of the run; forward: every
    // move reaches its entry speed from the one before.
    entry[n] = 0.0;
    for (std::size_t k = n; k-- > 1;) {
      entry[k] = std::min(limit[k], std::sqrt(entry[k + 1] * entry[k + 1] +
                                              2 * a * run[k].step.length));
    }
    entry[0] = 0.0;
    for (std::size_t k = 0; k + 1 < n; ++k) {
      entry[k + 1] = std::min(entry[k + 1], std::sqrt(entry[k] * entry[k] +
                                                      2 * a * run[k].step.length));
    }
    for (std::size_t k = 0; k < n; ++k) {
      seconds[run[k].line] += TrapezoidSeconds(run[k].step.length, entry[k], entry[k + 1],
                                               run[k].step.nominal_speed, a);
    }
    run.clear();
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const Step step = interpreter.Read(lines[i]);
    switch (step.kind) {
      case Step::Kind::kNothing:
        break;
      case Step::Kind::kMove:
        run.push_back({i, step});
        break;
      case Step::Kind::kDwell:
        plan();
        seconds[i] += step.dwell_s;
        break;
      case Step::Kind::kStop:
        plan();
        break;
    }
  }
  plan();
  return seconds;
}

}  // namespace brushlab
