#include "acquisition/grbl.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <map>
#include <regex>

namespace brushlab {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// Reads and writes a file descriptor (socket or tty), framing lines.
class FdTransport : public Transport {
 public:
  FdTransport(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  ~FdTransport() override { ::close(fd_); }

  void Write(const std::string& bytes) override {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n < 0 && errno == ENOTSOCK) {
        const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
        if (w < 0) throw LostConnection(name_ + ": write failed: " + std::strerror(errno));
        done += static_cast<std::size_t>(w);
        continue;
      }
      if (n < 0) {
        if (errno == EINTR) continue;
        throw LostConnection(name_ + ": connection lost while sending: " + std::strerror(errno));
      }
      done += static_cast<std::size_t>(n);
    }
  }

  std::optional<std::string> ReadLine(milliseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto end = buffer_.find('\n');
      if (end != std::string::npos) {
        std::string line = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) continue;
        return line;
      }
      const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>(left.count()));
      if (r < 0) {
        if (errno == EINTR) continue;
        throw LostConnection(name_ + ": " + std::strerror(errno));
      }
      if (r == 0) return std::nullopt;
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
      if (n == 0) throw LostConnection(name_ + ": the controller closed the connection");
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        throw LostConnection(name_ + ": connection lost: " + std::strerror(errno));
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
      if (buffer_.size() > (1 << 20)) {
        throw Error(name_ + ": the controller sent over 1 MiB without a line end: not GRBL?");
      }
    }
  }

 private:
  int fd_;
  std::string name_;
  std::string buffer_;
};

std::unique_ptr<Transport> OpenTcp(const RobotAddress& address, const ConnectOptions& options) {
  const std::string name = address.ToString();
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int status =
      ::getaddrinfo(address.host.c_str(), std::to_string(address.port).c_str(), &hints, &found);
  if (status != 0) throw Error(name + ": cannot resolve host: " + gai_strerror(status));
  std::string last_error = "no address";
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd < 0) continue;
    int r = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (r != 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      r = ::poll(&p, 1, static_cast<int>(options.connect_timeout_s * 1000));
      if (r == 0) {
        last_error = "no answer within " + std::to_string(options.connect_timeout_s) + " s";
        ::close(fd);
        continue;
      }
      int error = 0;
      socklen_t length = sizeof(error);
      ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length);
      r = error == 0 ? 0 : -1;
      errno = error;
    }
    if (r != 0) {
      last_error = std::strerror(errno);
      ::close(fd);
      continue;
    }
    // Back to blocking writes; reads go through poll.
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    ::freeaddrinfo(found);
    return std::make_unique<FdTransport>(fd, name);
  }
  ::freeaddrinfo(found);
  throw Error(name + ": cannot connect to the robot: " + last_error);
}

speed_t BaudConstant(int baud) {
  static const std::map<int, speed_t> kBauds = {
      {9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},
      {115200, B115200}, {230400, B230400}, {460800, B460800}, {921600, B921600}};
  const auto it = kBauds.find(baud);
  if (it == kBauds.end()) throw Error("unsupported baud rate " + std::to_string(baud));
  return it->second;
}

std::unique_ptr<Transport> OpenSerial(const RobotAddress& address) {
  const std::string name = address.ToString();
  const int fd = ::open(address.device.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw Error(name + ": cannot open the serial port: " + std::strerror(errno));
  termios tty{};
  if (::tcgetattr(fd, &tty) != 0) {
    ::close(fd);
    throw Error(name + ": not a serial port: " + std::strerror(errno));
  }
  ::cfmakeraw(&tty);
  tty.c_cflag |= CLOCAL | CREAD;
  if (address.keep_dtr_low) tty.c_cflag &= ~HUPCL;
  const speed_t speed = BaudConstant(address.baud);
  ::cfsetispeed(&tty, speed);
  ::cfsetospeed(&tty, speed);
  ::tcsetattr(fd, TCSANOW, &tty);
  if (address.keep_dtr_low) {
    int bits = TIOCM_DTR;
    ::ioctl(fd, TIOCMBIC, &bits);
  }
  return std::make_unique<FdTransport>(fd, name);
}

}  // namespace

