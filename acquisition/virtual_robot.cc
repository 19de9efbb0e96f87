#include "acquisition/virtual_robot.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <thread>

#include <filesystem>
#include <fstream>
#include <iomanip>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual_brush.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

using Clock = std::chrono::steady_clock;

bool IsRealtime(char c) { return c == '?' || c == '!' || c == '~' || c == '\x18'; }

// Writes to a socket or a terminal (a pseudo-terminal standing in for a
// serial port).
void SendAll(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    ssize_t n = ::send(fd, text.data() + done, text.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == ENOTSOCK) n = ::write(fd, text.data() + done, text.size() - done);
    if (n <= 0) return;  // the client went away; the accept loop notices
    done += static_cast<std::size_t>(n);
  }
}

int Listen(const std::string& listen, std::string* bound) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) throw Error("--listen '" + listen + "' is not HOST:PORT");
  const std::string host = listen.substr(0, colon);
  int port = 0;
  try {
    port = std::stoi(listen.substr(colon + 1));
  } catch (const std::exception&) {
    throw Error("--listen '" + listen + "': the port is not a number");
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host == "localhost" ? "127.0.0.1" : host.c_str(),
                  &address.sin_addr) != 1) {
    throw Error("--listen '" + listen + "': not an IPv4 address");
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      ::listen(fd, 4) != 0) {
    const int saved = errno;
    ::close(fd);
    throw Error("cannot listen on " + listen + ": " + std::strerror(saved));
  }
  socklen_t length = sizeof(address);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  *bound = host + ":" + std::to_string(ntohs(address.sin_port));
  return fd;
}

// One client's session.
class Connection {
 public:
  Connection(int fd, VirtualController& controller, const VirtualRobotOptions& options,
             const std::atomic<bool>& stop)
      : fd_(fd),
        controller_(controller),
        time_scale_(options.time_scale),
        mutex_(options.state_mutex),
        stop_(stop) {}

  // Runs `f` under the state lock, when there is one.
  template <typename F>
  auto Locked(F f) -> decltype(f()) {
    if (mutex_ == nullptr) return f();
    std::lock_guard<std::mutex> lock(*mutex_);
    return f();
  }

  // Serves until the client leaves, a fault drops it, or the server stops.
  void Serve(const std::function<void()>& on_program_end) {
    SendAll(fd_, VirtualController::Greeting() + "\r\n");
    while (!stop_) {
      if (!lines_.empty() && !held_) {
        const std::string line = lines_.front();
        lines_.pop_front();
        const ControllerReaction reaction = Locked([&] { return controller_.OnLine(line); });
        if (reaction.drop_connection) return;
        if (reaction.stall) stalled_ = true;
        if (stalled_) continue;
        aborted_ = false;
        if (!WaitMachineTime(reaction.busy_s)) return;
        // A soft reset aborts the line under way: no answer for it.
        if (aborted_) continue;
        for (const std::string& reply : reaction.replies) SendAll(fd_, reply + "\r\n");
        if (controller_.program_ended()) on_program_end();
        continue;
      }
      if (!Pump(100)) return;
    }
  }

 private:
  // Reads what arrived within `timeout_ms`; real-time bytes are answered at
  // once, line bytes queue up. False when the client left.
  bool Pump(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r <= 0) return r == 0 || errno == EINTR;
    char chunk[4096];
    const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
    if (n <= 0) return false;
    for (ssize_t i = 0; i < n; ++i) {
      const char c = chunk[i];
      if (IsRealtime(c)) {
        if (stalled_) continue;
        if (c == '!') held_ = true;
        if (c == '~') held_ = false;
        if (c == '\x18') {
          held_ = false;
          aborted_ = true;
          lines_.clear();
          partial_.clear();
        }
        if (auto reply = Locked([&] { return controller_.OnRealtime(c); })) {
          SendAll(fd_, *reply + "\r\n");
        }
      } else if (c == '\n') {
        lines_.push_back(partial_);
        partial_.clear();
      } else if (c != '\r') {
        partial_ += c;
      }
    }
    return true;
  }

  // Lets `seconds` of machine time pass (scaled), answering real-time bytes
  // meanwhile. False when the client left.
  bool WaitMachineTime(double seconds) {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(seconds * time_scale_));
    while (Clock::now() < until || held_) {
      if (stop_) return false;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
      if (!Pump(static_cast<int>(std::clamp<long>(left.count(), 1, 50)))) return false;
    }
    return true;
  }

  int fd_;
  VirtualController& controller_;
  double time_scale_;
  std::mutex* mutex_;
  const std::atomic<bool>& stop_;
  std::deque<std::string> lines_;
  std::string partial_;
  bool held_ = false;
  bool stalled_ = false;
  bool aborted_ = false;
};

}  // namespace

