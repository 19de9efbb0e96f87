#pragma once

// One photo of a small sheet with a known answer, shared by the calibration
// tests: sheet 0 of a 2 x 3 grid (inclinations 10, 30 deg; pressures 4, 8,
// 12 mm) without registration marks, drawn with the virtual brush "fresh"
// and photographed by the virtual camera at 4500 x 3000 px, with the
// renderer's true homography and the photo as a JPEG (quality 92).

#include <cstdint>
#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "datasets/session.h"

namespace brushlab::test {

struct SmallSheetPhoto {
  Plan plan;
  BrushProfile profile;
  RenderedPhoto photo;
  std::vector<std::uint8_t> jpeg;
};

// The plan above (no photo rendered).
Plan SmallSheetPlan();
// The camera above.
PhotoOptions SmallSheetPhotoOptions();
// Rendered once per test program, on first use.
const SmallSheetPhoto& SharedSmallSheetPhoto();

}  // namespace brushlab::test
