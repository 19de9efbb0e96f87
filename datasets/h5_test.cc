#include "datasets/h5.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <limits>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab::h5 {
namespace {

using ::brushlab::test::TempDir;

TEST(H5, NumericArraysRoundTripRowMajor) {
  TempDir dir;
  const std::string path = dir.File("a.h5");
  std::vector<double> values(3 * 4 * 2);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = 0.5 * static_cast<double>(i);
  values[5] = std::numeric_limits<double>::quiet_NaN();
  {
    File file = File::Create(path);
    file.Write<double>("g/x", {3, 4, 2}, values, "mm");
    file.Write<std::int32_t>("g/i", {2}, {-7, 9}, "1");
    file.Write<std::uint32_t>("g/u", {3}, {0u, 1u, 4294967295u}, "1");
    file.Close();
  }
  const File file = File::Open(path, File::Access::kReadOnly);
  const Dataset x = file.OpenDataset("/g/x");
  EXPECT_EQ(x.shape(), (Shape{3, 4, 2}));
  EXPECT_EQ(x.GetStringAttribute("units"), "mm");
  const auto read = x.Read<double>();
  ASSERT_EQ(read.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) {
      EXPECT_TRUE(std::isnan(read[i]));
    } else {
      EXPECT_EQ(read[i], values[i]);
    }
  }
  // Row-major: element [1][2][1] is at flat index (1*4 + 2)*2 + 1, read back
  // through an HDF5 hyperslab, independently of our flat reader.
  hsize_t start[3] = {1, 2, 1}, count[3] = {1, 1, 1};
  hid_t space = H5Dget_space(x.id());
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hsize_t one = 1;
  hid_t mem = H5Screate_simple(1, &one, nullptr);
  double element = 0;
  ASSERT_GE(H5Dread(x.id(), H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &element), 0);
  H5Sclose(mem);
  H5Sclose(space);
  EXPECT_EQ(element, values[(1 * 4 + 2) * 2 + 1]);

  EXPECT_EQ(file.OpenDataset("g/i").Read<std::int32_t>(), (std::vector<std::int32_t>{-7, 9}));
  EXPECT_EQ(file.OpenDataset("g/u").Read<std::uint32_t>().back(), 4294967295u);
  // Conversion on reading: int32 to double.
  EXPECT_EQ(file.OpenDataset("g/i").Read<double>(), (std::vector<double>{-7.0, 9.0}));
}

TEST(H5, StringsAreVariableLengthUtf8) {
  TempDir dir;
  const std::string path = dir.File("s.h5");
  const std::vector<std::string> words = {"永", "", "brush 毛筆", "a"};
  {
    File file = File::Create(path);
    file.WriteStrings("words", words);
    file.SetAttribute("operator", std::string("林"));
    file.SetAttribute("list", std::vector<std::string>{"x", "yz"});
    file.Close();
  }
  const File file = File::Open(path, File::Access::kReadOnly);
  const Dataset d = file.OpenDataset("words");
  EXPECT_EQ(d.ReadStrings(), words);
  const TypeInfo type = d.type();
  EXPECT_TRUE(type.is_variable_string);
  EXPECT_TRUE(type.is_utf8);
  EXPECT_EQ(file.GetStringAttribute("operator"), "林");
  EXPECT_TRUE(file.AttributeType("operator").is_utf8);
  EXPECT_EQ(file.GetStringsAttribute("list"), (std::vector<std::string>{"x", "yz"}));
}

TEST(H5, TablesRoundTripByFieldName) {
  TempDir dir;
  const std::string path = dir.File("t.h5");
  Table table;
  table.Add("id", std::vector<std::int32_t>{3, 1, 2}, "1")
      .Add("x_mm", std::vector<double>{1.5, -2.25, 1e300}, "mm")
      .Add("name", std::vector<std::string>{"a", "永和", ""})
      .Add("big", std::vector<std::int64_t>{1LL << 40, -1, 0}, "1");
  {
    File file = File::Create(path);
    file.WriteTable("t", table);
    file.Close();
  }
  const File file = File::Open(path, File::Access::kReadOnly);
  const Dataset d = file.OpenDataset("t");
  const Table back = d.ReadTable();
  ASSERT_EQ(back.rows(), 3u);
  EXPECT_EQ(back.Int32s("id"), table.Int32s("id"));
  EXPECT_EQ(back.Doubles("x_mm"), table.Doubles("x_mm"));
  EXPECT_EQ(back.Strings("name"), table.Strings("name"));
  EXPECT_EQ(back.Int64s("big"), table.Int64s("big"));
  EXPECT_EQ(back.Get("x_mm").units, "mm");
  EXPECT_EQ(d.GetStringsAttribute("units"), (std::vector<std::string>{"1", "mm", "", "1"}));
  // A single field read converts: int32 -> double.
  EXPECT_EQ(d.ReadDoubleField("id"), (std::vector<double>{3, 1, 2}));
  EXPECT_THROW(d.ReadDoubleField("nope"), Error);
}

