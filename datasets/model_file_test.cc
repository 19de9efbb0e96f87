// Model files written and read back by the HDF5 C API (no brushlab code)
// against the names and layout docs/schema.md gives, and files damaged by
// hand refused with their path.

#include "datasets/model_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "datasets/file_kind.h"
#include "datasets/h5.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;

// Orders (2, 1): 6 terms; coefficient (r, i, j) = 100 r + 10 i + j.
ModelFileData SmallModel() {
  ModelFileData m;
  m.brush = "fresh";
  m.order_d = 2;
  m.order_theta = 1;
  for (int r = 0; r < 16; ++r) {
    for (int i = 0; i <= 2; ++i) {
      for (int j = 0; j <= 1; ++j) m.coefficients.push_back(100.0 * r + 10.0 * i + j);
    }
  }
  m.pressure_min_mm = 1;
  m.pressure_max_mm = 15;
  m.inclination_min_deg = 5;
  m.inclination_max_deg = 50;
  m.training = {{"id-a", std::string(64, 'a'), "a.h5", 140}, {"id-b", std::string(64, 'b'), "b.h5", 10}};
  m.rms_mm.assign(16, 0.05);
  m.rank = 6;
  m.condition_number = 12.5;
  m.footprints = 150;
  m.fit_method = "huber";
  m.outliers = {{"id-b", 7, 0.9, 6.5}};
  return m;
}

std::int64_t IntAttribute(hid_t object, const char* name) {
  std::int64_t value = -1;
  const hid_t a = H5Aopen(object, name, H5P_DEFAULT);
  EXPECT_GE(H5Aread(a, H5T_NATIVE_INT64, &value), 0) << name;
  H5Aclose(a);
  return value;
}

TEST(ModelFile, LayoutIsTheSchemasForOtherReaders) {
  test::TempDir dir;
  const std::string path = dir.File("m.h5");
  WriteModelFile(path, SmallModel());
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t model = H5Gopen2(file, "/model", H5P_DEFAULT);
  EXPECT_EQ(IntAttribute(model, "order_d"), 2);
  EXPECT_EQ(IntAttribute(model, "order_theta"), 1);
  // (16, (m+1)(n+1)) row-major, column i*(n+1)+j holds a_ij.
  const hid_t coefficients = H5Dopen2(model, "coefficients", H5P_DEFAULT);
  const hid_t space = H5Dget_space(coefficients);
  hsize_t dims[2] = {0, 0};
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 2);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], 16u);
  EXPECT_EQ(dims[1], 6u);
  std::vector<double> values(96);
  H5Dread(coefficients, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  EXPECT_EQ(values[5 * 6 + 2 * 2 + 1], 521.0) << "row u3_mm, a_21";
  EXPECT_EQ(values[15 * 6 + 1 * 2 + 0], 1510.0) << "row v8_mm, a_10";
  double range[2] = {0, 0};
  const hid_t pressure = H5Dopen2(model, "pressure_range_mm", H5P_DEFAULT);
  H5Dread(pressure, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, range);
  EXPECT_EQ(range[0], 1.0);
  EXPECT_EQ(range[1], 15.0);
  // The training table: one row per session, footprints as int64.
  struct Row {
    std::int64_t footprints;
  };
  const hid_t sessions = H5Dopen2(file, "/training/sessions", H5P_DEFAULT);
  const hid_t row = H5Tcreate(H5T_COMPOUND, sizeof(Row));
  H5Tinsert(row, "footprints", 0, H5T_NATIVE_INT64);
  Row rows[2] = {{0}, {0}};
  const hid_t rows_space = H5Dget_space(sessions);
  EXPECT_EQ(H5Sget_simple_extent_npoints(rows_space), 2);
  H5Dread(sessions, row, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows);
  EXPECT_EQ(rows[0].footprints, 140);
  EXPECT_EQ(rows[1].footprints, 10);
  const hid_t fit = H5Gopen2(file, "/fit", H5P_DEFAULT);
  EXPECT_EQ(IntAttribute(fit, "rank"), 6);
  EXPECT_GT(H5Lexists(fit, "outliers", H5P_DEFAULT), 0);
  EXPECT_EQ(H5Lexists(fit, "cross_validation", H5P_DEFAULT), 0) << "written only when run";
  EXPECT_EQ(IntAttribute(file, "schema_version"), kModelSchemaVersion);
  H5Gclose(fit);
  H5Sclose(rows_space);
  H5Tclose(row);
  H5Dclose(sessions);
  H5Dclose(pressure);
  H5Sclose(space);
  H5Dclose(coefficients);
  H5Gclose(model);
  H5Fclose(file);
}

