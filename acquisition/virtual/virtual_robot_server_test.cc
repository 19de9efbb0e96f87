// The virtual robot server against a client written here with plain
// sockets (not brushlab's GRBL client): GRBL's banner and status report,
// the ink drawn by the lines it acknowledged, a link drop chosen from
// outside, the photographs at Stop(), and the errors it reports.

#include "acquisition/virtual/virtual_robot_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "acquisition/virtual/brush_profile.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

// A TCP client of "tcp://127.0.0.1:PORT" reading with a timeout.
class RawClient {
 public:
  explicit RawClient(const std::string& address) {
    const std::string port = address.substr(address.rfind(':') + 1);
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(port)));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
    timeval t{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &t, sizeof(t));
  }
  ~RawClient() { ::close(fd_); }
  bool connected() const { return connected_; }
  void Send(const std::string& text) { ASSERT_EQ(::send(fd_, text.data(), text.size(), 0), static_cast<ssize_t>(text.size())); }
  // Reads until `text` has arrived (true) or the peer closes or 5 s pass.
  bool ReadUntil(const std::string& text) {
    char buffer[512];
    while (received_.find(text) == std::string::npos) {
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n <= 0) return false;
      received_.append(buffer, static_cast<std::size_t>(n));
    }
    received_.erase(0, received_.find(text) + text.size());
    return true;
  }
  // The peer closed the connection (recv gives 0) within 5 s.
  bool Closed() {
    char buffer[512];
    for (;;) {
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n == 0) return true;
      if (n < 0) return false;
    }
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  std::string received_;
};

VirtualRobotOptions InstantRobot() {
  VirtualRobotOptions options;
  options.time_scale = 0.0;
  BrushProfile brush = ShippedBrushProfile("fresh");
  brush.placement = {0.0, 0.0};
  options.controller = ControllerOptionsFor(LayoutOptions(), brush);
  return options;
}

TEST(VirtualRobotServer, SpeaksGrblOnItsAddressAndDrawsWhatItAcknowledged) {
  const VirtualRobotOptions options = InstantRobot();
  int photographed_sheets = -1;
  VirtualRobotServer server(options, VirtualRobotTransport::kTcp,
                            [&](const VirtualController& c) {
                              photographed_sheets = static_cast<int>(c.ink().size());
                            });
  ASSERT_EQ(server.address().rfind("tcp://127.0.0.1:", 0), 0u) << server.address();
  EXPECT_EQ(server.address(), "tcp://" + server.bound());
  RawClient client(server.address());
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(client.ReadUntil("Grbl 1.1"));
  client.Send("?");
  ASSERT_TRUE(client.ReadUntil("<Idle|MPos:"));

  // One touch-down on the sheet: the brush's tip (brush length below the
  // tool point) reaches the paper at z < brush length.
  const double x = options.controller.sheet_origin_x_mm + 50.0;
  const double y = options.controller.sheet_origin_y_mm + 60.0;
  const double length = options.controller.brush_length_mm;
  const std::vector<std::string> lines = {
      "G0 X" + std::to_string(x) + " Y" + std::to_string(y) + " Z" + std::to_string(length + 5) + " A0 B0",
      "G1 Z" + std::to_string(length - 3) + " F600", "G1 Y" + std::to_string(y + 20), "G4 P0.1",
      "G0 Z" + std::to_string(length + 20)};
  for (const std::string& line : lines) {
    client.Send(line + "\n");
    ASSERT_TRUE(client.ReadUntil("ok\r\n")) << line;
  }
  client.Send("?");
  ASSERT_TRUE(client.ReadUntil("<Idle|"));
  const double z = server.Locked([](const VirtualController& c) { return c.pose().z; });
  EXPECT_NEAR(z, length + 20, 1e-6);
  EXPECT_EQ(server.Locked([](const VirtualController& c) { return c.ink().size(); }), 1u);
  EXPECT_EQ(photographed_sheets, -1);  // no M2: not yet
  server.Stop();
  EXPECT_EQ(photographed_sheets, 1);
  server.Stop();  // once
}

TEST(VirtualRobotServer, DropsTheConnectionWhenAsked) {
  VirtualRobotServer server(InstantRobot());
  RawClient client(server.address());
  ASSERT_TRUE(client.ReadUntil("Grbl 1.1"));
  server.DropConnection();
  EXPECT_TRUE(client.Closed());
  // It serves the next client, with the machine's state kept.
  RawClient again(server.address());
  EXPECT_TRUE(again.ReadUntil("Grbl 1.1"));
}

TEST(VirtualRobotServer, ReportsWhyItCannotListen) {
  VirtualRobotOptions options = InstantRobot();
  options.listen = "no-colon";
  EXPECT_THROW(VirtualRobotServer server(options), Error);
  options.listen = "127.0.0.1:0";
  VirtualRobotServer first(options);
  options.listen = first.bound();  // taken
  try {
    VirtualRobotServer second(options);
    FAIL() << "listened twice on " << options.listen;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(options.listen), std::string::npos) << e.what();
  }
}

TEST(VirtualRobotServer, ServesOnAPseudoTerminalUntilTheFlagTurns) {
  VirtualRobotServer server(InstantRobot(), VirtualRobotTransport::kPseudoTerminal);
  EXPECT_EQ(server.address().rfind("serial:///dev/pts/", 0), 0u) << server.address();
  std::atomic<bool> until{false};
  std::thread flag([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    until = true;
  });
  server.ServeUntil(until);
  flag.join();
  EXPECT_TRUE(until);
}

}  // namespace
}  // namespace brushlab
