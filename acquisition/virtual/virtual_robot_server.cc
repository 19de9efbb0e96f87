#include "acquisition/virtual/virtual_robot_server.h"

#include <chrono>
#include <utility>

namespace brushlab {

VirtualRobotServer::VirtualRobotServer(const VirtualRobotOptions& options,
                                       VirtualRobotTransport transport, PhotoCallback on_photos)
    : options_(options), controller_(std::make_unique<VirtualController>(options.controller)) {
  options_.state_mutex = &mutex_;
  options_.drop_connection = &drop_;
  std::atomic<bool> listening{false};
  thread_ = std::thread([this, transport, on_photos, &listening] {
    const auto serve = transport == VirtualRobotTransport::kPseudoTerminal
                           ? ServeVirtualRobotOnTerminal
                           : ServeVirtualRobot;
    try {
      serve(options_, *controller_, stop_,
            [&](const std::string& bound) {
              bound_ = bound;
              address_ = transport == VirtualRobotTransport::kTcp ? "tcp://" + bound : bound;
              listening = true;
            },
            on_photos);
    } catch (...) {
      error_ = std::current_exception();
    }
    ended_ = true;
  });
  while (!listening && !ended_) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  if (!listening) Stop();
}

VirtualRobotServer::~VirtualRobotServer() {
  try {
    Stop();
  } catch (...) {
    // Stop() is the place to see the server's error; a destructor must not throw.
  }
}

void VirtualRobotServer::Stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void VirtualRobotServer::ServeUntil(const std::atomic<bool>& until) {
  while (!until && !ended_) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  Stop();
}

}  // namespace brushlab
