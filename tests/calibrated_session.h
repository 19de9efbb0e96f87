#pragma once

// A small calibrated session for the review tool's tests: a 2 x 3 grid
// (inclinations 10, 30 deg; pressures 4, 8, 12 mm) drawn with the virtual
// brush, photographed by the virtual camera and calibrated, so that it has
// photos, a top view, automatic footprints and their outlines.

#include <string>

namespace brushlab::test {

// Writes the session at `session_path` (and the photo beside it as
// sheet-0.jpg); throws brushlab::Error if the file exists.
void MakeCalibratedSession(const std::string& session_path);

// The session made once per test program, in a folder of its own kept to the
// program's end: a test that changes it works on a copy.
const std::string& SharedCalibratedSession();

}  // namespace brushlab::test
