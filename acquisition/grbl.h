#pragma once

// The GRBL 1.1 / grblHAL line protocol, client side (GRBL's interface and
// commands documents): G-code lines sent, each answered by `ok` or `error:N`
// once the controller has parsed it into its planner buffer (not once it has
// run); `ALARM:N` pushed when the machine halts; the greeting
// "Grbl 1.1h ['$' for help]" on connect and after every reset; and the
// real-time bytes `?` (status report), `!` feed hold, `~` cycle start and
// Ctrl-X (0x18) soft reset, which take no room in the controller's receive
// buffer and get no `ok`. Over TCP or a serial port.
//
// Streaming. GRBL's receive buffer holds 128 bytes (more on grblHAL) and
// drops what overflows, and its planner buffer holds 15 motion blocks. A
// sender that waits for each `ok` before sending the next line keeps at most
// one line in flight, so short segments run dry over a link with latency;
// GRBL's character-counting protocol keeps as many lines in flight as fit in
// the receive buffer: it counts the bytes of every line sent and not yet
// answered, and sends the next line only when its bytes fit in what is left.
//
// Serial ports and Arduino-based controllers: Linux raises DTR inside
// open(), before any ioctl can stop it, and an Arduino resets on that edge
// (the controller restarts and forgets its position). `dtr=off` cannot undo
// that; what it does is clear HUPCL, so that closing the port no longer drops
// DTR, and the next open finds it already raised and causes no edge. The
// first open after plugging in (or after a program that left HUPCL set) still
// resets the board, and the link says so (OpenedPort::notes). Remedies:
// `stty -F /dev/ttyACM0 -hupcl` once after plugging in, before the first
// session, or the board's reset-disable jumper (a 10 uF capacitor between
// RESET and GND on an Uno does the same).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "datasets/error.h"

namespace brushlab {

struct RobotAddress {
  enum class Kind { kTcp, kSerial };
  Kind kind = Kind::kTcp;
  std::string host;         // tcp
  int port = 0;             // tcp
  std::string device;       // serial
  int baud = 115200;        // serial
  // serial, dtr=off: HUPCL cleared, DTR never toggled (see above).
  bool keep_dtr = false;

  std::string ToString() const;
};

// Parses "tcp://HOST:PORT" or "serial:///dev/ttyX?baud=115200&dtr=off".
RobotAddress ParseRobotAddress(const std::string& text);

// One line the controller sent, classified.
struct GrblReply {
  enum class Kind {
    kOk,
    kError,
    kAlarm,
    kStatus,
    // A line that opens a status report but does not close it ("<Run|MPo").
    kCutStatus,
    kWelcome,
    kMessage,
    kOther,
  };
  Kind kind = Kind::kOther;
  // The error or alarm number.
  int code = 0;
  std::string text;
};

GrblReply ParseGrblReply(const std::string& line);
// What an error:N or ALARM:N means (GRBL 1.1 numbering, its wiki's tables).
std::string GrblErrorMessage(int code);
std::string GrblAlarmMessage(int code);

// A status report "<Idle|MPos:1.000,2.000,...|Bf:15,128|FS:0,0>" taken apart.
struct GrblStatus {
  std::string state;     // Idle, Run, Hold:0, Hold:1, Jog, Alarm, Door:0, Check, Home, Sleep
  std::string position;  // "MPos:..." (or "WPos:...") as reported
  // Bf: free planner blocks and free bytes of the receive buffer; -1 when
  // the report has no Bf field.
  int free_blocks = -1;
  int free_rx_bytes = -1;
  // FS: the feed, mm/min; -1 when not reported.
  double feed_mm_per_min = -1.0;

  // The machine stands still: Idle, Hold:0 (hold complete), Alarm, Check,
  // Door:0, Sleep.
  bool IsStopped() const;
};
std::optional<GrblStatus> ParseGrblStatus(const std::string& line);

// A byte stream to the controller with line framing and timeouts.
class Transport {
 public:
  virtual ~Transport() = default;
  // Throws LostConnection when the connection is gone.
  virtual void Write(const std::string& bytes) = 0;
  // One line without its line end; nullopt on timeout. Throws LostConnection
  // when the peer closed the connection.
  virtual std::optional<std::string> ReadLine(std::chrono::milliseconds timeout) = 0;
  // What opening the connection found worth telling the operator (a serial
  // port whose open may have reset the board, ...); empty for TCP.
  virtual const std::vector<std::string>& notes() const = 0;
  // The link's clock, which every timeout and poll of GrblClient (and the
  // run's progress) reads: the steady clock, or the virtual time of a
  // simulated link (virtual_time_robot.h), which passes only while the
  // sender waits.
  virtual std::chrono::steady_clock::time_point Now() const;
  // Lets `duration` pass on the link's clock.
  virtual void Sleep(std::chrono::milliseconds duration);
};

struct ConnectOptions {
  // How long to wait for the connection (and the controller's greeting), s.
  double connect_timeout_s = 5.0;
};

// Opens the connection; a host that does not answer is an error within
// connect_timeout_s, naming the address. A serial port's termios and modem
// calls are checked: a failure is an error naming the call.
std::unique_ptr<Transport> OpenTransport(const RobotAddress& address,
                                         const ConnectOptions& options = {});

// The controller stopped answering or closed the connection: the robot's
// position is now unknown.
class LostConnection : public Error {
 public:
  explicit LostConnection(const std::string& message) : Error(message) {}
};

// The operator asked to stop (Ctrl-C) while lines were running.
class OperatorStop : public Error {
 public:
  OperatorStop() : Error("stopped by the operator") {}
};

// The controller said something a run cannot go on after: an ALARM:N, its
// greeting in the middle of a run (it reset itself), a cut-off status
// report or a line that is none of the protocol's. The connection still
// works, so the brush can be lifted.
class ControllerFault : public Error {
 public:
  enum class Kind { kAlarm, kReset, kCutStatus, kGarbage };
  ControllerFault(Kind kind, const std::string& message, int code = 0)
      : Error(message), kind(kind), code(code) {}
  Kind kind;
  int code;
};

enum class StreamingProtocol {
  // GRBL's character counting: lines in flight while their bytes fit.
  kCharacterCounting,
  // Send a line, wait for its answer, send the next.
  kSendResponse,
};
std::string StreamingProtocolToString(StreamingProtocol protocol);
StreamingProtocol StringToStreamingProtocol(const std::string& text);

struct StreamOptions {
  StreamingProtocol protocol = StreamingProtocol::kCharacterCounting;
  // The controller's serial receive buffer, bytes (GRBL 1.1: 128).
  int rx_buffer_bytes = 128;
  // No byte at all from the controller for this long, while status is
  // asked every poll_s, means it is gone, s.
  double silence_s = 10.0;
  // How often to ask for a status report while waiting, s.
  double poll_s = 1.0;

