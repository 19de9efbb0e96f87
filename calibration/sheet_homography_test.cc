// The markers' homography against the renderer's true one, and photos it
// must refuse.

#include "calibration/sheet_homography.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "acquisition/virtual/sheet_renderer.h"
#include "datasets/error.h"
#include "imaging/photo_io.h"
#include "tests/small_sheet_photo.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using test::SharedSmallSheetPhoto;
using test::SmallSheetPhoto;
using test::SmallSheetPhotoOptions;

TEST(SheetHomography, MatchesTheRenderersTrueHomography) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, r.plan.sheets[0], "sheet-0.jpg");
  EXPECT_EQ(h.markers_found.size(), r.plan.sheets[0].markers.size());
  EXPECT_EQ(h.num_inliers, 4 * static_cast<int>(r.plan.sheets[0].markers.size()));
  EXPECT_LT(h.rms_px, 0.6);
  // Over the stroke area, the estimated and the true mapping agree to a
  // fraction of a pixel.
  double worst = 0;
  for (double x = 20; x <= 400; x += 20) {
    for (double y = 20; y <= 280; y += 20) {
      double ex, ey, tx, ty;
      MapPoint(h.image_from_sheet, x, y, &ex, &ey);
      ApplyHomography(r.photo.photo_from_sheet, x, y, &tx, &ty);
      worst = std::max(worst, std::hypot(ex - tx, ey - ty));
    }
  }
  EXPECT_LT(worst, 0.5) << "px";
}

TEST(SheetHomography, BlankPhotoNamesTheMarkersFound) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  Image8 blank;
  blank.width = 1200;
  blank.height = 800;
  blank.pixels.assign(1200 * 800, 200);
  const std::string message =
      ErrorOf([&] { EstimateSheetHomography(blank, r.plan.sheets[0], "blank.png"); });
  EXPECT_NE(message.find("blank.png: found markers none of 0, 1"), std::string::npos) << message;
}

TEST(SheetHomography, PhotoOfAnotherSheetIsRefused) {
  const SmallSheetPhoto& r = SharedSmallSheetPhoto();
  SheetPlan other = r.plan.sheets[0];
  for (Marker& m : other.markers) m.id += 20;
  const Image8 gray = DecodePhotoGray(r.jpeg, "sheet-0.jpg");
  const std::string message = ErrorOf([&] { EstimateSheetHomography(gray, other, "sheet-0.jpg"); });
  EXPECT_NE(message.find("found markers none of 20"), std::string::npos) << message;
  EXPECT_NE(message.find("this sheet does not have"), std::string::npos) << message;
}

}  // namespace
}  // namespace brushlab
