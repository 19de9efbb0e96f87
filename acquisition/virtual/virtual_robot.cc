#include "acquisition/virtual/virtual_robot.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <thread>
#include <tuple>

#include <filesystem>
#include <fstream>
#include <iomanip>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

using Clock = std::chrono::steady_clock;

// Writes to a socket or a terminal (a pseudo-terminal standing in for a
// serial port).
void SendAll(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    ssize_t n = ::send(fd, text.data() + done, text.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == ENOTSOCK) n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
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

// Runs the controller's machine time along with the clock (or, instant,
// until it waits), under the state lock when there is one.
class MachineClock {
 public:
  MachineClock(VirtualController& controller, const VirtualRobotOptions& options)
      : controller_(controller), options_(options), last_(Clock::now()) {}

  template <typename F>
  auto Locked(F f) -> decltype(f()) {
    if (options_.state_mutex == nullptr) return f();
    std::lock_guard<std::mutex> lock(*options_.state_mutex);
    return f();
  }

  void Tick() {
    const auto now = Clock::now();
    const double real_s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    Locked([&] {
      if (options_.time_scale <= 0.0) {
        controller_.RunUntilIdle();
      } else {
        controller_.Advance(real_s / options_.time_scale);
      }
    });
  }

  // How long the server may sleep before the machine needs time again.
  int SleepMs() const { return options_.time_scale <= 0.0 ? 50 : 1; }

 private:
  VirtualController& controller_;
  const VirtualRobotOptions& options_;
  Clock::time_point last_;
};

// One client's session. Bytes in both directions are held for
// link_latency_s, as on a slow link.
class Connection {
 public:
  Connection(int fd, VirtualController& controller, const VirtualRobotOptions& options,
             MachineClock& clock, const std::atomic<bool>& stop)
      : fd_(fd), controller_(controller), options_(options), clock_(clock), stop_(stop) {}

  // Serves until the client leaves, a fault drops it, or the server stops.
  void Serve(const std::function<void()>& on_program_end) {
    const auto latency = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(std::max(0.0, options_.link_latency_s)));
    outbound_.push_back({Clock::now() + latency, "\r\n" + VirtualController::Greeting() + "\r\n"});
    bool ended = false;
    while (!stop_) {
      auto now = Clock::now();
      while (!inbound_.empty() && inbound_.front().due <= now) {
        const std::string bytes = std::move(inbound_.front().bytes);
        inbound_.pop_front();
        clock_.Locked([&] { controller_.Receive(bytes); });
      }
      clock_.Tick();
      const auto [output, drop, program_end] = clock_.Locked([&] {
        return std::make_tuple(controller_.TakeOutput(), controller_.TakeDropRequest(),
                               controller_.program_ended());
      });
      now = Clock::now();
      if (!output.empty()) outbound_.push_back({now + latency, output});
      while (!outbound_.empty() && outbound_.front().due <= now) {
        SendAll(fd_, outbound_.front().bytes);
        outbound_.pop_front();
      }
      if (drop) break;
      if (options_.drop_connection != nullptr && options_.drop_connection->exchange(false)) break;
      if (program_end && !ended) {
        ended = true;
        on_program_end();
      }
      int timeout_ms = clock_.SleepMs();
      for (const auto* queue : {&inbound_, &outbound_}) {
        if (queue->empty()) continue;
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                              queue->front().due - Clock::now()).count();
        timeout_ms = static_cast<int>(std::clamp<long>(left, 0, timeout_ms));
      }
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, timeout_ms);
      if (r < 0 && errno != EINTR) break;
      if (r <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
      if (n <= 0) break;
      inbound_.push_back({Clock::now() + latency, std::string(chunk, static_cast<std::size_t>(n))});
    }
    clock_.Locked([&] { controller_.OnDisconnect(); });
  }

 private:
  struct InTransit {
    Clock::time_point due;
    std::string bytes;
  };

  int fd_;
  VirtualController& controller_;
  const VirtualRobotOptions& options_;
  MachineClock& clock_;
  const std::atomic<bool>& stop_;
  std::deque<InTransit> inbound_;
  std::deque<InTransit> outbound_;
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
  MachineClock clock(controller, options);
  while (!stop) {
    // The machine runs on between clients: a dropped link does not stop
    // what the controller has already taken.
    clock.Tick();
    pollfd p{server, POLLIN, 0};
    if (::poll(&p, 1, clock.SleepMs()) <= 0) continue;
    const int client = ::accept4(server, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    int one = 1;
    ::setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    Connection(client, controller, options, clock, stop).Serve(photograph);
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
  MachineClock clock(controller, options);
  while (!stop) Connection(master, controller, options, clock, stop).Serve(photograph);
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
  // The columns up to v8_mm are the first version's; later ones are added
  // at the end, so that readers by name and by position both keep working.
  out << "stroke,sheet,touchdowns,dwelt,dwell_x_mm,dwell_y_mm,pressure_mm,inclination_deg,"
         "heading_deg,dwell_s,error_along_mm,error_across_mm";
  for (int k = 1; k <= 8; ++k) out << ",u" << k << "_mm,v" << k << "_mm";
  out << ",offset_u_mm,repeat_x_mm,repeat_y_mm,robot_x_mm,robot_y_mm,robot_heading_deg,"
         "sheet_dx_mm,sheet_dy_mm,sheet_turn_deg,sheet_from_robot_deg,sheet_from_robot_tx_mm,"
         "sheet_from_robot_ty_mm";
  out << "\n" << std::setprecision(10);
  const VirtualControllerOptions& options = controller.options();
  for (const auto& [stroke, drawn] : controller.strokes()) {
    out << stroke << "," << drawn.sheet << "," << drawn.touchdowns << "," << (drawn.dwelt ? 1 : 0)
        << "," << drawn.dwell_x_mm << "," << drawn.dwell_y_mm << "," << drawn.pressure_mm << ","
        << drawn.inclination_deg << "," << drawn.heading_deg << "," << drawn.dwell_s << ","
        << drawn.error_along_mm << "," << drawn.error_across_mm;
    if (drawn.dwelt) {
      for (const Point2& p : TrueVertices(profile, drawn.pressure_mm, drawn.inclination_deg)) {
        out << "," << p.u << "," << p.v;
      }
      out << "," << SidewaysOffsetMm(profile, drawn.pressure_mm, drawn.inclination_deg);
    } else {
      for (int k = 0; k < 17; ++k) out << ",nan";
    }
    out << "," << drawn.repeat_x_mm << "," << drawn.repeat_y_mm;
    if (drawn.dwelt) {
      out << "," << drawn.robot_x_mm << "," << drawn.robot_y_mm << "," << drawn.robot_heading_deg;
    } else {
      out << ",nan,nan,nan";
    }
    const std::vector<SheetPlacement>& all = options.sheet_placements;
    const bool listed = all.size() <= 1 || static_cast<std::size_t>(drawn.sheet) < all.size();
    const SheetPlacement placement = listed ? PlacementOfSheet(all, drawn.sheet) : SheetPlacement();
    const Rigid2 sheet_from_robot = controller.SheetFromRobotOf(drawn.sheet);
    out << "," << placement.dx_mm << "," << placement.dy_mm << "," << placement.turn_deg << ","
        << sheet_from_robot.angle_deg << "," << sheet_from_robot.tx_mm << ","
        << sheet_from_robot.ty_mm;
    out << "\n";
  }
  if (!out) throw Error(truth + ": cannot write");
  written.push_back(truth);
  return written;
}

}  // namespace brushlab
