#include "datasets/calibration_records.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "datasets/h5.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace c_api = test::c_api;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> Names(const std::vector<c_api::StoredField>& fields) {
  std::vector<std::string> names;
  for (const c_api::StoredField& f : fields) names.push_back(f.name);
  return names;
}

CornerResidualRecord Corner() {
  CornerResidualRecord r;
  r.marker_id = 17;
  r.corner = 2;
  r.image_x_px = 1020.5;
  r.image_y_px = 77.25;
  r.sheet_x_mm = 30.0;
  r.sheet_y_mm = 267.0;
  r.residual_px = 0.125;
  r.inlier = false;
  r.residual_x_px = 0.1;
  r.residual_y_px = -0.075;
  r.residual_before_distortion_px = 3.5;
  return r;
}

TEST(CornerResiduals, WithALensModelAllColumnsAreStored) {
  test::TempDir dir;
  const std::string path = dir.File("c.h5");
  {
    h5::File file = h5::File::Create(path);
    CornerResidualTable().Write(file, "corners", {Corner()});
    file.Close();
  }
  const std::string d = "/corners";
  EXPECT_EQ(Names(c_api::Fields(path, d)),
            (std::vector<std::string>{"marker_id", "corner", "image_x_px", "image_y_px",
                                      "sheet_x_mm", "sheet_y_mm", "residual_px", "inlier",
                                      "residual_x_px", "residual_y_px",
                                      "residual_before_distortion_px"}));
  EXPECT_EQ(c_api::ReadIntField(path, d, "marker_id")[0], 17);
  EXPECT_EQ(c_api::ReadIntField(path, d, "corner")[0], 2);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "image_x_px")[0], 1020.5);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "image_y_px")[0], 77.25);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "sheet_x_mm")[0], 30.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "sheet_y_mm")[0], 267.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "residual_px")[0], 0.125);
  EXPECT_EQ(c_api::ReadIntField(path, d, "inlier")[0], 0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "residual_x_px")[0], 0.1);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "residual_y_px")[0], -0.075);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "residual_before_distortion_px")[0], 3.5);
  EXPECT_EQ(c_api::StringsAttribute(path, d, "units"),
            (std::vector<std::string>{"1", "1", "px", "px", "mm", "mm", "px", "1", "px", "px", "px"}));
}

