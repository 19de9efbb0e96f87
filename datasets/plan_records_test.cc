#include "datasets/plan_records.h"

#include <gtest/gtest.h>

#include "datasets/h5.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace c_api = test::c_api;

TEST(PlanCharacters, RoundTripThroughTheCApi) {
  test::TempDir dir;
  const std::string path = dir.File("p.h5");
  {
    h5::File file = h5::File::Create(path);
    PlanCharacterTable().Write(file, "characters", {{105.0, 148.5, 100.0}, {-2.5, 0.25, 40.0}});
    file.Close();
  }
  EXPECT_EQ(c_api::ReadDoubleField(path, "/characters", "x_mm"), (std::vector<double>{105.0, -2.5}));
  EXPECT_EQ(c_api::ReadDoubleField(path, "/characters", "y_mm"), (std::vector<double>{148.5, 0.25}));
  EXPECT_EQ(c_api::ReadDoubleField(path, "/characters", "size_mm"), (std::vector<double>{100.0, 40.0}));
  EXPECT_EQ(c_api::StringsAttribute(path, "/characters", "units"),
            (std::vector<std::string>{"mm", "mm", "mm"}));

  c_api::WriteCompound(path, "/other", {{"size_mm", std::vector<double>{80.0}},
                                        {"x_mm", std::vector<double>{1.0}},
                                        {"y_mm", std::vector<double>{2.0}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<PlanCharacterRecord> rows = PlanCharacterTable().Read(file.OpenDataset("/other"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].x_mm, 1.0);
  EXPECT_EQ(rows[0].y_mm, 2.0);
  EXPECT_EQ(rows[0].size_mm, 80.0);
}

TEST(PlanFigures, RoundTripThroughTheCApiAndOlderFilesHaveNoMethod) {
  test::TempDir dir;
  const std::string path = dir.File("p.h5");
  {
    h5::File file = h5::File::Create(path);
    PlanFiguresTable().Write(file, "figures",
                             {{"simulated", "fresh", "inside", 0.875, 0.0625, 0.8125, 1234.5},
                              {"robot", "worn", "width", 0.75, 0.125, 0.6875, 1234.5}});
    file.Close();
  }
  const std::string d = "/figures";
  EXPECT_EQ(c_api::ReadStringField(path, d, "kind"), (std::vector<std::string>{"simulated", "robot"}));
  EXPECT_EQ(c_api::ReadStringField(path, d, "brush"), (std::vector<std::string>{"fresh", "worn"}));
  EXPECT_EQ(c_api::ReadStringField(path, d, "method"), (std::vector<std::string>{"inside", "width"}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "coverage"), (std::vector<double>{0.875, 0.75}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying"), (std::vector<double>{0.0625, 0.125}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "iou"), (std::vector<double>{0.8125, 0.6875}));
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "target_area_mm2")[1], 1234.5);
  EXPECT_EQ(c_api::StringsAttribute(path, d, "units"),
            (std::vector<std::string>{"", "", "", "1", "1", "1", "mm^2"}));

  c_api::WriteCompound(path, "/old", {{"kind", std::vector<std::string>{"robot"}},
                                      {"brush", std::vector<std::string>{"fresh"}},
                                      {"coverage", std::vector<double>{0.5}},
                                      {"outlying", std::vector<double>{0.25}},
                                      {"iou", std::vector<double>{0.375}},
                                      {"target_area_mm2", std::vector<double>{99.0}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<PlanFiguresRecord> rows = PlanFiguresTable().Read(file.OpenDataset("/old"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].kind, "robot");
  EXPECT_EQ(rows[0].brush, "fresh");
  EXPECT_EQ(rows[0].method, "");
  EXPECT_EQ(rows[0].coverage, 0.5);
  EXPECT_EQ(rows[0].outlying, 0.25);
  EXPECT_EQ(rows[0].iou, 0.375);
  EXPECT_EQ(rows[0].target_area_mm2, 99.0);
}

// The per-part columns are named after the parts, each holding its own
// part's value.
TEST(AssessmentRegions, EachPartHasItsNamedColumns) {
  test::TempDir dir;
  const std::string path = dir.File("p.h5");
  AssessmentRegionRecord r;
  r.scope = "stroke";
  r.index = 3;
  r.target_mm2 = 100.0;
  r.ink_mm2 = 95.0;
  r.covered_mm2 = 90.0;
  r.missed_mm2 = 10.0;
  r.outlying_mm2 = 5.0;
  r.coverage = 0.9;
  r.outlying = 0.05;
  r.iou = 90.0 / 105.0;
  for (std::size_t p = 0; p < kAssessedPartNames.size(); ++p) {
    r.missed_by_part_mm2[p] = 1.0 + p;
    r.outlying_by_part_mm2[p] = 0.5 * p;
  }
  {
    h5::File file = h5::File::Create(path);
    AssessmentRegionTable().Write(file, "regions", {r});
    file.Close();
  }
  const std::string d = "/regions";
  EXPECT_EQ(c_api::ReadStringField(path, d, "scope")[0], "stroke");
  EXPECT_EQ(c_api::ReadIntField(path, d, "index")[0], 3);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "target_mm2")[0], 100.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "ink_mm2")[0], 95.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "covered_mm2")[0], 90.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "missed_mm2")[0], 10.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying_mm2")[0], 5.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "coverage")[0], 0.9);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying")[0], 0.05);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "iou")[0], 90.0 / 105.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "missed_start_mm2")[0], 1.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "missed_crossing_mm2")[0], 6.0);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying_body_mm2")[0], 0.5);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying_hook_mm2")[0], 2.0);
  EXPECT_EQ(c_api::Fields(path, d).size(), 10 + 2 * kAssessedPartNames.size());

  std::vector<c_api::CompoundColumn> columns = {
      {"scope", std::vector<std::string>{"sheet"}}, {"index", std::vector<std::int64_t>{-1}},
      {"target_mm2", std::vector<double>{1}},       {"ink_mm2", std::vector<double>{2}},
      {"covered_mm2", std::vector<double>{3}},      {"missed_mm2", std::vector<double>{4}},
      {"outlying_mm2", std::vector<double>{5}},     {"coverage", std::vector<double>{6}},
      {"outlying", std::vector<double>{7}},         {"iou", std::vector<double>{8}}};
  for (std::size_t p = 0; p < kAssessedPartNames.size(); ++p) {
    const std::string part = kAssessedPartNames[p];
    columns.push_back({"missed_" + part + "_mm2", std::vector<double>{10.0 + p}});
    columns.push_back({"outlying_" + part + "_mm2", std::vector<double>{20.0 + p}});
  }
  c_api::WriteCompound(path, "/other", columns);
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<AssessmentRegionRecord> rows = AssessmentRegionTable().Read(file.OpenDataset("/other"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].scope, "sheet");
  EXPECT_EQ(rows[0].index, -1);
  EXPECT_EQ(rows[0].target_mm2, 1);
  EXPECT_EQ(rows[0].ink_mm2, 2);
  EXPECT_EQ(rows[0].covered_mm2, 3);
  EXPECT_EQ(rows[0].missed_mm2, 4);
  EXPECT_EQ(rows[0].outlying_mm2, 5);
  EXPECT_EQ(rows[0].coverage, 6);
  EXPECT_EQ(rows[0].outlying, 7);
  EXPECT_EQ(rows[0].iou, 8);
  for (std::size_t p = 0; p < kAssessedPartNames.size(); ++p) {
    EXPECT_EQ(rows[0].missed_by_part_mm2[p], 10.0 + p) << kAssessedPartNames[p];
    EXPECT_EQ(rows[0].outlying_by_part_mm2[p], 20.0 + p) << kAssessedPartNames[p];
  }
}

