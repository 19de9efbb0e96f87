#pragma once

// A virtual robot served from a thread of this process: the one way the
// demo, `brushlab robot sim`, the link evaluations and the tests start,
// address, look into and stop a virtual robot.

#include <atomic>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "acquisition/virtual/virtual_controller.h"
#include "acquisition/virtual/virtual_robot.h"

namespace brushlab {

enum class VirtualRobotTransport {
  kTcp,             // TCP on VirtualRobotOptions::listen
  kPseudoTerminal,  // a pseudo-terminal, as a serial port
};

class VirtualRobotServer {
 public:
  // Gets the controller when its ink should be photographed (at the
  // program's end, or at Stop() with ink not yet photographed), on the
  // server's thread.
  using PhotoCallback = std::function<void(const VirtualController&)>;

  // Makes the controller of `options.controller` and serves it; returns once
  // a client can connect. `options.state_mutex` and
  // `options.drop_connection` are the server's own (Locked(),
  // DropConnection()). Throws brushlab::Error if it cannot listen.
  explicit VirtualRobotServer(const VirtualRobotOptions& options,
                              VirtualRobotTransport transport = VirtualRobotTransport::kTcp,
                              PhotoCallback on_photos = nullptr);
  // Stops the server; an error that ended it is dropped here (Stop() throws it).
  ~VirtualRobotServer();
  VirtualRobotServer(const VirtualRobotServer&) = delete;
  VirtualRobotServer& operator=(const VirtualRobotServer&) = delete;

  // What a client's --robot takes: "tcp://HOST:PORT" or "serial:///dev/pts/N".
  const std::string& address() const { return address_; }
  // Where it listens: "HOST:PORT" (the bound port), or "serial:///dev/pts/N".
  const std::string& bound() const { return bound_; }

  // Stops serving, waits for the server's thread and rethrows the error that
  // ended it (listening, photographing), if any. Once; later calls do nothing.
  void Stop();
  // Serves until `until` turns true or the server ends by an error, then Stop().
  void ServeUntil(const std::atomic<bool>& until);

  // Closes the client's connection now (a link drop chosen from outside);
  // the machine runs on with what it has.
  void DropConnection() { drop_ = true; }
  // Takes back a drop the server has not acted on yet.
  void ClearDrop() { drop_ = false; }

  // Calls f(controller) under the server's lock: the controller's state
  // while a client may be streaming to it.
  template <typename F>
  auto Locked(F f) const -> decltype(f(std::declval<const VirtualController&>())) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(*controller_);
  }

 private:
  VirtualRobotOptions options_;
  mutable std::mutex mutex_;
  std::unique_ptr<VirtualController> controller_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> drop_{false};
  std::atomic<bool> ended_{false};
  std::exception_ptr error_;
  std::thread thread_;
  std::string bound_;
  std::string address_;
};

}  // namespace brushlab
