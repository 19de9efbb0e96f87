#include "datasets/deflated_chunks.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <random>
#include <vector>

#include "datasets/h5.h"
#include "tests/test_support.h"

namespace brushlab::h5 {
namespace {

using ::brushlab::test::TempDir;

// A dataset created through HDF5 with its own filter pipeline.
hid_t CreateDeflated(hid_t file, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                     const std::vector<hsize_t>& chunk, bool shuffle) {
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  if (shuffle) H5Pset_shuffle(dcpl);
  H5Pset_deflate(dcpl, 1);
  const hid_t dataset = H5Dcreate2(file, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  H5Sclose(space);
  return dataset;
}

template <typename T>
std::vector<T> Pattern(std::size_t n, bool noise) {
  std::mt19937 random(7);
  std::vector<T> values(n);
  for (std::size_t i = 0; i < n; ++i) {
    values[i] = noise ? static_cast<T>(random()) : static_cast<T>((i * 7) % 251);
  }
  return values;
}

// Edge chunks (sizes no multiple of the chunk), three dimensions, elements
// wider than a byte (shuffled), noise that deflate cannot shrink.
struct Case {
  std::vector<hsize_t> dims, chunk;
  bool shuffle;
  bool noise;
};

// Per case: as many bytes and doubles as its dataset holds, and a folder
// for the file.
class DeflatedChunksTest : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    for (hsize_t d : c.dims) n *= d;
    bytes = Pattern<std::uint8_t>(n, c.noise);
    doubles = Pattern<double>(n, c.noise);
  }

  const Case c = GetParam();
  std::size_t n = 1;
  std::vector<std::uint8_t> bytes;
  std::vector<double> doubles;
  TempDir dir;
};

TEST_P(DeflatedChunksTest, WrittenChunksReadThroughHdf5) {
  const hid_t file = H5Fcreate(dir.File("a.h5").c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  for (const auto& [name, type, data] :
       {std::tuple{"bytes", H5T_NATIVE_UINT8, static_cast<const void*>(bytes.data())},
        std::tuple{"doubles", H5T_NATIVE_DOUBLE, static_cast<const void*>(doubles.data())}}) {
    const hid_t dataset = CreateDeflated(file, name, type, c.dims, c.chunk, c.shuffle);
    const auto layout = FindDeflatedChunkLayout(dataset, type);
    ASSERT_TRUE(layout.has_value());
    WriteDeflatedChunks(dataset, *layout, 1, data, name);
    H5Dclose(dataset);
  }
  H5Fclose(file);

  const hid_t reopened = H5Fopen(dir.File("a.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  std::vector<std::uint8_t> read_bytes(n);
  std::vector<double> read_doubles(n);
  const hid_t b = H5Dopen2(reopened, "bytes", H5P_DEFAULT);
  ASSERT_GE(H5Dread(b, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, read_bytes.data()), 0);
  const hid_t d = H5Dopen2(reopened, "doubles", H5P_DEFAULT);
  ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, read_doubles.data()), 0);
  H5Dclose(b);
  H5Dclose(d);
  H5Fclose(reopened);
  EXPECT_EQ(read_bytes, bytes);
  EXPECT_EQ(read_doubles, doubles);
}

TEST_P(DeflatedChunksTest, ReadsChunksHdf5Wrote) {
  const hid_t file = H5Fcreate(dir.File("a.h5").c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t b = CreateDeflated(file, "bytes", H5T_NATIVE_UINT8, c.dims, c.chunk, c.shuffle);
  ASSERT_GE(H5Dwrite(b, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), 0);
  const hid_t d = CreateDeflated(file, "doubles", H5T_NATIVE_DOUBLE, c.dims, c.chunk, c.shuffle);
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, doubles.data()), 0);

  std::vector<std::uint8_t> read_bytes(n);
  std::vector<double> read_doubles(n);
  const auto byte_layout = FindDeflatedChunkLayout(b, H5T_NATIVE_UINT8);
  const auto double_layout = FindDeflatedChunkLayout(d, H5T_NATIVE_DOUBLE);
  ASSERT_TRUE(byte_layout.has_value() && double_layout.has_value());
  EXPECT_TRUE(ReadDeflatedChunks(b, *byte_layout, read_bytes.data(), "bytes"));
  EXPECT_TRUE(ReadDeflatedChunks(d, *double_layout, read_doubles.data(), "doubles"));
  // Another memory type: HDF5 converts, this reader does not.
  EXPECT_FALSE(FindDeflatedChunkLayout(d, H5T_NATIVE_FLOAT).has_value());
  H5Dclose(b);
  H5Dclose(d);
  H5Fclose(file);
  EXPECT_EQ(read_bytes, bytes);
  EXPECT_EQ(read_doubles, doubles);
}

INSTANTIATE_TEST_SUITE_P(
    Layouts, DeflatedChunksTest,
    ::testing::Values(Case{{300, 517}, {256, 256}, true, false},
                      Case{{300, 517}, {256, 256}, true, true},
                      Case{{70, 90, 3}, {32, 32, 3}, true, false},
                      Case{{1000}, {64}, false, false},
                      Case{{1000}, {64}, false, true}));

TEST(DeflatedChunks, OnlyDeflatedChunkedDatasets) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the unstored chunk fails quietly
  TempDir dir;
  const hid_t file = H5Fcreate(dir.File("a.h5").c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[1] = {100};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t contiguous =
      H5Dcreate2(file, "contiguous", H5T_NATIVE_UINT8, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_FALSE(FindDeflatedChunkLayout(contiguous, H5T_NATIVE_UINT8).has_value());
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  const hsize_t chunk[1] = {10};
  H5Pset_chunk(dcpl, 1, chunk);
  const hid_t plain =
      H5Dcreate2(file, "chunked", H5T_NATIVE_UINT8, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  EXPECT_FALSE(FindDeflatedChunkLayout(plain, H5T_NATIVE_UINT8).has_value());
  // Not every chunk written: the fill value stands for the others, which
  // HDF5 reads.
  H5Pset_deflate(dcpl, 1);
  const hid_t sparse =
      H5Dcreate2(file, "sparse", H5T_NATIVE_UINT8, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  const auto layout = FindDeflatedChunkLayout(sparse, H5T_NATIVE_UINT8);
  ASSERT_TRUE(layout.has_value());
  std::vector<std::uint8_t> out(100);
  EXPECT_FALSE(ReadDeflatedChunks(sparse, *layout, out.data(), "sparse"));
  for (hid_t id : {contiguous, plain, sparse}) H5Dclose(id);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(file);
}

}  // namespace
}  // namespace brushlab::h5
