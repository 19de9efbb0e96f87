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
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <map>
#include <regex>
#include <thread>

namespace brushlab {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// Reads and writes a file descriptor (socket or tty), framing lines.
class FdTransport : public Transport {
 public:
  FdTransport(int fd, std::string name, std::vector<std::string> notes = {})
      : fd_(fd), name_(std::move(name)), notes_(std::move(notes)) {}
  ~FdTransport() override { ::close(fd_); }

  void Write(const std::string& bytes) override {
    std::size_t done = 0;
    while (done < bytes.size()) {
      ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n < 0 && errno == ENOTSOCK) n = ::write(fd_, bytes.data() + done, bytes.size() - done);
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

  const std::vector<std::string>& notes() const override { return notes_; }

 private:
  int fd_;
  std::string name_;
  std::string buffer_;
  std::vector<std::string> notes_;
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
  // open() raises DTR before it returns (see grbl.h): nothing done after it
  // can prevent that edge.
  const int fd = ::open(address.device.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw Error(name + ": cannot open the serial port: " + std::strerror(errno));
  const auto fail = [&](const std::string& call) {
    const std::string message = name + ": " + call + " failed: " + std::strerror(errno);
    ::close(fd);
    throw Error(message);
  };
  termios tty{};
  if (::tcgetattr(fd, &tty) != 0) fail("tcgetattr (is it a serial port?)");
  const bool hupcl_was_set = (tty.c_cflag & HUPCL) != 0;
  ::cfmakeraw(&tty);
  tty.c_cflag |= CLOCAL | CREAD;
  if (address.keep_dtr) tty.c_cflag &= ~static_cast<tcflag_t>(HUPCL);
  const speed_t speed = BaudConstant(address.baud);
  if (::cfsetispeed(&tty, speed) != 0 || ::cfsetospeed(&tty, speed) != 0) fail("cfsetspeed");
  if (::tcsetattr(fd, TCSANOW, &tty) != 0) fail("tcsetattr");
  std::vector<std::string> notes;
  if (address.keep_dtr) {
    // tcsetattr succeeds when any one change took: read back what stuck.
    termios now{};
    if (::tcgetattr(fd, &now) != 0) fail("tcgetattr");
    if ((now.c_cflag & HUPCL) != 0) {
      ::close(fd);
      throw Error(name + ": dtr=off: the driver keeps HUPCL set, so closing the port will drop "
                  "DTR and the next open will reset the board; use the board's reset jumper");
    }
    int bits = 0;
    if (::ioctl(fd, TIOCMGET, &bits) != 0) {
      if (errno != ENOTTY && errno != EINVAL) fail("ioctl(TIOCMGET)");
      notes.push_back(name + ": the port has no modem control lines (DTR): nothing can reset "
                      "the controller through it");
    } else if (hupcl_was_set) {
      notes.push_back(name + ": HUPCL was set when the port was opened, so open() raised DTR "
                      "and may have reset an Arduino-based controller (its position is then "
                      "lost); HUPCL is now cleared, so later opens will not. To avoid the first "
                      "reset: 'stty -F " + address.device +
                      " -hupcl' after plugging in, or the board's reset-disable jumper");
    }
  }
  return std::make_unique<FdTransport>(fd, name, std::move(notes));
}

}  // namespace

std::string RobotAddress::ToString() const {
  if (kind == Kind::kTcp) return "tcp://" + host + ":" + std::to_string(port);
  return "serial://" + device + "?baud=" + std::to_string(baud) + (keep_dtr ? "&dtr=off" : "");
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
        address.keep_dtr = value == "off";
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
  } else if (!line.empty() && line.front() == '<') {
    reply.kind = line.size() >= 2 && line.back() == '>' && line.find('>') == line.size() - 1 &&
                         line.find('<', 1) == std::string::npos
                     ? GrblReply::Kind::kStatus
                     : GrblReply::Kind::kCutStatus;
  } else if (line.rfind("Grbl", 0) == 0) {
    reply.kind = GrblReply::Kind::kWelcome;
  } else if (!line.empty() && (line.front() == '[' || line.front() == '$' || line.front() == '>')) {
    reply.kind = GrblReply::Kind::kMessage;  // [MSG:...], [GC:...], settings, startup lines
  }
  return reply;
}

std::string GrblErrorMessage(int code) {
  static const std::map<int, std::string> kErrors = {
      {1, "G-code words consist of a letter and a value; letter was not found"},
      {2, "missing the expected G-code word value or numeric value format is not valid"},
      {3, "Grbl '$' system command was not recognized or supported"},
      {4, "negative value received for an expected positive value"},
      {5, "homing cycle failure: homing is not enabled via settings"},
      {6, "minimum step pulse time must be greater than 3 usec"},
      {7, "an EEPROM read failed: auto-restoring affected EEPROM to default values"},
      {8, "Grbl '$' command cannot be used unless Grbl is IDLE"},
      {9, "G-code commands are locked out during alarm or jog state"},
      {10, "soft limits cannot be enabled without homing also enabled"},
      {11, "max characters per line exceeded: the line was not executed"},
      {12, "a '$' setting value would make the step rate exceed the maximum supported"},
      {13, "safety door detected as opened and door state initiated"},
      {14, "build info or startup line exceeded EEPROM line length limit"},
      {15, "jog target exceeds machine travel: the jog command has been ignored"},
      {16, "jog command has no '=' or contains prohibited g-code"},
      {17, "laser mode requires PWM output"},
      {20, "unsupported or invalid g-code command found in block"},
      {21, "more than one g-code command from the same modal group found in block"},
      {22, "feed rate has not yet been set or is undefined"},
      {23, "g-code command in block requires an integer value"},
      {24, "more than one g-code command that requires axis words found in block"},
      {25, "repeated g-code word found in block"},
      {26, "no axis words found in block for g-code command or current modal state which "
           "requires them"},
      {27, "line number value is invalid"},
      {28, "g-code command is missing a required value word"},
      {29, "G59.x work coordinate systems are not supported"},
      {30, "G53 only allowed with G0 and G1 motion modes"},
      {31, "axis words found in block when no command or current modal state uses them"},
      {32, "G2 and G3 arcs require at least one in-plane axis word"},
      {33, "motion command target is invalid"},
      {34, "arc radius value is invalid"},
      {35, "G2 and G3 arcs require at least one in-plane offset word"},
      {36, "unused value words found in block"},
      {37, "G43.1 dynamic tool length offset is not assigned to configured tool length axis"},
      {38, "tool number greater than max supported value"},
  };
  const auto it = kErrors.find(code);
  return it != kErrors.end() ? it->second : "controller error " + std::to_string(code);
}

std::string GrblAlarmMessage(int code) {
  static const std::map<int, std::string> kAlarms = {
      {1, "hard limit triggered; machine position is likely lost, re-homing is highly "
          "recommended"},
      {2, "soft limit: G-code motion target exceeds machine travel; machine position retained"},
      {3, "reset while in motion; machine position is likely lost, re-homing is highly "
          "recommended"},
      {4, "probe fail: the probe is not in the expected initial state"},
      {5, "probe fail: the probe did not contact the workpiece"},
      {6, "homing fail: the active homing cycle was reset"},
      {7, "homing fail: safety door was opened during homing cycle"},
      {8, "homing fail: pull off travel failed to clear limit switch"},
      {9, "homing fail: could not find limit switch within search distances"},
      {10, "homing fail: second dual axis limit switch failed to trigger"},
  };
  const auto it = kAlarms.find(code);
  return it != kAlarms.end() ? it->second : "controller alarm " + std::to_string(code);
}

bool GrblStatus::IsStopped() const {
  return state == "Idle" || state == "Hold:0" || state == "Alarm" || state == "Check" ||
         state == "Door:0" || state == "Sleep";
}

std::optional<GrblStatus> ParseGrblStatus(const std::string& line) {
  if (ParseGrblReply(line).kind != GrblReply::Kind::kStatus) return std::nullopt;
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
    } else if (field.rfind("Bf:", 0) == 0) {
      if (std::sscanf(field.c_str(), "Bf:%d,%d", &status.free_blocks, &status.free_rx_bytes) != 2) {
        status.free_blocks = status.free_rx_bytes = -1;
      }
    } else if (field.rfind("FS:", 0) == 0 || field.rfind("F:", 0) == 0) {
      std::sscanf(field.c_str() + field.find(':') + 1, "%lf", &status.feed_mm_per_min);
    }
    start = end + 1;
  }
  if (status.state.empty()) return std::nullopt;
  return status;
}