TEST(AssessmentSamples, RoundTripThroughTheCApi) {
  test::TempDir dir;
  const std::string path = dir.File("p.h5");
  {
    h5::File file = h5::File::Create(path);
    AssessmentSampleTable().Write(file, "samples", {{2, 14, "hook", 0.5, 0.25, 0.125, 1.5}});
    file.Close();
  }
  const std::string d = "/samples";
  EXPECT_EQ(c_api::ReadIntField(path, d, "stroke")[0], 2);
  EXPECT_EQ(c_api::ReadIntField(path, d, "sample")[0], 14);
  EXPECT_EQ(c_api::ReadStringField(path, d, "part")[0], "hook");
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "missed_left_mm2")[0], 0.5);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "missed_right_mm2")[0], 0.25);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying_left_mm2")[0], 0.125);
  EXPECT_EQ(c_api::ReadDoubleField(path, d, "outlying_right_mm2")[0], 1.5);

  c_api::WriteCompound(path, "/other", {{"outlying_right_mm2", std::vector<double>{4}},
                                        {"outlying_left_mm2", std::vector<double>{3}},
                                        {"missed_right_mm2", std::vector<double>{2}},
                                        {"missed_left_mm2", std::vector<double>{1}},
                                        {"part", std::vector<std::string>{"turn"}},
                                        {"sample", std::vector<std::int32_t>{7}},
                                        {"stroke", std::vector<std::int32_t>{1}}});
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  const std::vector<AssessmentSampleRecord> rows = AssessmentSampleTable().Read(file.OpenDataset("/other"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].stroke, 1);
  EXPECT_EQ(rows[0].sample, 7);
  EXPECT_EQ(rows[0].part, "turn");
  EXPECT_EQ(rows[0].missed_left_mm2, 1);
  EXPECT_EQ(rows[0].missed_right_mm2, 2);
  EXPECT_EQ(rows[0].outlying_left_mm2, 3);
  EXPECT_EQ(rows[0].outlying_right_mm2, 4);
}

}  // namespace
}  // namespace brushlab
