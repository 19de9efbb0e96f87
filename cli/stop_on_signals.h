#pragma once

// Ctrl-C and SIGTERM during a command that runs a robot or serves one: they
// set StopFlag() for the library to stop at a safe point.

#include <signal.h>

#include <atomic>

namespace brushlab::cli {

// Turns true at SIGINT or SIGTERM while a StopOnSignals lives.
std::atomic<bool>& StopFlag();

// Catches the signals for the duration of a command (the flag cleared at
// the start), and restores what was there before.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

}  // namespace brushlab::cli