std::string StreamingProtocolToString(StreamingProtocol protocol) {
  return protocol == StreamingProtocol::kCharacterCounting ? "character-counting"
                                                           : "send-response";
}

StreamingProtocol StringToStreamingProtocol(const std::string& text) {
  if (text == "character-counting") return StreamingProtocol::kCharacterCounting;
  if (text == "send-response") return StreamingProtocol::kSendResponse;
  throw Error("streaming protocol '" + text + "' is not character-counting or send-response");
}

void StreamOptions::Check() const {
  if (rx_buffer_bytes < 2) throw Error("rx_buffer_bytes must be at least 2");
  if (!(silence_s > 0)) throw Error("silence_s must be > 0");
  if (!(poll_s > 0)) throw Error("poll_s must be > 0");
}

std::chrono::steady_clock::time_point Transport::Now() const {
  return std::chrono::steady_clock::now();
}

void Transport::Sleep(std::chrono::milliseconds duration) { std::this_thread::sleep_for(duration); }

std::unique_ptr<Transport> OpenTransport(const RobotAddress& address,
                                         const ConnectOptions& options) {
  return address.kind == RobotAddress::Kind::kTcp ? OpenTcp(address, options)
                                                  : OpenSerial(address);
}

GrblClient::GrblClient(std::unique_ptr<Transport> transport, const StreamOptions& options)
    : transport_(std::move(transport)), options_(options) {
  options_.Check();
}

