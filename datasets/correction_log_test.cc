#include "datasets/correction_log.h"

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

std::vector<CorrectionRecord> TwoCorrections() {
  return {{12, 3, 1.25, -2.5, 1.75, -2.0, "ada", "2026-03-01T10:00:00Z", "tip fixed"},
          {40, 0, kNaN, kNaN, kNaN, kNaN, "李", "2026-03-02T11:30:00Z", "smudged"}};
}

// The log as h5py or any reader sees it: the documented fields by name,
// with their values and per-field units.
TEST(CorrectionLog, WritesTheDocumentedFieldsReadByTheCApi) {
  test::TempDir dir;
  const std::string path = dir.File("c.h5");
  {
    h5::File file = h5::File::Create(path);
    CorrectionLogTable().Write(file, "corrections", TwoCorrections());
    file.Close();
  }
  EXPECT_EQ(c_api::ReadIntField(path, "/corrections", "stroke"), (std::vector<std::int64_t>{12, 40}));
  EXPECT_EQ(c_api::ReadIntField(path, "/corrections", "vertex"), (std::vector<std::int64_t>{3, 0}));
  const std::vector<double> old_u = c_api::ReadDoubleField(path, "/corrections", "old_u_mm");
  EXPECT_EQ(old_u[0], 1.25);
  EXPECT_TRUE(std::isnan(old_u[1]));
  EXPECT_EQ(c_api::ReadDoubleField(path, "/corrections", "old_v_mm")[0], -2.5);
  EXPECT_EQ(c_api::ReadDoubleField(path, "/corrections", "new_u_mm")[0], 1.75);
  EXPECT_EQ(c_api::ReadDoubleField(path, "/corrections", "new_v_mm")[0], -2.0);
  EXPECT_EQ(c_api::ReadStringField(path, "/corrections", "operator"),
            (std::vector<std::string>{"ada", "李"}));
  EXPECT_EQ(c_api::ReadStringField(path, "/corrections", "time_utc")[1], "2026-03-02T11:30:00Z");
  EXPECT_EQ(c_api::ReadStringField(path, "/corrections", "note")[0], "tip fixed");
  EXPECT_EQ(c_api::StringsAttribute(path, "/corrections", "units"),
            (std::vector<std::string>{"1", "1", "mm", "mm", "mm", "mm", "", "", ""}));
}

// A log written by another tool, fields in another order and other
// integer widths, reads back as the records it holds.
TEST(CorrectionLog, ReadsALogAnotherToolWrote) {
  test::TempDir dir;
  const std::string path = dir.File("c.h5");
  c_api::WriteCompound(path, "/footprints/corrections",
                       {{"note", std::vector<std::string>{"moved", ""}},
                        {"stroke", std::vector<std::int64_t>{7, 8}},
                        {"vertex", std::vector<std::int64_t>{5, -1}},
                        {"old_u_mm", std::vector<double>{0.5, kNaN}},
                        {"old_v_mm", std::vector<double>{-4.0, kNaN}},
                        {"new_u_mm", std::vector<double>{0.25, kNaN}},
                        {"new_v_mm", std::vector<double>{-4.5, kNaN}},
                        {"operator", std::vector<std::string>{"bo", "cy"}},
                        {"time_utc", std::vector<std::string>{"t0", "t1"}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<CorrectionRecord> log =
      CorrectionLogTable().Read(file.OpenDataset("/footprints/corrections"));
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].stroke, 7);
  EXPECT_EQ(log[0].vertex, 5);
  EXPECT_EQ(log[1].vertex, -1);
  EXPECT_EQ(log[0].old_u_mm, 0.5);
  EXPECT_EQ(log[0].old_v_mm, -4.0);
  EXPECT_EQ(log[0].new_u_mm, 0.25);
  EXPECT_EQ(log[0].new_v_mm, -4.5);
  EXPECT_TRUE(std::isnan(log[1].new_u_mm));
  EXPECT_EQ(log[1].operator_name, "cy");
  EXPECT_EQ(log[1].time_utc, "t1");
  EXPECT_EQ(log[0].note, "moved");
  EXPECT_EQ(log[1].note, "");
}

TEST(OutlinePoints, RoundTripThroughTheCApi) {
  test::TempDir dir;
  const std::string path = dir.File("o.h5");
  {
    h5::File file = h5::File::Create(path);
    OutlinePointTable().Write(file, "outlines", {{3, 0.5, -1.5}, {3, 0.75, -1.25}, {9, -2, 4}});
    file.Close();
  }
  EXPECT_EQ(c_api::ReadIntField(path, "/outlines", "stroke"), (std::vector<std::int64_t>{3, 3, 9}));
  EXPECT_EQ(c_api::ReadDoubleField(path, "/outlines", "u_mm"), (std::vector<double>{0.5, 0.75, -2}));
  EXPECT_EQ(c_api::ReadDoubleField(path, "/outlines", "v_mm"), (std::vector<double>{-1.5, -1.25, 4}));
  EXPECT_EQ(c_api::StringsAttribute(path, "/outlines", "units"),
            (std::vector<std::string>{"1", "mm", "mm"}));

  c_api::WriteCompound(path, "/other", {{"v_mm", std::vector<double>{6.5}},
                                        {"u_mm", std::vector<double>{-0.5}},
                                        {"stroke", std::vector<std::int32_t>{2}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<OutlinePointRecord> points = OutlinePointTable().Read(file.OpenDataset("/other"));
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].stroke, 2);
  EXPECT_EQ(points[0].u_mm, -0.5);
  EXPECT_EQ(points[0].v_mm, 6.5);
}

}  // namespace
}  // namespace brushlab
