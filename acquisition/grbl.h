#pragma once

// The GRBL/grblHAL line protocol, client side: one G-code line sent, `ok` or
// `error:N` back (or `ALARM:N`), `?` for a status report, `!` feed hold, `~`
// resume, Ctrl-X (0x18) soft reset. Over TCP or a serial port.
//
// Serial ports and Arduino-based controllers: opening the port raises DTR,
// which resets an Arduino (and the controller loses its position). Use
// `serial:///dev/ttyACM0?baud=115200&dtr=off` to keep DTR low; note that the
// very first open after plugging in may still pulse DTR, depending on the
// USB-serial chip.

#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "datasets/error.h"

namespace brushlab {

struct RobotAddress {
  enum class Kind { kTcp, kSerial };
  Kind kind = Kind::kTcp;
  std::string host;         // tcp
  int port = 0;             // tcp
  std::string device;       // serial
  int baud = 115200;        // serial
  bool keep_dtr_low = false;  // serial: dtr=off

  std::string ToString() const;
};

// Parses "tcp://HOST:PORT" or "serial:///dev/ttyX?baud=115200&dtr=off".
RobotAddress ParseRobotAddress(const std::string& text);

// One line the controller sent, classified.
struct GrblReply {
  enum class Kind { kOk, kError, kAlarm, kStatus, kWelcome, kMessage, kOther };
  Kind kind = Kind::kOther;
  // The error or alarm number.
  int code = 0;
  std::string text;
};

GrblReply ParseGrblReply(const std::string& line);
// What an error:N or ALARM:N means (GRBL 1.1 numbering).
std::string GrblErrorMessage(int code);
std::string GrblAlarmMessage(int code);

// A status report "<Idle|MPos:1.000,2.000,...|FS:0,0>" taken apart.
struct GrblStatus {
  std::string state;  // Idle, Run, Hold:0, Alarm, ...
  std::string position;  // "MPos:..." as reported
};
std::optional<GrblStatus> ParseGrblStatus(const std::string& line);

// A byte stream to the controller with line framing and timeouts.
class Transport {
 public:
  virtual ~Transport() = default;
  // Throws brushlab::Error when the connection is gone.
  virtual void Write(const std::string& bytes) = 0;
  // One line without its line end; nullopt on timeout. Throws
  // brushlab::Error when the peer closed the connection.
  virtual std::optional<std::string> ReadLine(std::chrono::milliseconds timeout) = 0;
};

struct ConnectOptions {
  // How long to wait for the connection (and the controller's greeting), s.
  double connect_timeout_s = 5.0;
};

// Opens the connection; a host that does not answer is an error within
// connect_timeout_s, naming the address.
std::unique_ptr<Transport> OpenTransport(const RobotAddress& address,
                                         const ConnectOptions& options = {});

// The controller stopped answering or closed the connection: the robot's
// position is now unknown.
class LostConnection : public Error {
 public:
  explicit LostConnection(const std::string& message) : Error(message) {}
};

// The operator asked to stop (Ctrl-C) while a line was running.
class OperatorStop : public Error {
 public:
  OperatorStop() : Error("stopped by the operator") {}
};

// Streams lines and waits for their answers. Status reports and messages
// that arrive while waiting are kept (the last status) but not taken as the
// answer.
class GrblClient {
 public:
  explicit GrblClient(std::unique_ptr<Transport> transport) : transport_(std::move(transport)) {}

  // Waits up to `timeout` for a greeting ("Grbl 1.1h ...", "GrblHAL ...");
  // returns it, or empty if none came (some controllers say nothing).
  std::string AwaitGreeting(std::chrono::milliseconds timeout);

  // Sends one line and waits for ok / error:N / ALARM:N. While waiting, asks
  // for status every `poll` so that a stalled or vanished controller is told
  // from a long move: no byte at all for `silence` means the connection is
  // lost (LostConnection). Garbage (a line that is none of the protocol's) is
  // a brushlab::Error.
  // If `stop` becomes true while waiting, throws OperatorStop at once (the
  // caller holds the feed and lifts the brush).
  GrblReply Send(const std::string& line, std::chrono::milliseconds silence,
                 std::chrono::milliseconds poll = std::chrono::milliseconds(1000),
                 const std::atomic<bool>* stop = nullptr);

  // Real-time commands: no line end, no `ok`.
  void FeedHold() { transport_->Write("!"); }
  void Resume() { transport_->Write("~"); }
  void SoftReset() { transport_->Write("\x18"); }
  // Asks for a status report and waits for it.
  std::optional<GrblStatus> QueryStatus(std::chrono::milliseconds timeout);

  const std::optional<GrblStatus>& last_status() const { return last_status_; }

 private:
  std::unique_ptr<Transport> transport_;
  std::optional<GrblStatus> last_status_;
};

}  // namespace brushlab