std::string RobotAddress::ToString() const {
  if (kind == Kind::kTcp) return "tcp://" + host + ":" + std::to_string(port);
  return "serial://" + device + "?baud=" + std::to_string(baud) + (keep_dtr_low ? "&dtr=off" : "");
}

RobotAddress ParseRobotAddress(const std::string& text) {
  static const std::regex kTcp(R"(^tcp://(\[[^\]]+\]|[^:/]+):([0-9]{1,5})$)");
  static const std::regex kSerial(R"(^serial://(/[^?]+)(\?(.*))?$)");
  std::smatch m;
  RobotAddress address;
  if (std::regex_match(text, m, kTcp)) {
    address.kind = RobotAddress::Kind::kTcp;
    address.host = m[1].str();
    if (address.host.front() == '[') address.host = address.host.substr(1, address.host.size() - 2);
    address.port = std::stoi(m[2].str());
    if (address.port < 1 || address.port > 65535) throw Error(text + ": port out of range");
    return address;
  }
  if (std::regex_match(text, m, kSerial)) {
    address.kind = RobotAddress::Kind::kSerial;
    address.device = m[1].str();
    std::string query = m[3].str();
    std::size_t start = 0;
    while (start < query.size()) {
      std::size_t end = query.find('&', start);
      if (end == std::string::npos) end = query.size();
      const std::string item = query.substr(start, end - start);
      const auto eq = item.find('=');
      const std::string key = item.substr(0, eq);
      const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
      if (key == "baud") {
        try {
          address.baud = std::stoi(value);
        } catch (const std::exception&) {
          throw Error(text + ": baud '" + value + "' is not a number");
        }
        BaudConstant(address.baud);
      } else if (key == "dtr") {
        if (value != "on" && value != "off") throw Error(text + ": dtr must be on or off");
        address.keep_dtr_low = value == "off";
      } else {
        throw Error(text + ": unknown serial option '" + key + "' (baud, dtr)");
      }
      start = end + 1;
    }
    return address;
  }
  throw Error("robot address '" + text +
              "' is not tcp://HOST:PORT or serial:///dev/ttyX?baud=115200");
}

GrblReply ParseGrblReply(const std::string& line) {
  static const std::regex kError(R"(^error:([0-9]+)$)");
  static const std::regex kAlarm(R"(^ALARM:([0-9]+)$)");
  std::smatch m;
  GrblReply reply;
  reply.text = line;
  if (line == "ok") {
    reply.kind = GrblReply::Kind::kOk;
  } else if (std::regex_match(line, m, kError)) {
    reply.kind = GrblReply::Kind::kError;
    reply.code = std::stoi(m[1].str());
  } else if (std::regex_match(line, m, kAlarm)) {
    reply.kind = GrblReply::Kind::kAlarm;
    reply.code = std::stoi(m[1].str());
  } else if (line.size() >= 2 && line.front() == '<' && line.back() == '>') {
    reply.kind = GrblReply::Kind::kStatus;
  } else if (line.rfind("Grbl", 0) == 0) {
    reply.kind = GrblReply::Kind::kWelcome;
  } else if (line.front() == '[' || line.front() == '$' || line.rfind(">", 0) == 0) {
    reply.kind = GrblReply::Kind::kMessage;  // [MSG:...], [GC:...], settings, startup lines
  }
  return reply;
}

std::string GrblErrorMessage(int code) {
  static const std::map<int, std::string> kErrors = {
      {1, "G-code words consist of a letter and a value; letter was not found"},
      {2, "numeric value format is not valid or missing an expected value"},
      {3, "Grbl '$' system command was not recognized or supported"},
      {8, "Grbl '$' command cannot be used unless Grbl is idle"},
      {9, "G-code locked out during alarm or jog state"},
      {15, "target exceeds machine travel"},
      {20, "unsupported or invalid g-code command found in block"},
      {22, "feed rate has not yet been set or is undefined"},
      {24, "two G-code commands that both require the use of the XYZ axis words were detected"},
      {33, "the motion command has an invalid target"},
  };
  const auto it = kErrors.find(code);
  return it != kErrors.end() ? it->second : "controller error " + std::to_string(code);
}