std::string GrblClient::AwaitGreeting(milliseconds timeout) {
  const auto deadline = transport_->Now() + timeout;
  while (transport_->Now() < deadline) {
    const auto line =
        transport_->ReadLine(std::chrono::duration_cast<milliseconds>(deadline - transport_->Now()));
    if (!line) break;
    const GrblReply reply = ParseGrblReply(*line);
    if (reply.kind == GrblReply::Kind::kWelcome) return *line;
    if (reply.kind == GrblReply::Kind::kStatus) last_status_ = ParseGrblStatus(*line);
  }
  return "";
}

bool GrblClient::CanSend(const std::string& line) const {
  if (options_.protocol == StreamingProtocol::kSendResponse) return in_flight_.empty();
  return bytes_in_flight_ + line.size() + 1 <= static_cast<std::size_t>(options_.rx_buffer_bytes);
}

void GrblClient::SendLine(const std::string& line, std::int64_t tag) {
  if (line.size() + 1 > static_cast<std::size_t>(options_.rx_buffer_bytes)) {
    throw Error("the line '" + line + "' has " + std::to_string(line.size() + 1) +
                " bytes with its line end, more than the controller's receive buffer (" +
                std::to_string(options_.rx_buffer_bytes) + " bytes)");
  }
  transport_->Write(line + "\n");
  in_flight_.push_back({tag, line, line.size() + 1});
  bytes_in_flight_ += line.size() + 1;
}

std::optional<GrblReply> GrblClient::ReadReply(milliseconds timeout) {
  const auto text = transport_->ReadLine(timeout);
  if (!text) return std::nullopt;
  GrblReply reply = ParseGrblReply(*text);
  const std::string after =
      in_flight_.empty() ? "" : " (while '" + in_flight_.front().line + "' was in flight)";
  switch (reply.kind) {
    case GrblReply::Kind::kOk:
    case GrblReply::Kind::kError:
      // An answer with nothing in flight belongs to a line dropped by a
      // soft reset the controller had not yet seen.
      if (!in_flight_.empty()) {
        const InFlight done = in_flight_.front();
        in_flight_.pop_front();
        bytes_in_flight_ -= done.bytes;
        answered_.push_back({done.tag, reply, done.line});
      }
      break;
    case GrblReply::Kind::kStatus:
      last_status_ = ParseGrblStatus(*text);
      break;
    case GrblReply::Kind::kAlarm:
      throw ControllerFault(ControllerFault::Kind::kAlarm,
                            "ALARM:" + std::to_string(reply.code) + " (" +
                                GrblAlarmMessage(reply.code) + ")" + after,
                            reply.code);
    case GrblReply::Kind::kWelcome:
      if (expect_greeting_) {
        expect_greeting_ = false;
        break;
      }
      throw ControllerFault(ControllerFault::Kind::kReset,
                            "the controller reset itself (it greeted again: '" + *text + "')" +
                                after);
    case GrblReply::Kind::kCutStatus:
      throw ControllerFault(ControllerFault::Kind::kCutStatus,
                            "the controller sent a cut-off status report '" + *text + "'" + after);
    case GrblReply::Kind::kOther:
      throw ControllerFault(ControllerFault::Kind::kGarbage,
                            "the controller answers garbage ('" + *text + "')" + after +
                                ": is this a GRBL controller?");
    case GrblReply::Kind::kMessage:
      break;
  }
  return reply;
}

