#include "calibration/stored_calibration.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/error.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace c_api = test::c_api;
using ::testing::HasSubstr;

// A sheet calibration as calibrate_session.cc writes it, with the lens
// model's fields when `lens`.
void WriteSheet(const h5::File& file, int sheet, bool lens) {
  const h5::Group group = file.OpenOrCreateGroup("/calibration/sheets/" + std::to_string(sheet));
  group.Write<double>("sheet_from_image", {3, 3}, {0.1, 0, -5, 0, -0.1, 300, 0, 0, 1}, "mm/px");
  h5::Table table;
  table.Add("marker_id", std::vector<std::int32_t>{4, 4}, "1")
      .Add("corner", std::vector<std::int32_t>{0, 1}, "1")
      .Add("image_x_px", std::vector<double>{100.5, 200.25}, "px")
      .Add("image_y_px", std::vector<double>{50.0, 51.0}, "px")
      .Add("sheet_x_mm", std::vector<double>{5.0, 15.0}, "mm")
      .Add("sheet_y_mm", std::vector<double>{295.0, 295.0}, "mm")
      .Add("residual_px", std::vector<double>{0.2, 0.7}, "px")
      .Add("inlier", std::vector<std::int32_t>{1, 0}, "1");
  if (lens) {
    table.Add("residual_x_px", std::vector<double>{0.12, -0.5}, "px")
        .Add("residual_y_px", std::vector<double>{0.16, 0.49}, "px")
        .Add("residual_before_distortion_px", std::vector<double>{1.5, 2.5}, "px");
    group.SetAttribute("rms_before_distortion_px", 1.25);
  }
  group.WriteTable("corner_residuals", table);
  group.SetAttribute("photo", static_cast<std::int64_t>(2));
  group.SetAttribute("rms_px", 0.2);
  group.SetAttribute("markers_found", "4,7,9");
  group.SetAttribute("calibrated_utc", "2024-05-01T10:00:00Z");
}

TEST(StoredCalibration, ReadsWhatCalibrateWrites) {
  test::TempDir dir;
  h5::File file = h5::File::Create(dir.File("s.h5"));
  WriteSheet(file, 1, false);
  EXPECT_FALSE(ReadSheetCalibration(file, 0).has_value());
  const auto s = ReadSheetCalibration(file, 1);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->sheet, 1);
  EXPECT_EQ(s->photo, 2);
  EXPECT_DOUBLE_EQ(s->rms_px, 0.2);
  EXPECT_EQ(s->markers_found, (std::vector<int>{4, 7, 9}));
  EXPECT_EQ(s->calibrated_utc, "2024-05-01T10:00:00Z");
  EXPECT_DOUBLE_EQ(s->sheet_from_image[2], -5.0);
  EXPECT_DOUBLE_EQ(s->sheet_from_image[4], -0.1);
  ASSERT_EQ(s->corners.size(), 2u);
  EXPECT_EQ(s->corners[1].corner.corner, 1);
  EXPECT_DOUBLE_EQ(s->corners[1].corner.image_x_px, 200.25);
  EXPECT_DOUBLE_EQ(s->corners[1].corner.residual_px, 0.7);
  EXPECT_TRUE(s->corners[0].corner.inlier);
  EXPECT_FALSE(s->corners[1].corner.inlier);
  EXPECT_FALSE(s->HasLensModel());
  EXPECT_TRUE(std::isnan(s->corners[0].residual_x_px));
  EXPECT_TRUE(std::isnan(s->corners[0].residual_before_distortion_px));
  EXPECT_FALSE(s->has_top_view);
}

TEST(StoredCalibration, ReadsTheLensModelsFieldsWherePresent) {
  test::TempDir dir;
  h5::File file = h5::File::Create(dir.File("s.h5"));
  WriteSheet(file, 0, true);
  const auto s = ReadSheetCalibration(file, 0);
  ASSERT_TRUE(s.has_value());
  EXPECT_TRUE(s->HasLensModel());
  EXPECT_DOUBLE_EQ(s->rms_before_distortion_px, 1.25);
  EXPECT_DOUBLE_EQ(s->corners[1].residual_x_px, -0.5);
  EXPECT_DOUBLE_EQ(s->corners[1].residual_y_px, 0.49);
  EXPECT_DOUBLE_EQ(s->corners[0].residual_before_distortion_px, 1.5);
}

TEST(StoredCalibration, MalformedIsAnErrorNamingThePath) {
  test::TempDir dir;
  h5::File file = h5::File::Create(dir.File("s.h5"));
  WriteSheet(file, 0, false);
  file.OpenGroup("/calibration/sheets/0").SetAttribute("markers_found", "4,x");
  try {
    ReadSheetCalibration(file, 0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/calibration/sheets/0"), std::string::npos) << e.what();
  }
}

TEST(StoredCalibration, StrokeFiguresAreNaNWhereNotMeasured) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  h5::File file = h5::File::Create(path);
  const std::vector<StrokeFiguresRecord> none = ReadStoredStrokeFigures(file, 3);
  ASSERT_EQ(none.size(), 3u);
  EXPECT_EQ(none[2].stroke, 2);
  EXPECT_TRUE(std::isnan(none[2].offset_across_mm));
  EXPECT_TRUE(std::isnan(none[0].dwell_x_mm));
  file.Close();
  // As a session calibrated before the origin and its checks were stored,
  // written by the HDF5 C API alone.
  const std::vector<double> nan3(3, NAN);
  c_api::WriteCompound(path, "/footprints/auto/strokes",
                       {{"stroke", std::vector<std::int32_t>{0, 1, 2}},
                        {"sheet", std::vector<std::int32_t>{0, 0, 1}},
                        {"dwell_x_mm", std::vector<double>{10, 20, 30}},
                        {"dwell_y_mm", std::vector<double>{5, 6, 7}},
                        {"offset_along_mm", std::vector<double>{0.1, -0.2, NAN}},
                        {"offset_across_mm", nan3},
                        {"reference_end_offset_across_mm", nan3},
                        {"contrast_snr", std::vector<double>{8, 9, 1}},
                        {"edge_fraction", nan3},
                        {"edge_width_mm", nan3}});
  const h5::File old = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<StrokeFiguresRecord> f = ReadStoredStrokeFigures(old, 3);
  EXPECT_EQ(f[1].offset_along_mm, -0.2);
  EXPECT_EQ(f[2].dwell_x_mm, 30);
  EXPECT_EQ(f[2].sheet, 1);
  EXPECT_EQ(f[1].contrast_snr, 9);
  EXPECT_TRUE(std::isnan(f[0].offset_across_mm));
  EXPECT_TRUE(std::isnan(f[0].body_centre_across_mm));  // a column the table lacks
  EXPECT_EQ(f[0].origin, "");
  EXPECT_THAT(test::ErrorOf([&] { ReadStoredStrokeFigures(old, 4); }),
              HasSubstr("/footprints/auto/strokes: 3 rows for a plan of 4 strokes"));
}

TEST(StoredCalibration, StrokeFiguresWithoutARequiredColumnAreAnErrorNamingIt) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  c_api::WriteCompound(path, "/footprints/auto/strokes",
                       {{"stroke", std::vector<std::int32_t>{0}},
                        {"offset_along_mm", std::vector<double>{0.1}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::string error = test::ErrorOf([&] { ReadStoredStrokeFigures(file, 1); });
  EXPECT_THAT(error, HasSubstr("/footprints/auto/strokes"));
  EXPECT_THAT(error, HasSubstr("'sheet'"));
}

}  // namespace
}  // namespace brushlab
