#include "datasets/record_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstring>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::brushlab::test::TempDir;
using ::testing::HasSubstr;

enum class Colour { kRed, kBlue };

struct Row {
  std::int32_t id = 0;
  double length_mm = 0.0;
  std::int64_t count = 0;
  std::string name;
  bool done = false;
  Colour colour = Colour::kRed;
  double extra_mm = -1.0;
};

const RecordTable<Row>& RowTable() {
  static const RecordTable<Row> table({
      MakeColumn("id", &Row::id, "1", "An id."),
      MakeColumn("length_mm", &Row::length_mm, "mm", "A length."),
      MakeColumn("count", &Row::count, "1", "A count."),
      MakeColumn("name", &Row::name, "ignored", "A name."),
      MakeColumn("done", &Row::done, "1", "A flag."),
      MakeColumn<std::string, Row>(
          "colour", "", "A colour by name.",
          [](const Row& r) { return std::string(r.colour == Colour::kRed ? "red" : "blue"); },
          [](Row& r, std::string text) {
            if (text != "red" && text != "blue") throw Error("'" + text + "' is not a colour");
            r.colour = text == "red" ? Colour::kRed : Colour::kBlue;
          }),
      MakeColumn("extra_mm", &Row::extra_mm, "mm", "Added later.", false),
  });
  return table;
}

TEST(RecordTable, FieldsDescribeTheColumns) {
  const std::vector<FieldSpec> fields = RowTable().Fields();
  ASSERT_EQ(fields.size(), 7u);
  EXPECT_EQ(fields[0].name, "id");
  EXPECT_EQ(fields[0].dtype, "int32");
  EXPECT_EQ(fields[1].dtype, "float64");
  EXPECT_EQ(fields[1].units, "mm");
  EXPECT_EQ(fields[2].dtype, "int64");
  EXPECT_EQ(fields[3].dtype, "string");
  EXPECT_EQ(fields[3].units, "");  // text has no units
  EXPECT_EQ(fields[4].dtype, "int32");
  EXPECT_EQ(fields[5].description, "A colour by name.");
  EXPECT_TRUE(fields[5].required);
  EXPECT_FALSE(fields[6].required);
}

// What is stored, seen through the HDF5 C API alone: a packed compound of
// the documented member types, in column order, and the per-field units.
TEST(RecordTable, WritesTheDocumentedCompoundType) {
  TempDir dir;
  const std::string path = dir.File("t.h5");
  const std::vector<Row> rows = {{3, 1.5, 1LL << 40, "α", true, Colour::kBlue, 2.0},
                                 {-1, -0.25, 7, "", false, Colour::kRed, 0.0}};
  {
    h5::File file = h5::File::Create(path);
    RowTable().Write(file, "rows", rows);
    file.Close();
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t dataset = H5Dopen2(file, "/rows", H5P_DEFAULT);
  const hid_t type = H5Dget_type(dataset);
  ASSERT_EQ(H5Tget_class(type), H5T_COMPOUND);
  ASSERT_EQ(H5Tget_nmembers(type), 7);
  const char* names[] = {"id", "length_mm", "count", "name", "done", "colour", "extra_mm"};
  const H5T_class_t classes[] = {H5T_INTEGER, H5T_FLOAT, H5T_INTEGER, H5T_STRING,
                                 H5T_INTEGER, H5T_STRING, H5T_FLOAT};
  const std::size_t sizes[] = {4, 8, 8, sizeof(char*), 4, sizeof(char*), 8};
  std::size_t packed = 0;
  for (unsigned i = 0; i < 7; ++i) {
    char* name = H5Tget_member_name(type, i);
    EXPECT_STREQ(name, names[i]);
    H5free_memory(name);
    const hid_t member = H5Tget_member_type(type, i);
    EXPECT_EQ(H5Tget_class(member), classes[i]) << names[i];
    EXPECT_EQ(H5Tget_size(member), sizes[i]) << names[i];
    EXPECT_EQ(H5Tget_member_offset(type, i), packed) << names[i];
    packed += H5Tget_size(member);
    H5Tclose(member);
  }
  // The int64 and the bool-as-int32 values, read through a one-member type.
  const hid_t count_type = H5Tcreate(H5T_COMPOUND, sizeof(std::int64_t));
  H5Tinsert(count_type, "count", 0, H5T_NATIVE_INT64);
  std::int64_t counts[2] = {0, 0};
  ASSERT_GE(H5Dread(dataset, count_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, counts), 0);
  EXPECT_EQ(counts[0], 1LL << 40);
  EXPECT_EQ(counts[1], 7);
  const hid_t done_type = H5Tcreate(H5T_COMPOUND, sizeof(std::int32_t));
  H5Tinsert(done_type, "done", 0, H5T_NATIVE_INT32);
  std::int32_t done[2] = {-5, -5};
  ASSERT_GE(H5Dread(dataset, done_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, done), 0);
  EXPECT_EQ(done[0], 1);
  EXPECT_EQ(done[1], 0);
  H5Tclose(done_type);
  H5Tclose(count_type);
  H5Tclose(type);
  H5Dclose(dataset);
  H5Fclose(file);

  const h5::File back = h5::File::Open(path, h5::File::Access::kReadOnly);
  EXPECT_EQ(back.OpenDataset("rows").GetStringsAttribute("units"),
            (std::vector<std::string>{"1", "mm", "1", "", "1", "", "mm"}));
}

TEST(RecordTable, RoundTrips) {
  TempDir dir;
  const std::vector<Row> rows = {{3, 1.5, 1LL << 40, "α", true, Colour::kBlue, 2.0},
                                 {-1, -0.25, 7, "", false, Colour::kRed, 0.0}};
  h5::File file = h5::File::Create(dir.File("t.h5"));
  RowTable().Write(file, "rows", rows);
  const std::vector<Row> back = RowTable().Read(file.OpenDataset("rows"));
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].id, rows[i].id);
    EXPECT_EQ(back[i].length_mm, rows[i].length_mm);
    EXPECT_EQ(back[i].count, rows[i].count);
    EXPECT_EQ(back[i].name, rows[i].name);
    EXPECT_EQ(back[i].done, rows[i].done);
    EXPECT_EQ(back[i].colour, rows[i].colour);
    EXPECT_EQ(back[i].extra_mm, rows[i].extra_mm);
  }
  RowTable().Write(file, "empty", {});
  EXPECT_TRUE(RowTable().Read(file.OpenDataset("empty")).empty());
}