LineAnswer GrblClient::AwaitAnswer(const std::atomic<bool>* stop) {
  THROW_CHECK(!in_flight_.empty() || !answered_.empty());
  const milliseconds poll(static_cast<std::int64_t>(options_.poll_s * 1000));
  const milliseconds silence(static_cast<std::int64_t>(options_.silence_s * 1000));
  auto last_heard = transport_->Now();
  // Status is asked every poll whatever the answers do, as senders do: the
  // last position stays fresh, and a report that comes back broken is seen.
  if (next_poll_ == Clock::time_point()) next_poll_ = transport_->Now() + poll;
  while (answered_.empty()) {
    if (stop != nullptr && stop->load()) throw OperatorStop();
    if (transport_->Now() >= next_poll_) {
      transport_->Write("?");
      next_poll_ = transport_->Now() + poll;
    }
    const auto wait = std::clamp(std::chrono::duration_cast<milliseconds>(next_poll_ - transport_->Now()),
                                 milliseconds(1), std::min(poll, milliseconds(100)));
    if (ReadReply(wait)) {
      last_heard = transport_->Now();
      continue;
    }
    if (transport_->Now() - last_heard > silence) {
      throw LostConnection("the controller stopped answering (nothing for " +
                           std::to_string(silence.count() / 1000) + " s) after '" +
                           in_flight_.front().line + "'");
    }
  }
  LineAnswer answer = answered_.front();
  answered_.pop_front();
  return answer;
}

std::vector<LineAnswer> GrblClient::TakeAnswered() {
  std::vector<LineAnswer> answers(answered_.begin(), answered_.end());
  answered_.clear();
  return answers;
}

void GrblClient::ReadArrived() {
  try {
    while (ReadReply(milliseconds(1))) {
    }
  } catch (const Error&) {
    // The end of what arrived.
  }
}

GrblReply GrblClient::Execute(const std::string& line, const std::atomic<bool>* stop) {
  const auto take = [&]() -> LineAnswer {
    const LineAnswer answer = AwaitAnswer(stop);
    return answer;
  };
  const auto check = [&](const LineAnswer& answer) {
    if (answer.reply.kind != GrblReply::Kind::kOk) {
      throw Error("the controller answered '" + answer.reply.text + "' to '" + answer.line + "'");
    }
  };
  while (!CanSend(line)) check(take());
  const std::int64_t tag = next_execute_tag_--;
  SendLine(line, tag);
  for (;;) {
    const LineAnswer answer = take();
    if (answer.tag == tag) return answer.reply;
    check(answer);
  }
}

void GrblClient::SoftReset() {
  transport_->Write("\x18");
  in_flight_.clear();
  bytes_in_flight_ = 0;
  expect_greeting_ = true;
}

std::optional<GrblStatus> GrblClient::QueryStatus(milliseconds timeout) {
  transport_->Write("?");
  const auto deadline = transport_->Now() + timeout;
  while (transport_->Now() < deadline) {
    const auto reply =
        ReadReply(std::chrono::duration_cast<milliseconds>(deadline - transport_->Now()));
    if (!reply) break;
    if (reply->kind == GrblReply::Kind::kStatus) return last_status_;
  }
  return std::nullopt;
}

std::string GrblClient::AwaitGreetingAfterReset(milliseconds timeout) {
  const auto deadline = transport_->Now() + timeout;
  while (expect_greeting_ && transport_->Now() < deadline) {
    std::optional<GrblReply> reply;
    try {
      reply = ReadReply(std::chrono::duration_cast<milliseconds>(deadline - transport_->Now()));
    } catch (const ControllerFault& fault) {
      // ALARM:3 (reset in motion) comes before the greeting.
      if (fault.kind == ControllerFault::Kind::kAlarm) continue;
      throw;
    }
    if (!reply) break;
    if (reply->kind == GrblReply::Kind::kWelcome) return reply->text;
  }
  return "";
}

std::optional<GrblStatus> GrblClient::AwaitStopped(milliseconds timeout) {
  const auto deadline = transport_->Now() + timeout;
  std::optional<GrblStatus> status;
  while (transport_->Now() < deadline) {
    if (auto now = QueryStatus(milliseconds(500))) {
      status = now;
      if (now->IsStopped()) return status;
    }
    transport_->Sleep(milliseconds(20));
  }
  return status;
}

}  // namespace brushlab
