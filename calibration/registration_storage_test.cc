// A sheet's registration written to a session group and read back by the
// HDF5 C API (no brushlab code) against the schema's formula and names, and
// by brushlab's reader.

#include "calibration/registration_storage.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "datasets/h5.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

SheetRegistration Registered() {
  SheetRegistration r;
  r.status = RegistrationStatus::kRegistered;
  r.centre_x_mm = 148.5;
  r.centre_y_mm = 105.0;
  r.tx_mm = 1.25;
  r.ty_mm = -0.75;
  r.angle_deg = 0.4;
  r.scale_x = 1.001;
  r.scale_y = 0.999;
  r.sigma_tx_mm = 0.004;
  r.mark_offset_mm = 0.142;
  r.rms_mm = 0.008;
  r.robot_scatter_mm = 0.021;
  r.robot_scatter_source = "marks and prior";
  r.marks_scatter_mm = 0.023;
  r.path_error_mm = 0.024;
  r.centre_line_error_mm = 0.143;
  r.marks_planned = 2;
  r.marks_found = 2;
  r.marks_used = 1;
  MarkMeasurement used;
  used.stroke = 40;
  used.direction_deg = 90;
  used.profiles = 12;
  used.found = 11;
  used.across_mm = 0.31;
  used.residual_mm = 0.002;
  used.used = true;
  MarkMeasurement rejected = used;
  rejected.stroke = 41;
  rejected.residual_mm = 0.9;
  rejected.used = false;
  rejected.why = "residual 0.9 mm > 0.3 mm";
  r.marks = {used, rejected};
  return r;
}

// sheet_from_robot as the HDF5 C API reads it, with its attributes checked.
std::vector<double> ReadMatrixWithCApi(const std::string& path) {
  const std::string d = "/calibration/sheets/0/sheet_from_robot";
  std::vector<std::uint64_t> shape;
  const std::vector<double> m = test::c_api::ReadDoubles(path, d, &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{3, 3}));
  EXPECT_EQ(test::c_api::DoubleAttribute(path, d, "angle_deg"), 0.4);
  EXPECT_EQ(test::c_api::IntAttribute(path, d, "marks_used"), 1);
  return m;
}

struct ResidualRow {
  std::int64_t stroke;
  double residual_mm;
  std::int64_t used;
};

// mark_residuals as the HDF5 C API reads it (tests/hdf5_c_api.h).
std::vector<ResidualRow> ReadResidualsWithCApi(const std::string& path, std::vector<std::string>* why) {
  const std::string d = "/calibration/sheets/0/mark_residuals";
  const std::vector<std::int64_t> stroke = test::c_api::ReadIntField(path, d, "stroke");
  const std::vector<double> residual = test::c_api::ReadDoubleField(path, d, "residual_mm");
  const std::vector<std::int64_t> used = test::c_api::ReadIntField(path, d, "used");
  *why = test::c_api::ReadStringField(path, d, "why");
  std::vector<ResidualRow> rows;
  for (std::size_t i = 0; i < stroke.size(); ++i) rows.push_back({stroke[i], residual[i], used[i]});
  return rows;
}

TEST(RegistrationStorage, TheTransformIsTheSchemasFormulaAndTheMarksItsRows) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  const SheetRegistration r = Registered();
  {
    h5::File file = h5::File::Create(path);
    WriteSheetRegistration(file.CreateGroup("/calibration/sheets/0"), r);
    file.Close();
  }
  // docs/schema.md: M = [R(angle) diag(scale_x, scale_y) | c + t - R S c].
  const double a = r.angle_deg * std::numbers::pi / 180.0;
  const double rs[2][2] = {{std::cos(a) * r.scale_x, -std::sin(a) * r.scale_y},
                           {std::sin(a) * r.scale_x, std::cos(a) * r.scale_y}};
  const double c[2] = {r.centre_x_mm, r.centre_y_mm}, t[2] = {r.tx_mm, r.ty_mm};
  const std::vector<double> m = ReadMatrixWithCApi(path);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(m[static_cast<std::size_t>(3 * i)], rs[i][0], 1e-15);
    EXPECT_NEAR(m[static_cast<std::size_t>(3 * i + 1)], rs[i][1], 1e-15);
    EXPECT_NEAR(m[static_cast<std::size_t>(3 * i + 2)], c[i] + t[i] - rs[i][0] * c[0] - rs[i][1] * c[1], 1e-12);
  }
  EXPECT_EQ(m[6], 0.0);
  EXPECT_EQ(m[7], 0.0);
  EXPECT_EQ(m[8], 1.0);
  std::vector<std::string> why;
  const std::vector<ResidualRow> rows = ReadResidualsWithCApi(path, &why);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].stroke, 40);
  EXPECT_EQ(rows[0].used, 1);
  EXPECT_EQ(why[0], "");
  EXPECT_EQ(rows[1].stroke, 41);
  EXPECT_EQ(rows[1].residual_mm, 0.9);
  EXPECT_EQ(rows[1].used, 0);
  EXPECT_EQ(why[1], "residual 0.9 mm > 0.3 mm");
}