  void Check() const;
};

// The answer to one streamed line.
struct LineAnswer {
  // The tag given to SendLine.
  std::int64_t tag = -1;
  GrblReply reply;  // kOk or kError
  std::string line;
};

// Streams lines and collects their answers in order. Status reports and
// messages that arrive meanwhile are kept (the last status) but not taken
// as answers.
class GrblClient {
 public:
  explicit GrblClient(std::unique_ptr<Transport> transport, const StreamOptions& options = {});

  // Waits up to `timeout` for a greeting ("Grbl 1.1h ...", "GrblHAL ...");
  // returns it, or empty if none came (a controller that did not reset when
  // the port opened says nothing).
  std::string AwaitGreeting(std::chrono::milliseconds timeout);

  // Whether `line` may go out now: with character counting, when its bytes
  // (and the line end) fit in the receive buffer beside those in flight;
  // with send-response, when nothing is in flight.
  bool CanSend(const std::string& line) const;
  // Writes `line` and its line end; the answer will carry `tag`. A line
  // longer than the receive buffer is an Error naming it (it could never be
  // counted in).
  void SendLine(const std::string& line, std::int64_t tag);
  std::size_t lines_in_flight() const { return in_flight_.size(); }
  std::size_t bytes_in_flight() const { return bytes_in_flight_; }

  // Waits for the answer to the oldest line in flight (or returns one that
  // came in while waiting for something else), asking for status every poll. Throws LostConnection (no byte for `silence_s`, or the
  // connection closed), ControllerFault, or OperatorStop at once when `stop`
  // becomes true.
  LineAnswer AwaitAnswer(const std::atomic<bool>* stop = nullptr);

  // Sends one line when it fits and waits for its answer, taking the
  // answers of the lines before it on the way (which must all be `ok`, else
  // an Error naming the first that is not). Not to be mixed with lines of
  // the caller's own still in flight whose answers matter.
  GrblReply Execute(const std::string& line, const std::atomic<bool>* stop = nullptr);

  // Real-time commands: no line end, no `ok`.
  void FeedHold() { transport_->Write("!"); }
  void Resume() { transport_->Write("~"); }
  // Ctrl-X: the controller drops its buffers and every line in flight with
  // them (their answers will never come). Answers that came before stay in
  // TakeAnswered.
  void SoftReset();
  // After SoftReset: waits for the greeting, taking answers and reports on
  // the way; returns it, or empty if none came within `timeout`.
  std::string AwaitGreetingAfterReset(std::chrono::milliseconds timeout);
  // Answers that arrived while waiting for something else (a status report,
  // the greeting) and were not yet taken by AwaitAnswer, oldest first.
  std::vector<LineAnswer> TakeAnswered();
  // After the link failed (a write the peer no longer took): reads the
  // answers that had already arrived, for TakeAnswered, until none is left
  // or the link or the controller fails again (which it does not throw).
  void ReadArrived();
  // Asks for a status report and waits for it; answers that come first are
  // kept for AwaitAnswer / TakeAnswered, faults thrown as usual.
  std::optional<GrblStatus> QueryStatus(std::chrono::milliseconds timeout);
  // Asks for status until the machine stands still (GrblStatus::IsStopped);
  // returns the last status, nullopt if none came within `timeout`.
  std::optional<GrblStatus> AwaitStopped(std::chrono::milliseconds timeout);

  const std::optional<GrblStatus>& last_status() const { return last_status_; }
  const StreamOptions& options() const { return options_; }
  void set_rx_buffer_bytes(int bytes) { options_.rx_buffer_bytes = bytes; }
  const Transport& transport() const { return *transport_; }

 private:
  struct InFlight {
    std::int64_t tag;
    std::string line;
    std::size_t bytes;
  };
  // One line from the controller, classified; nullopt on timeout. Status
  // reports are kept; faults thrown.
  std::optional<GrblReply> ReadReply(std::chrono::milliseconds timeout);

  std::unique_ptr<Transport> transport_;
  StreamOptions options_;
  std::deque<InFlight> in_flight_;
  std::deque<LineAnswer> answered_;
  std::size_t bytes_in_flight_ = 0;
  std::optional<GrblStatus> last_status_;
  bool expect_greeting_ = false;
  // When AwaitAnswer asks for status next.
  std::chrono::steady_clock::time_point next_poll_;
  // Tags of Execute's lines: negative, apart from the caller's.
  std::int64_t next_execute_tag_ = -2;
};

}  // namespace brushlab
