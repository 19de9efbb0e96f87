// Model files written and read back by the HDF5 C API (no brushlab code)
// against the names and layout docs/schema.md gives, and files damaged by
// hand refused with their path.

#include "datasets/model_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "datasets/file_kind.h"
#include "datasets/h5.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace c_api = test::c_api;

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

TEST(ModelFile, LayoutIsTheSchemasForOtherReaders) {
  test::TempDir dir;
  const std::string path = dir.File("m.h5");
  WriteModelFile(path, SmallModel());
  EXPECT_EQ(c_api::IntAttribute(path, "/model", "order_d"), 2);
  EXPECT_EQ(c_api::IntAttribute(path, "/model", "order_theta"), 1);
  // (16, (m+1)(n+1)) row-major, column i*(n+1)+j holds a_ij.
  std::vector<std::uint64_t> shape;
  const std::vector<double> values = c_api::ReadDoubles(path, "/model/coefficients", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{16, 6}));
  EXPECT_EQ(values[5 * 6 + 2 * 2 + 1], 521.0) << "row u3_mm, a_21";
  EXPECT_EQ(values[15 * 6 + 1 * 2 + 0], 1510.0) << "row v8_mm, a_10";
  EXPECT_EQ(c_api::ReadDoubles(path, "/model/pressure_range_mm"), (std::vector<double>{1.0, 15.0}));
  // The training table: one row per session, footprints as int64.
  EXPECT_EQ(c_api::ReadIntField(path, "/training/sessions", "footprints"),
            (std::vector<std::int64_t>{140, 10}));
  EXPECT_EQ(c_api::IntAttribute(path, "/fit", "rank"), 6);
  EXPECT_TRUE(c_api::Exists(path, "/fit/outliers"));
  EXPECT_FALSE(c_api::Exists(path, "/fit/cross_validation")) << "written only when run";
  EXPECT_EQ(c_api::IntAttribute(path, "/", "schema_version"), kModelSchemaVersion);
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