TEST(H5, EmptyTableAndArray) {
  TempDir dir;
  const std::string path = dir.File("e.h5");
  {
    File file = File::Create(path);
    Table table;
    table.Add("x", std::vector<double>{}, "mm").Add("s", std::vector<std::string>{});
    file.WriteTable("t", table);
    file.Write<double>("a", {0, 8, 2}, {}, "mm");
    file.Close();
  }
  const File file = File::Open(path, File::Access::kReadOnly);
  EXPECT_EQ(file.OpenDataset("t").ReadTable().rows(), 0u);
  EXPECT_EQ(file.OpenDataset("a").shape(), (Shape{0, 8, 2}));
  EXPECT_TRUE(file.OpenDataset("a").Read<double>().empty());
}

TEST(H5, ImagesAreChunkedDeflatedAndMarked) {
  TempDir dir;
  const std::string path = dir.File("i.h5");
  const std::uint64_t h = 600, w = 700;
  std::vector<std::uint8_t> pixels(h * w * 3);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(i * 7 % 251);
  {
    File file = File::Create(path);
    file.WriteImage("img", {h, w, 3}, pixels);
    file.Close();
  }
  const File file = File::Open(path, File::Access::kReadOnly);
  const Dataset d = file.OpenDataset("img");
  EXPECT_EQ(d.Read<std::uint8_t>(), pixels);
  EXPECT_EQ(d.GetStringAttribute("CLASS"), "IMAGE");
  EXPECT_EQ(d.GetStringAttribute("IMAGE_SUBCLASS"), "IMAGE_TRUECOLOR");
  EXPECT_EQ(d.GetStringAttribute("INTERLACE_MODE"), "INTERLACE_PIXEL");
  EXPECT_FALSE(d.AttributeType("CLASS").is_variable_string);
  hid_t dcpl = H5Dget_create_plist(d.id());
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
  hsize_t chunk[3];
  ASSERT_EQ(H5Pget_chunk(dcpl, 3, chunk), 3);
  EXPECT_EQ(chunk[0], 256u);
  EXPECT_EQ(chunk[1], 256u);
  bool deflate = false, shuffle = false;
  for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
    unsigned flags;
    size_t n = 0;
    const H5Z_filter_t f = H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &n, nullptr, 0,
                                          nullptr, nullptr);
    deflate |= f == H5Z_FILTER_DEFLATE;
    shuffle |= f == H5Z_FILTER_SHUFFLE;
  }
  H5Pclose(dcpl);
  EXPECT_TRUE(deflate);
  EXPECT_TRUE(shuffle);
}

TEST(H5, ErrorsNameTheFileAndPath) {
  TempDir dir;
  const std::string path = dir.File("x.h5");
  {
    File file = File::Create(path);
    file.CreateGroup("a/b");
    file.Close();
  }
  EXPECT_THROW(File::Create(path), Error);  // never overwrites
  const File file = File::Open(path, File::Access::kReadOnly);
  try {
    file.OpenDataset("/a/b/c");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.h5:/a/b/c"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(file.IsGroup("/a/b"));
  EXPECT_FALSE(file.IsDataset("/a/b"));
  EXPECT_FALSE(file.Exists("/a/b/c/d"));
  EXPECT_THROW(file.GetStringAttribute("missing"), Error);
  EXPECT_THROW(File::Open(dir.File("none.h5"), File::Access::kReadOnly), Error);
}

TEST(H5, ListsDatasetsRecursivelyInPathOrder) {
  TempDir dir;
  const std::string path = dir.File("l.h5");
  {
    File file = File::Create(path);
    file.Write<double>("b/y", {1}, {1.0}, "1");
    file.Write<double>("a/z", {1}, {1.0}, "1");
    file.Write<double>("a/c/x", {1}, {1.0}, "1");
    file.Close();
  }
  const File file = File::Open(path, File::Access::kReadOnly);
  EXPECT_EQ(file.DatasetPathsRecursive(),
            (std::vector<std::string>{"/a/c/x", "/a/z", "/b/y"}));
  EXPECT_EQ(file.OpenGroup("a").DatasetPathsRecursive(),
            (std::vector<std::string>{"/a/c/x", "/a/z"}));
  EXPECT_EQ(file.GroupPathsRecursive(), (std::vector<std::string>{"/a", "/a/c", "/b"}));
}

}  // namespace
}  // namespace brushlab::h5
