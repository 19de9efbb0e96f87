#include "tests/small_sheet_photo.h"

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/synthetic_ink.h"

namespace brushlab::test {

Plan SmallSheetPlan() {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {4, 8, 12};
  // Without registration marks: the footprint frame of a sheet not
  // registered (calibration/sheet_registration_test.cc has the marks).
  LayoutOptions layout;
  layout.registration_marks = 0;
  return MakeGridPlan(grid, layout);
}

PhotoOptions SmallSheetPhotoOptions() {
  PhotoOptions options;
  options.width_px = 4500;
  options.height_px = 3000;
  return options;
}

const SmallSheetPhoto& SharedSmallSheetPhoto() {
  static const SmallSheetPhoto* shared = [] {
    auto* s = new SmallSheetPhoto;
    s->plan = SmallSheetPlan();
    s->profile = LoadBrushProfile("fresh");
    s->photo = RenderSheetPhoto(s->plan.sheets[0], SynthesizePlanInk(s->plan, 0), s->profile,
                                SmallSheetPhotoOptions());
    s->jpeg = EncodePhoto(s->photo.image, PhotoFormat::kJpeg, 92);
    return s;
  }();
  return *shared;
}

}  // namespace brushlab::test
