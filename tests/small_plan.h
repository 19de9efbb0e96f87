#pragma once

// A small hand-made plan for the tests of the session file and what reads
// it: a 2 x 3 grid (inclinations 5, 10 deg; pressures 1, 2, 3 mm), its six
// strokes alternating between two A3 sheets of two markers each, with two
// layout values. Every number is written out, so that a test can check
// what it reads back against it.

#include "datasets/session.h"

namespace brushlab::test {

inline Plan SmallTwoSheetPlan() {
  Plan plan;
  plan.grid.inclinations_deg = {5, 10};
  plan.grid.pressures_mm = {1, 2, 3};
  int n = 0;
  for (double t : plan.grid.inclinations_deg) {
    for (double d : plan.grid.pressures_mm) {
      plan.strokes.push_back({n, t, d, n % 2, 20.0 + n, 100.5 - n, 90.0, 50.0});
      ++n;
    }
  }
  for (int k = 0; k < 2; ++k) {
    SheetPlan sheet;
    sheet.width_mm = 420;
    sheet.height_mm = 297;
    sheet.dictionary = "DICT_4X4_50";
    sheet.markers = {{6 * k, 20, 20, 20}, {6 * k + 1, 400, 277, 20}};
    plan.sheets.push_back(sheet);
  }
  plan.layout = {{"stroke_length_mm", 50.0}, {"dwell_s", 4.0}};
  return plan;
}

}  // namespace brushlab::test