TEST(ModelFile, ReadsBackWhatWasWritten) {
  test::TempDir dir;
  const std::string path = dir.File("m.h5");
  const ModelFileData written = SmallModel();
  WriteModelFile(path, written);
  const ModelFileData m = ReadModelFile(path);
  EXPECT_EQ(m.model_id.size(), 36u) << "a fresh UUID";
  EXPECT_EQ(m.coefficients, written.coefficients);
  EXPECT_EQ(m.inclination_max_deg, 50.0);
  ASSERT_EQ(m.training.size(), 2u);
  EXPECT_EQ(m.training[1].file_name, "b.h5");
  EXPECT_EQ(m.fit_method, "huber");
  ASSERT_EQ(m.outliers.size(), 1u);
  EXPECT_EQ(m.outliers[0].stroke, 7);
  EXPECT_TRUE(m.sigma_mm.empty());
  EXPECT_TRUE(m.cross_validation.empty());
  EXPECT_EQ(ModelCoordinateNames().front(), "u1_mm");
  EXPECT_EQ(ModelCoordinateNames()[15], "v8_mm");
}

TEST(ModelFile, ReplacesOnlyWhenAskedAndOnlyAModel) {
  test::TempDir dir;
  const std::string path = dir.File("m.h5");
  WriteModelFile(path, SmallModel());
  EXPECT_FALSE(ErrorOf([&] { WriteModelFile(path, SmallModel()); }).empty()) << "an existing file kept";
  ModelFileData other = SmallModel();
  other.brush = "worn";
  WriteModelFile(path, other, /*replace=*/true);
  EXPECT_EQ(ReadModelFile(path).brush, "worn");
  std::ofstream(dir.File("notes.txt")) << "keep me\n";
  EXPECT_THAT(ErrorOf([&] { WriteModelFile(dir.File("notes.txt"), SmallModel(), true); }),
              HasSubstr("notes.txt: is not a brushlab file"));
  ModelFileData negative = SmallModel();
  negative.order_d = -1;
  EXPECT_THAT(ErrorOf([&] { WriteModelFile(dir.File("n.h5"), negative); }), HasSubstr("model orders must be >= 0"));
}

TEST(ModelFile, DamagedFilesAreRefusedWithTheirPath) {
  test::TempDir dir;
  const std::string path = dir.File("m.h5");
  WriteModelFile(path, SmallModel());
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    file.OpenGroup("/model").SetAttribute("order_d", std::int64_t{3});
    file.Close();
  }
  EXPECT_THAT(ErrorOf([&] { ReadModelFile(path); }),
              HasSubstr("/model/coefficients: shape does not match orders (3, 1): expected (16, 8)"));
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    file.OpenGroup("/model").SetAttribute("order_d", std::int64_t{21});
    file.Close();
  }
  EXPECT_THAT(ErrorOf([&] { ReadModelFile(path); }), HasSubstr("/model: orders (21, 1) out of range 0..20"));
  EXPECT_THAT(ErrorOf([&] { ReadModelFile(dir.File("none.h5")); }), HasSubstr("none.h5: no such file"));
}

}  // namespace
}  // namespace brushlab
