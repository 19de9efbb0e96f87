#include "acquisition/virtual/virtual_time_robot.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include "datasets/error.h"

namespace brushlab {

// The sender's end of the link.
class VirtualTimeTransport : public Transport {
 public:
  explicit VirtualTimeTransport(VirtualTimeRobot& robot) : robot_(robot) {}
  ~VirtualTimeTransport() override { robot_.Disconnect(); }

  void Write(const std::string& bytes) override {
    if (robot_.dropped_) throw LostConnection(kName + ": connection lost while sending");
    robot_.Write(bytes);
  }

  std::optional<std::string> ReadLine(std::chrono::milliseconds timeout) override {
    // At least a millisecond passes, as a poll that times out takes time:
    // a caller that loops on a rounded-down timeout still moves on.
    const double wait_s = std::max(0.001, std::chrono::duration<double>(timeout).count());
    const double until = robot_.now_s_ + wait_s;
    for (;;) {
      if (std::optional<std::string> line = TakeLine()) return line;
      if (robot_.dropped_) throw LostConnection(kName + ": the controller closed the connection");
      if (robot_.now_s_ >= until) return std::nullopt;
      robot_.RunUntil(until, /*stop_at_line=*/true);
    }
  }

  const std::vector<std::string>& notes() const override { return notes_; }

  std::chrono::steady_clock::time_point Now() const override {
    return std::chrono::steady_clock::time_point(
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(robot_.now_s_)));
  }

  void Sleep(std::chrono::milliseconds duration) override {
    robot_.RunUntil(robot_.now_s_ + std::chrono::duration<double>(duration).count(),
                    /*stop_at_line=*/false);
  }

 private:
  std::optional<std::string> TakeLine() {
    std::string& buffer = robot_.at_sender_;
    for (;;) {
      const std::size_t end = buffer.find('\n');
      if (end == std::string::npos) return std::nullopt;
      std::string line = buffer.substr(0, end);
      buffer.erase(0, end + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!line.empty()) return line;
    }
  }

  inline static const std::string kName = "virtual robot (virtual time)";
  VirtualTimeRobot& robot_;
  std::vector<std::string> notes_;
};

void VirtualTimeLinkOptions::Check() const {
  if (!(latency_s >= 0)) throw Error("latency_s must be >= 0");
  if (baud < 0) throw Error("baud must be >= 0 (0: no limit)");
}

VirtualTimeRobot::VirtualTimeRobot(const VirtualControllerOptions& controller,
                                   const VirtualTimeLinkOptions& link)
    : controller_(controller), link_(link) {
  link_.Check();
}

VirtualTimeRobot::~VirtualTimeRobot() = default;

std::unique_ptr<Transport> VirtualTimeRobot::Connect() {
  THROW_CHECK(!connected_);
  connected_ = true;
  dropped_ = false;
  const std::string greeting = "\r\n" + VirtualController::Greeting() + "\r\n";
  to_sender_.push_back({Transmit(greeting.size(), &wire_to_sender_free_s_), greeting});
  return std::make_unique<VirtualTimeTransport>(*this);
}

void VirtualTimeRobot::Disconnect() {
  connected_ = false;
  to_controller_.clear();
  to_sender_.clear();
  at_sender_.clear();
  wire_to_controller_free_s_ = wire_to_sender_free_s_ = now_s_;
  controller_.OnDisconnect();
  controller_.TakeOutput();
}

double VirtualTimeRobot::Transmit(std::size_t bytes, double* wire_free_s) const {
  const double start = std::max(now_s_, *wire_free_s);
  const double on_wire = link_.baud > 0 ? 10.0 * static_cast<double>(bytes) / link_.baud : 0.0;
  *wire_free_s = start + on_wire;
  return *wire_free_s + link_.latency_s;
}

void VirtualTimeRobot::Write(const std::string& bytes) {
  for (const char c : bytes) {
    to_controller_.push_back({Transmit(1, &wire_to_controller_free_s_), std::string(1, c)});
  }
}

void VirtualTimeRobot::Exchange() {
  constexpr double kSlack = 1e-12;
  while (!to_controller_.empty() && to_controller_.front().due_s <= now_s_ + kSlack) {
    controller_.Receive(to_controller_.front().bytes);
    to_controller_.pop_front();
  }
  const std::string output = controller_.TakeOutput();
  if (!output.empty()) {
    to_sender_.push_back({Transmit(output.size(), &wire_to_sender_free_s_), output});
  }
  if (controller_.TakeDropRequest()) {
    dropped_ = true;
    to_controller_.clear();
  }
  while (!to_sender_.empty() && to_sender_.front().due_s <= now_s_ + kSlack) {
    at_sender_ += to_sender_.front().bytes;
    to_sender_.pop_front();
  }
}

bool VirtualTimeRobot::RunUntil(double until_s, bool stop_at_line) {
  const double step_s = controller_.options().time_step_s;
  for (;;) {
    Exchange();
    if (stop_at_line && at_sender_.find('\n') != std::string::npos) return true;
    if (dropped_ || now_s_ >= until_s) return false;
    double next = until_s;
    if (!to_controller_.empty()) next = std::min(next, to_controller_.front().due_s);
    if (!to_sender_.empty()) next = std::min(next, to_sender_.front().due_s);
    // A machine at work is stepped, so that its answers leave when it
    // gives them; an idle one jumps to the next event.
    double dt = std::max(0.0, next - now_s_);
    if (!controller_.Idle()) dt = std::min(dt, step_s);
    if (dt > 0.0) {
      controller_.Advance(dt);
      now_s_ += dt;
    } else if (next > now_s_) {
      now_s_ = next;
    }
  }
}

}  // namespace brushlab
