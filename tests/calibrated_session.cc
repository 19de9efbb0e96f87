#include "tests/calibrated_session.h"

#include <filesystem>
#include <fstream>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "calibration/calibrate_session.h"
#include "datasets/error.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab::test {

void MakeCalibratedSession(const std::string& session_path) {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {4, 8, 12};
  const Plan plan = MakeGridPlan(grid, LayoutOptions());
  SessionMetadata metadata;
  metadata.operator_name = "test";
  metadata.brush = "virtual brush 'fresh'";
  CreateSessionFile(session_path, metadata, plan);

  PhotoOptions photo_options;
  photo_options.width_px = 4500;
  photo_options.height_px = 3000;
  const RenderedPhoto photo = RenderSheetPhoto(plan.sheets[0], SynthesizePlanInk(plan, 0),
                                               LoadBrushProfile("fresh"), photo_options);
  const std::vector<std::uint8_t> jpeg = EncodePhoto(photo.image, PhotoFormat::kJpeg, 92);
  const std::string photo_path =
      (std::filesystem::path(session_path).parent_path() / "sheet-0.jpg").string();
  {
    std::ofstream out(photo_path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
    if (!out) throw Error(photo_path + ": cannot write the photo");
  }
  SessionWriter writer(session_path);
  CalibrateSheetPhoto(writer, 0, photo_path);
}

const std::string& SharedCalibratedSession() {
  static const TempDir* dir = new TempDir;
  static const std::string path = [] {
    const std::string p = dir->File("calibrated.h5");
    MakeCalibratedSession(p);
    return p;
  }();
  return path;
}

}  // namespace brushlab::test