// A sheet without a lens model stores none of its columns, and reading such
// a table leaves them NaN.
TEST(CornerResiduals, WithoutALensModelTheLensColumnsAreAbsentAndReadAsNaN) {
  test::TempDir dir;
  const std::string path = dir.File("c.h5");
  {
    h5::File file = h5::File::Create(path);
    CornerResidualTableWithoutLens().Write(file, "corners", {Corner()});
    file.Close();
  }
  EXPECT_EQ(Names(c_api::Fields(path, "/corners")),
            (std::vector<std::string>{"marker_id", "corner", "image_x_px", "image_y_px",
                                      "sheet_x_mm", "sheet_y_mm", "residual_px", "inlier"}));
  c_api::WriteCompound(path, "/other", {{"marker_id", std::vector<std::int64_t>{4}},
                                        {"corner", std::vector<std::int32_t>{1}},
                                        {"image_x_px", std::vector<double>{5.5}},
                                        {"image_y_px", std::vector<double>{6.5}},
                                        {"sheet_x_mm", std::vector<double>{7.5}},
                                        {"sheet_y_mm", std::vector<double>{8.5}},
                                        {"residual_px", std::vector<double>{0.5}},
                                        {"inlier", std::vector<std::int32_t>{1}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<CornerResidualRecord> rows = CornerResidualTable().Read(file.OpenDataset("/other"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].marker_id, 4);
  EXPECT_EQ(rows[0].corner, 1);
  EXPECT_EQ(rows[0].image_x_px, 5.5);
  EXPECT_EQ(rows[0].image_y_px, 6.5);
  EXPECT_EQ(rows[0].sheet_x_mm, 7.5);
  EXPECT_EQ(rows[0].sheet_y_mm, 8.5);
  EXPECT_EQ(rows[0].residual_px, 0.5);
  EXPECT_TRUE(rows[0].inlier);
  EXPECT_TRUE(std::isnan(rows[0].residual_x_px));
  EXPECT_TRUE(std::isnan(rows[0].residual_y_px));
  EXPECT_TRUE(std::isnan(rows[0].residual_before_distortion_px));
}

TEST(MarkResiduals, RoundTripThroughTheCApi) {
  test::TempDir dir;
  const std::string path = dir.File("m.h5");
  MarkResidualRecord used{151, 90.0, 12, 11, 0.25, -0.03125, true, ""};
  MarkResidualRecord lost{152, 180.0, 12, 0, kNaN, kNaN, false, "not found"};
  {
    h5::File file = h5::File::Create(path);
    MarkResidualTable().Write(file, "marks", {used, lost});
    file.Close();
  }
  const std::string d = "/marks";
  EXPECT_EQ(c_api::ReadIntField(path, d, "stroke"), (std::vector<std::int64_t>{151, 152}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "direction_deg"), (std::vector<double>{90.0, 180.0}));
  EXPECT_EQ(c_api::ReadIntField(path, d, "profiles"), (std::vector<std::int64_t>{12, 12}));
  EXPECT_EQ(c_api::ReadIntField(path, d, "found"), (std::vector<std::int64_t>{11, 0}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "across_mm")[0], 0.25);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "residual_mm")[0], -0.03125);
  EXPECT_TRUE(std::isnan(c_api::ReadDoubleField(path, d, "residual_mm")[1]));
  EXPECT_EQ(c_api::ReadIntField(path, d, "used"), (std::vector<std::int64_t>{1, 0}));
  EXPECT_EQ(c_api::ReadStringField(path, d, "why"), (std::vector<std::string>{"", "not found"}));

  c_api::WriteCompound(path, "/other", {{"why", std::vector<std::string>{"rejected"}},
                                        {"used", std::vector<std::int64_t>{0}},
                                        {"residual_mm", std::vector<double>{1.5}},
                                        {"across_mm", std::vector<double>{2.5}},
                                        {"found", std::vector<std::int32_t>{9}},
                                        {"profiles", std::vector<std::int32_t>{10}},
                                        {"direction_deg", std::vector<double>{270.0}},
                                        {"stroke", std::vector<std::int32_t>{153}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<MarkResidualRecord> rows = MarkResidualTable().Read(file.OpenDataset("/other"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].stroke, 153);
  EXPECT_EQ(rows[0].direction_deg, 270.0);
  EXPECT_EQ(rows[0].profiles, 10);
  EXPECT_EQ(rows[0].found, 9);
  EXPECT_EQ(rows[0].across_mm, 2.5);
  EXPECT_EQ(rows[0].residual_mm, 1.5);
  EXPECT_FALSE(rows[0].used);
  EXPECT_EQ(rows[0].why, "rejected");
}

TEST(StrokeFigures, RoundTripThroughTheCApi) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  StrokeFiguresRecord r;
  r.stroke = 5;
  r.sheet = 1;
  r.dwell_x_mm = 110.5;
  r.dwell_y_mm = 42.25;
  r.offset_along_mm = -0.5;
  r.offset_across_mm = 0.125;
  r.reference_end_offset_across_mm = 0.25;
  r.contrast_snr = 14.0;
  r.edge_fraction = 0.875;
  r.edge_width_mm = 0.3;
  r.origin = "registered";
  r.reference_along_mm = -0.0625;
  r.body_centre_across_mm = 0.375;
  {
    h5::File file = h5::File::Create(path);
    StrokeFiguresTable().Write(file, "strokes", {r, StrokeFiguresRecord{}});
    file.Close();
  }
  const std::string d = "/strokes";
  EXPECT_EQ(c_api::ReadIntField(path, d, "stroke"), (std::vector<std::int64_t>{5, 0}));
  EXPECT_EQ(c_api::ReadIntField(path, d, "sheet")[0], 1);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "dwell_x_mm")[0], 110.5);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "dwell_y_mm")[0], 42.25);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "offset_along_mm")[0], -0.5);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "offset_across_mm")[0], 0.125);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "reference_end_offset_across_mm")[0], 0.25);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "contrast_snr")[0], 14.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "edge_fraction")[0], 0.875);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "edge_width_mm")[0], 0.3);
  EXPECT_EQ(c_api::ReadStringField(path, d, "origin"), (std::vector<std::string>{"registered", ""}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "reference_along_mm")[0], -0.0625);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "body_centre_across_mm")[0], 0.375);
  // A stroke not measured is stored as NaN.
  EXPECT_TRUE(std::isnan(c_api::ReadDoubleField(path, d, "edge_width_mm")[1]));
}

// A session calibrated before the origin and the checks were stored: those
// read as "" and NaN, the rest as stored.
TEST(StrokeFigures, AnOlderTableReadsWithoutTheLaterColumns) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  c_api::WriteCompound(path, "/footprints/auto/strokes",
                       {{"stroke", std::vector<std::int32_t>{0, 1}},
                        {"sheet", std::vector<std::int32_t>{0, 0}},
                        {"dwell_x_mm", std::vector<double>{10.0, 30.0}},
                        {"dwell_y_mm", std::vector<double>{20.0, 20.0}},
                        {"offset_along_mm", std::vector<double>{0.5, kNaN}},
                        {"offset_across_mm", std::vector<double>{-0.5, kNaN}},
                        {"reference_end_offset_across_mm", std::vector<double>{-0.25, kNaN}},
                        {"contrast_snr", std::vector<double>{9.0, 1.0}},
                        {"edge_fraction", std::vector<double>{0.75, 0.0}},
                        {"edge_width_mm", std::vector<double>{0.2, kNaN}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<StrokeFiguresRecord> rows =
      StrokeFiguresTable().Read(file.OpenDataset("/footprints/auto/strokes"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].stroke, 1);
  EXPECT_EQ(rows[1].dwell_x_mm, 30.0);
  EXPECT_EQ(rows[0].offset_along_mm, 0.5);
  EXPECT_EQ(rows[0].offset_across_mm, -0.5);
  EXPECT_EQ(rows[0].reference_end_offset_across_mm, -0.25);
  EXPECT_EQ(rows[0].contrast_snr, 9.0);
  EXPECT_EQ(rows[0].edge_fraction, 0.75);
  EXPECT_EQ(rows[0].edge_width_mm, 0.2);
  EXPECT_TRUE(std::isnan(rows[1].offset_along_mm));
  EXPECT_EQ(rows[0].origin, "");
  EXPECT_TRUE(std::isnan(rows[0].reference_along_mm));
  EXPECT_TRUE(std::isnan(rows[0].body_centre_across_mm));
}

}  // namespace
}  // namespace brushlab