TEST(RegistrationStorage, ReadsBackWhatWasWrittenAndRewritesInPlace) {
  test::TempDir dir;
  h5::File file = h5::File::Create(dir.File("s.h5"));
  const h5::Group sheet = file.CreateGroup("/calibration/sheets/0");
  EXPECT_FALSE(ReadSheetRegistration(sheet).has_value()) << "a sheet calibrated before registration";
  WriteSheetRegistration(sheet, Registered());
  const auto back = ReadSheetRegistration(sheet);
  ASSERT_TRUE(back.has_value());
  const SheetRegistration r = Registered();
  EXPECT_EQ(back->status, RegistrationStatus::kRegistered);
  EXPECT_EQ(back->tx_mm, r.tx_mm);
  EXPECT_EQ(back->scale_y, r.scale_y);
  EXPECT_EQ(back->sigma_tx_mm, r.sigma_tx_mm);
  EXPECT_EQ(back->mark_offset_mm, r.mark_offset_mm);
  EXPECT_EQ(back->marks_found, 2);
  EXPECT_EQ(back->robot_scatter_mm, r.robot_scatter_mm);
  EXPECT_EQ(back->robot_scatter_source, "marks and prior");
  EXPECT_EQ(back->marks_scatter_mm, r.marks_scatter_mm);
  EXPECT_EQ(back->path_error_mm, r.path_error_mm);
  EXPECT_EQ(back->centre_line_error_mm, r.centre_line_error_mm);
  ASSERT_EQ(back->marks.size(), 2u);
  EXPECT_EQ(back->marks[1].why, r.marks[1].why);
  EXPECT_EQ(back->marks[1].profiles, 12);
  EXPECT_EQ(back->marks[1].found, 11);
  EXPECT_EQ(back->marks[1].across_mm, 0.31);
  EXPECT_FALSE(back->marks[1].used);
  // A fallback written over it: the marks' table goes with the old one.
  SheetRegistration fallback;
  fallback.status = RegistrationStatus::kFallback;
  fallback.reason = "2 of 16 marks found";
  WriteSheetRegistration(sheet, fallback);
  const auto again = ReadSheetRegistration(sheet);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->status, RegistrationStatus::kFallback);
  EXPECT_TRUE(std::isnan(again->path_error_mm)) << "not chosen for a fallback";
  EXPECT_EQ(again->reason, "2 of 16 marks found");
  EXPECT_TRUE(again->marks.empty());
  EXPECT_FALSE(sheet.Exists("mark_residuals"));
  // A placed sheet: its transform is used (the matrix stored is not the
  // identity), its origin is the centre line.
  SheetRegistration placed = Registered();
  placed.status = RegistrationStatus::kPlaced;
  WriteSheetRegistration(sheet, placed);
  const auto third = ReadSheetRegistration(sheet);
  ASSERT_TRUE(third.has_value());
  EXPECT_EQ(third->status, RegistrationStatus::kPlaced);
  EXPECT_TRUE(third->IsUsable());
  EXPECT_FALSE(third->OriginFromPath());
  EXPECT_EQ(sheet.OpenDataset("sheet_from_robot").Read<double>()[2], placed.Matrix()[2]);
  EXPECT_NE(placed.Matrix()[2], 0.0);
}

TEST(RegistrationStorage, AnUnknownStatusIsNamedWithItsPath) {
  test::TempDir dir;
  h5::File file = h5::File::Create(dir.File("s.h5"));
  const h5::Group sheet = file.CreateGroup("/calibration/sheets/0");
  WriteSheetRegistration(sheet, Registered());
  sheet.OpenDataset("sheet_from_robot").SetAttribute("status", "maybe");
  try {
    ReadSheetRegistration(sheet);
    ADD_FAILURE() << "read";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("/calibration/sheets/0/sheet_from_robot"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("maybe"));
  }
}

}  // namespace
}  // namespace brushlab