std::string GrblAlarmMessage(int code) {
  static const std::map<int, std::string> kAlarms = {
      {1, "hard limit triggered; position lost, re-home"},
      {2, "soft limit: target exceeds machine travel"},
      {3, "reset while in motion; position may be lost, re-home"},
      {9, "homing fail: could not find limit switch"},
  };
  const auto it = kAlarms.find(code);
  return it != kAlarms.end() ? it->second : "controller alarm " + std::to_string(code);
}

std::optional<GrblStatus> ParseGrblStatus(const std::string& line) {
  if (line.size() < 2 || line.front() != '<' || line.back() != '>') return std::nullopt;
  const std::string body = line.substr(1, line.size() - 2);
  GrblStatus status;
  std::size_t start = 0;
  bool first = true;
  while (start <= body.size()) {
    std::size_t end = body.find('|', start);
    if (end == std::string::npos) end = body.size();
    const std::string field = body.substr(start, end - start);
    if (first) {
      status.state = field;
      first = false;
    } else if (field.rfind("MPos:", 0) == 0 || field.rfind("WPos:", 0) == 0) {
      status.position = field;
    }
    start = end + 1;
  }
  if (status.state.empty()) return std::nullopt;
  return status;
}

std::unique_ptr<Transport> OpenTransport(const RobotAddress& address,
                                         const ConnectOptions& options) {
  return address.kind == RobotAddress::Kind::kTcp ? OpenTcp(address, options)
                                                  : OpenSerial(address);
}

std::string GrblClient::AwaitGreeting(milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    const auto line =
        transport_->ReadLine(std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
    if (!line) break;
    const GrblReply reply = ParseGrblReply(*line);
    if (reply.kind == GrblReply::Kind::kWelcome) return *line;
  }
  return "";
}

GrblReply GrblClient::Send(const std::string& line, milliseconds silence, milliseconds poll,
                           const std::atomic<bool>* stop) {
  transport_->Write(line + "\n");
  auto last_heard = Clock::now();
  auto next_poll = Clock::now() + poll;
  int garbage = 0;
  for (;;) {
    if (stop != nullptr && stop->load()) throw OperatorStop();
    const auto wait = std::clamp(std::chrono::duration_cast<milliseconds>(next_poll - Clock::now()),
                                 milliseconds(1), std::min(poll, milliseconds(100)));
    const auto text = transport_->ReadLine(wait);
    if (text) {
      last_heard = Clock::now();
      const GrblReply reply = ParseGrblReply(*text);
      switch (reply.kind) {
        case GrblReply::Kind::kOk:
        case GrblReply::Kind::kError:
        case GrblReply::Kind::kAlarm:
          return reply;
        case GrblReply::Kind::kStatus:
          last_status_ = ParseGrblStatus(*text);
          break;
        case GrblReply::Kind::kWelcome:
          // A greeting in the middle of a run means the controller reset.
          throw LostConnection("the controller reset (it greeted again: '" + *text +
                               "') while running '" + line + "'");
        case GrblReply::Kind::kMessage:
          break;
        case GrblReply::Kind::kOther:
          if (++garbage >= 3) {
            throw Error("the controller answers garbage ('" + *text + "' to '" + line +
                        "'): is this a GRBL controller?");
          }
          break;
      }
      continue;
    }
    if (Clock::now() - last_heard > silence) {
      throw LostConnection("the controller stopped answering (nothing for " +
                           std::to_string(silence.count() / 1000) + " s) after '" + line + "'");
    }
    if (Clock::now() >= next_poll) {
      transport_->Write("?");
      next_poll = Clock::now() + poll;
    }
  }
}

std::optional<GrblStatus> GrblClient::QueryStatus(milliseconds timeout) {
  transport_->Write("?");
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    const auto text =
        transport_->ReadLine(std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
    if (!text) break;
    if (auto status = ParseGrblStatus(*text)) {
      last_status_ = status;
      return status;
    }
  }
  return std::nullopt;
}

}  // namespace brushlab