// A table written by another tool (or an older brushlab): other widths, an
// unknown extra field, and without the field added later.
TEST(RecordTable, ReadsOtherWidthsAndOlderTables) {
  TempDir dir;
  h5::File file = h5::File::Create(dir.File("t.h5"));
  h5::Table table;
  table.Add("unknown", std::vector<double>{9, 9}, "1")
      .Add("id", std::vector<std::int64_t>{5, 6}, "1")
      .Add("length_mm", std::vector<double>{1, 2}, "mm")
      .Add("count", std::vector<std::int32_t>{-3, 4}, "1")
      .Add("name", std::vector<std::string>{"a", "b"})
      .Add("done", std::vector<std::int64_t>{2, 0}, "1")
      .Add("colour", std::vector<std::string>{"blue", "red"});
  file.WriteTable("old", table);
  const std::vector<Row> rows = RowTable().Read(file.OpenDataset("old"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].id, 5);
  EXPECT_EQ(rows[1].count, 4);
  EXPECT_EQ(rows[0].count, -3);
  EXPECT_TRUE(rows[0].done);
  EXPECT_EQ(rows[0].colour, Colour::kBlue);
  EXPECT_EQ(rows[0].extra_mm, -1.0);  // the record's default
}

TEST(RecordTable, BadTablesAreErrorsNamingTheDatasetAndRow) {
  TempDir dir;
  h5::File file = h5::File::Create(dir.File("t.h5"));
  h5::Table missing;
  missing.Add("id", std::vector<std::int32_t>{1}, "1");
  file.WriteTable("missing", missing);
  try {
    RowTable().Read(file.OpenDataset("missing"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/missing"));
    EXPECT_THAT(e.what(), HasSubstr("has no field 'length_mm'"));
  }
  const std::vector<Row> rows(3);
  h5::Table bad = RowTable().ToTable(rows);
  h5::Table with_bad_colour;
  for (const h5::Column& c : bad.columns()) {
    if (c.name == "colour") {
      with_bad_colour.Add("colour", std::vector<std::string>{"red", "red", "green"});
    } else {
      std::visit(
          [&](const auto& v) {
            using V = typename std::decay_t<decltype(v)>::value_type;
            if constexpr (std::is_same_v<V, std::string>) {
              with_bad_colour.Add(c.name, v);
            } else {
              with_bad_colour.Add(c.name, v, c.units);
            }
          },
          c.values);
    }
  }
  file.WriteTable("bad", with_bad_colour);
  try {
    RowTable().Read(file.OpenDataset("bad"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/bad: row 2: 'green' is not a colour"));
  }
  file.Write<double>("array", {2}, {1, 2}, "mm");
  EXPECT_THROW(RowTable().Read(file.OpenDataset("array")), Error);
}

}  // namespace
}  // namespace brushlab
