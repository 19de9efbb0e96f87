#pragma once

// The virtual controller behind a link simulated in virtual time: one
// discrete-event clock shared by the sender (a GrblClient, and so the runs
// of acquisition_run.h, through the Transport it gets from Connect) and the
// controller's motion. Machine time passes only while the sender waits on
// the link (ReadLine, Sleep), and then exactly as the events say: bytes
// reach the controller `latency_s` after they were written (and, with a
// baud rate, one after another at 10 bits a byte), the controller runs its
// motion up to each arrival, and what it answers reaches the sender
// `latency_s` (and its bytes' time on the wire) later. What the sender does
// between two waits (parsing, its file commits) takes no time on this
// clock, nor does anything else the computer running it is busy with: a
// figure measured here is the protocol's and the machine's, not the load's.
//
// The clock is also the link's (Transport::Now), so the sender's timeouts,
// its status polls and its progress figures run on it too.
//
// ServeVirtualRobot (virtual_robot.h) serves the same controller over TCP
// in real time, for other processes; this is for measuring in process.

#include <deque>
#include <memory>
#include <string>

#include "acquisition/grbl.h"
#include "acquisition/virtual/virtual_controller.h"

namespace brushlab {

struct VirtualTimeLinkOptions {
  // How long a byte takes from one end to the other, each way, s (a
  // USB-serial adapter's latency, a network).
  double latency_s = 0.0;
  // The serial line's rate, bit/s, 10 bits a byte (start, 8 data, stop);
  // 0: bytes take no time on the wire (GRBL 1.1 runs at 115200).
  int baud = 0;

  void Check() const;
};

class VirtualTimeRobot {
 public:
  VirtualTimeRobot(const VirtualControllerOptions& controller,
                   const VirtualTimeLinkOptions& link);
  ~VirtualTimeRobot();
  VirtualTimeRobot(const VirtualTimeRobot&) = delete;
  VirtualTimeRobot& operator=(const VirtualTimeRobot&) = delete;

  // A new connection, greeted as the virtual robot's server greets. One at
  // a time: the previous one must have been destroyed (which disconnects
  // it; bytes still on the wire are lost). The robot must outlive it.
  std::unique_ptr<Transport> Connect();

  // Lets `seconds` pass with nobody reading the link: the sender busy with
  // something else (a test's slow file commits). Lines that arrive wait.
  void Pass(double seconds) { RunUntil(now_s_ + seconds, /*stop_at_line=*/false); }

  // Virtual time since the robot was made, s.
  double now_s() const { return now_s_; }
  const VirtualController& controller() const { return controller_; }

 private:
  friend class VirtualTimeTransport;
  struct InTransit {
    double due_s;
    std::string bytes;
  };

  // Lets time pass until `until_s`, or until a whole line has reached the
  // sender when `stop_at_line` is set; true if one did.
  bool RunUntil(double until_s, bool stop_at_line);
  // Delivers what is due on both wires at now_s_.
  void Exchange();
  // Puts `bytes` on a wire that is free from `*wire_free_s` on; returns
  // when its last byte arrives at the other end.
  double Transmit(std::size_t bytes, double* wire_free_s) const;
  void Write(const std::string& bytes);
  void Disconnect();

  VirtualController controller_;
  VirtualTimeLinkOptions link_;
  double now_s_ = 0.0;
  bool connected_ = false;
  // The controller closed the connection (its drop fault).
  bool dropped_ = false;
  // Bytes to the controller, one per entry (each arrives on its own).
  std::deque<InTransit> to_controller_;
  std::deque<InTransit> to_sender_;
  double wire_to_controller_free_s_ = 0.0;
  double wire_to_sender_free_s_ = 0.0;
  // Bytes that reached the sender and that it has not read yet.
  std::string at_sender_;
};

}  // namespace brushlab
