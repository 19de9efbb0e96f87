// make_calibrated_session PATH: the small calibrated session of
// tests/calibrated_session.h, for the browser test of brushlab review.

#include <iostream>

#include "tests/calibrated_session.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_calibrated_session SESSION.h5\n";
    return 2;
  }
  try {
    brushlab::test::MakeCalibratedSession(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "make_calibrated_session: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
