#pragma once

// LinuxCNC's G-code interpreter (rs274, Debian linuxcnc-uspace) as an
// independent reader of the programs brushlab writes: it runs a program in
// batch mode and returns the canonical machining calls it makes.

#include <string>
#include <vector>

namespace brushlab::test {

// One canonical call: STRAIGHT_FEED(x, y, z, a, b, c), DWELL(s), ...
struct Rs274Call {
  std::string name;
  std::vector<double> args;
};

// rs274 from $BRUSHLAB_RS274, the PATH, or /usr/bin; "" if there is none.
std::string FindRs274();

// Runs rs274 on `gcode`; fails the running test if rs274 is missing or
// rejects a line. Returns its canonical calls (comments without arguments).
std::vector<Rs274Call> RunRs274(const std::string& gcode);

}  // namespace brushlab::test