void ServeVirtualRobot(const VirtualRobotOptions& options, VirtualController& controller,
                       const std::atomic<bool>& stop,
                       const std::function<void(const std::string&)>& on_listening,
                       const std::function<void(const VirtualController&)>& on_photos) {
  std::string bound;
  const int server = Listen(options.listen, &bound);
  if (on_listening) on_listening(bound);
  bool photographed = false;
  const auto photograph = [&] {
    if (!photographed && on_photos) on_photos(controller);
    photographed = true;
  };
  while (!stop) {
    pollfd p{server, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const int client = ::accept4(server, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    Connection(client, controller, options, stop).Serve(photograph);
    ::close(client);
  }
  ::close(server);
  if (!controller.ink().empty()) photograph();
}

VirtualControllerOptions ControllerOptionsFor(const LayoutOptions& layout,
                                              const BrushProfile& profile) {
  VirtualControllerOptions c;
  c.min_x_mm = layout.workspace_min_x_mm;
  c.max_x_mm = layout.workspace_max_x_mm;
  c.min_y_mm = layout.workspace_min_y_mm;
  c.max_y_mm = layout.workspace_max_y_mm;
  c.min_z_mm = layout.workspace_min_z_mm;
  c.max_z_mm = layout.workspace_max_z_mm;
  c.max_tilt_deg = layout.workspace_max_tilt_deg;
  c.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  c.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  c.sheet_width_mm = layout.sheet_width_mm;
  c.sheet_height_mm = layout.sheet_height_mm;
  c.brush_length_mm = profile.geometry.brush_length_mm;
  c.placement_sigma_along_mm = profile.placement.sigma_along_mm;
  c.placement_sigma_across_mm = profile.placement.sigma_across_mm;
  c.home_x_mm = layout.park_x_mm;
  c.home_y_mm = layout.park_y_mm;
  c.home_z_mm = std::min(layout.workspace_max_z_mm, 100.0);
  return c;
}

VirtualControllerOptions ControllerOptionsFor(const Plan& plan, const BrushProfile& profile) {
  VirtualControllerOptions c =
      ControllerOptionsFor(LayoutOptions::FromNamedValues(plan.layout), profile);
  if (!plan.sheets.empty()) {
    c.sheet_width_mm = plan.sheets.front().width_mm;
    c.sheet_height_mm = plan.sheets.front().height_mm;
  }
  return c;
}

void ServeVirtualRobotOnTerminal(const VirtualRobotOptions& options, VirtualController& controller,
                                 const std::atomic<bool>& stop,
                                 const std::function<void(const std::string&)>& on_listening,
                                 const std::function<void(const VirtualController&)>& on_photos) {
  int master = -1, slave = -1;
  char name[256] = {0};
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    throw Error(std::string("cannot make a pseudo-terminal: ") + std::strerror(errno));
  }
  termios tty{};
  ::tcgetattr(slave, &tty);
  ::cfmakeraw(&tty);
  ::tcsetattr(slave, TCSANOW, &tty);
  if (on_listening) on_listening(std::string("serial://") + name);
  bool photographed = false;
  const auto photograph = [&] {
    if (!photographed && on_photos) on_photos(controller);
    photographed = true;
  };
  // Keeping the slave open lets clients come and go (a pty's master reads
  // EIO while no one holds the slave); a closed client is not noticed, which
  // is how a serial line behaves too.
  while (!stop) Connection(master, controller, options, stop).Serve(photograph);
  ::close(master);
  ::close(slave);
  if (!controller.ink().empty()) photograph();
}

std::vector<std::string> WriteSheetPhotosAndTruth(const VirtualController& controller,
                                                  const std::vector<SheetPlan>& sheets,
                                                  const BrushProfile& profile,
                                                  const PhotoOptions& photo,
                                                  const std::string& out_dir) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(out_dir, error);
  if (error) throw Error(out_dir + ": cannot create the photo folder: " + error.message());
  std::vector<std::string> written;
  const std::string extension = photo.format == PhotoFormat::kPng ? ".png" : ".jpg";
  for (const auto& [sheet, traces] : controller.ink()) {
    if (sheet < 0 || static_cast<std::size_t>(sheet) >= sheets.size()) {
      throw Error("the program drew on sheet " + std::to_string(sheet) + " but the plan has " +
                  std::to_string(sheets.size()) + " sheets");
    }
    PhotoOptions options = photo;
    options.seed = photo.seed + static_cast<std::uint64_t>(sheet);
    const RenderedPhoto rendered =
        RenderSheetPhoto(sheets[static_cast<std::size_t>(sheet)], traces, profile, options);
    const std::string path = (fs::path(out_dir) / ("sheet-" + std::to_string(sheet) + extension)).string();
    WritePhoto(rendered.image, path, photo.jpeg_quality);
    written.push_back(path);
  }
  const std::string truth = (fs::path(out_dir) / "truth.csv").string();
  std::ofstream out(truth);
  out << "stroke,sheet,touchdowns,dwelt,dwell_x_mm,dwell_y_mm,pressure_mm,inclination_deg,"
         "heading_deg,dwell_s,error_along_mm,error_across_mm";
  for (int k = 1; k <= 8; ++k) out << ",u" << k << "_mm,v" << k << "_mm";
  out << "\n" << std::setprecision(10);
  for (const auto& [stroke, drawn] : controller.strokes()) {
    out << stroke << "," << drawn.sheet << "," << drawn.touchdowns << "," << (drawn.dwelt ? 1 : 0)
        << "," << drawn.dwell_x_mm << "," << drawn.dwell_y_mm << "," << drawn.pressure_mm << ","
        << drawn.inclination_deg << "," << drawn.heading_deg << "," << drawn.dwell_s << ","
        << drawn.error_along_mm << "," << drawn.error_across_mm;
    if (drawn.dwelt) {
      for (const Point2& p : TrueVertices(profile, drawn.pressure_mm, drawn.inclination_deg)) {
        out << "," << p.u << "," << p.v;
      }
    } else {
      for (int k = 0; k < 16; ++k) out << ",nan";
    }
    out << "\n";
  }
  if (!out) throw Error(truth + ": cannot write");
  written.push_back(truth);
  return written;
}

}  // namespace brushlab
