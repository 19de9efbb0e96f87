// The header every brushlab file carries, on files made with the HDF5 C API
// (no brushlab code) and read back with it.

#include "datasets/brushlab_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;

void SetStringAttribute(hid_t object, const char* name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attribute = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attribute, type, value.c_str());
  H5Aclose(attribute);
  H5Sclose(space);
  H5Tclose(type);
}

void SetIntAttribute(hid_t object, const char* name, std::int64_t value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attribute = H5Acreate2(object, name, H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attribute, H5T_NATIVE_INT64, &value);
  H5Aclose(attribute);
  H5Sclose(space);
}

std::string GetStringAttribute(const std::string& path, const char* name) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t attribute = H5Aopen(file, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(attribute);
  std::string value;
  if (H5Tis_variable_str(type) > 0) {
    char* text = nullptr;
    const hid_t memory = H5Tcopy(H5T_C_S1);
    H5Tset_size(memory, H5T_VARIABLE);
    H5Tset_cset(memory, H5Tget_cset(type));
    EXPECT_GE(H5Aread(attribute, memory, &text), 0) << name;
    value = text != nullptr ? text : "";
    H5free_memory(text);
    H5Tclose(memory);
  } else {
    std::vector<char> text(H5Tget_size(type) + 1, '\0');
    H5Aread(attribute, type, text.data());
    value = text.data();
  }
  H5Tclose(type);
  H5Aclose(attribute);
  H5Fclose(file);
  return value;
}

// A float64 dataset `name` of `values`, chunked and deflated when `chunk` > 0.
void WriteDoubles(hid_t group, const char* name, const std::vector<double>& values, hsize_t chunk) {
  const hsize_t size = values.size();
  const hid_t space = H5Screate_simple(1, &size, nullptr);
  const hid_t properties = H5Pcreate(H5P_DATASET_CREATE);
  if (chunk > 0) {
    H5Pset_chunk(properties, 1, &chunk);
    H5Pset_deflate(properties, 6);
  }
  const hid_t dataset = H5Dcreate2(group, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, properties, H5P_DEFAULT);
  H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(dataset);
  H5Pclose(properties);
  H5Sclose(space);
}

// A file with a brushlab header (`schema`, `schema_version`) and two
// datasets, /a and /g/b; `reversed` creates them in the other order,
// chunked and deflated, with an attribute more.
std::string MakeFile(const test::TempDir& dir, const std::string& name, const std::string& schema,
                     std::int64_t version, const std::vector<double>& b, bool reversed = false) {
  const std::string path = dir.File(name);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (!schema.empty()) SetStringAttribute(file, "schema", schema);
  if (version != 0) SetIntAttribute(file, "schema_version", version);
  const hid_t group = H5Gcreate2(file, "g", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const std::vector<double> a = {1.5, -2.0, 3.25};
  if (reversed) {
    WriteDoubles(group, "b", b, 4096);
    WriteDoubles(file, "a", a, 2);
    SetStringAttribute(group, "note", "a note is not content");
  } else {
    WriteDoubles(file, "a", a, 0);
    WriteDoubles(group, "b", b, 0);
  }
  H5Gclose(group);
  H5Fclose(file);
  return path;
}

TEST(CheckReadableHdf5, NamesWhatIsWrongWithThePath) {
  test::TempDir dir;
  const std::string good = MakeFile(dir, "good.h5", "brushlab.model", 1, {4, 5});
  EXPECT_NO_THROW(CheckReadableHdf5(good));
  EXPECT_THAT(ErrorOf([&] { CheckReadableHdf5(dir.File("none.h5")); }), HasSubstr("none.h5: no such file"));
  EXPECT_THAT(ErrorOf([&] { CheckReadableHdf5(dir.path().string()); }), HasSubstr("is a folder, not a file"));
  ASSERT_EQ(mkfifo(dir.File("pipe.h5").c_str(), 0600), 0);
  EXPECT_THAT(ErrorOf([&] { CheckReadableHdf5(dir.File("pipe.h5")); }),
              HasSubstr("pipe.h5: is a named pipe, not a regular file"));
  std::ofstream(dir.File("text.h5")) << "hello, not HDF5\n";
  EXPECT_THAT(ErrorOf([&] { CheckReadableHdf5(dir.File("text.h5")); }), HasSubstr("text.h5: not an HDF5 file"));
}

TEST(CheckReadableHdf5, FindsTheSignatureAfterAUserBlock) {
  test::TempDir dir;
  const std::string path = dir.File("user_block.h5");
  const hid_t properties = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_userblock(properties, 1024);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, properties, H5P_DEFAULT);
  H5Fclose(file);
  H5Pclose(properties);
  EXPECT_NO_THROW(CheckReadableHdf5(path));
}

TEST(OpenBrushlabFile, ChecksTheKindAndTheVersion) {
  test::TempDir dir;
  EXPECT_NO_THROW(OpenBrushlabFile(MakeFile(dir, "m.h5", "brushlab.model", 1, {1}), FileKind::kModel));
  EXPECT_THAT(ErrorOf([&] { OpenBrushlabFile(MakeFile(dir, "s.h5", "brushlab.session", 1, {1}), FileKind::kModel); }),
              HasSubstr("s.h5: is a brushlab.session file, expected brushlab.model"));
  const std::int64_t newer = kModelSchemaVersion + 1;
  EXPECT_THAT(ErrorOf([&] { OpenBrushlabFile(MakeFile(dir, "n.h5", "brushlab.model", newer, {1}), FileKind::kModel); }),
              HasSubstr("n.h5: written by a newer brushlab: schema_version " + std::to_string(newer) + " > " +
                        std::to_string(kModelSchemaVersion)));
  EXPECT_THAT(ErrorOf([&] { OpenBrushlabFile(MakeFile(dir, "z.h5", "brushlab.model", -1, {1}), FileKind::kModel); }),
              HasSubstr("z.h5:/: schema_version -1 is not valid"));
  EXPECT_THAT(ErrorOf([&] { OpenBrushlabFile(MakeFile(dir, "v.h5", "brushlab.model", 0, {1}), FileKind::kModel); }),
              HasSubstr("v.h5:/: missing root attribute 'schema_version'"));
  EXPECT_THAT(ErrorOf([&] { OpenBrushlabFile(MakeFile(dir, "o.h5", "other.tool", 1, {1}), FileKind::kModel); }),
              HasSubstr("o.h5: schema is 'other.tool', not a brushlab file"));
  EXPECT_THAT(ErrorOf([&] { OpenBrushlabFile(MakeFile(dir, "h.h5", "", 0, {1}), FileKind::kModel); }),
              HasSubstr("h.h5: no root attribute 'schema': not a brushlab file"));
}

TEST(RefuseToReplaceOtherKind, ReplacesOnlyAFileOfTheSameKind) {
  test::TempDir dir;
  const std::string model = MakeFile(dir, "m.h5", "brushlab.model", 1, {1});
  EXPECT_NO_THROW(RefuseToReplaceOtherKind(model, "brushlab.model"));
  EXPECT_THAT(ErrorOf([&] { RefuseToReplaceOtherKind(model, "brushlab.plan"); }),
              HasSubstr("m.h5: is a brushlab.model file; --force replaces only a brushlab.plan file"));
  std::ofstream(dir.File("notes.txt")) << "my notes\n";
  EXPECT_THAT(ErrorOf([&] { RefuseToReplaceOtherKind(dir.File("notes.txt"), "brushlab.plan"); }),
              HasSubstr("notes.txt: is not a brushlab file"));
}

TEST(ComputeContentHash, DependsOnTheDataAloneNotOnLayoutOrAttributes) {
  test::TempDir dir;
  std::vector<double> b(300'000);  // 2.4 MB: hashed in several pieces
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = 0.25 * static_cast<double>(i % 977);
  const auto hash = [](const std::string& path) {
    return ComputeContentHash(h5::File::Open(path, h5::File::Access::kReadOnly));
  };
  const std::string plain = hash(MakeFile(dir, "1.h5", "brushlab.model", 1, b));
  EXPECT_EQ(plain.size(), 64u);
  EXPECT_EQ(hash(MakeFile(dir, "2.h5", "brushlab.session", 1, b, /*reversed=*/true)), plain);
  std::vector<double> changed = b;
  changed[250'000] += 1e-12;
  EXPECT_NE(hash(MakeFile(dir, "3.h5", "brushlab.model", 1, changed)), plain);
  std::vector<double> shorter(b.begin(), b.end() - 1);
  EXPECT_NE(hash(MakeFile(dir, "4.h5", "brushlab.model", 1, shorter)), plain);
}

TEST(StampHeader, WritesTheHeaderOtherToolsRead) {
  test::TempDir dir;
  const std::string path = MakeFile(dir, "p.h5", "", 0, {7, 8, 9});
  std::string hash;
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    hash = StampHeader(file, FileKind::kPlan);
    file.Close();
  }
  EXPECT_EQ(GetStringAttribute(path, "schema"), "brushlab.plan");
  EXPECT_EQ(GetStringAttribute(path, "content_sha256"), hash);
  EXPECT_THAT(GetStringAttribute(path, "software_version"), HasSubstr("brushlab "));
  const std::string created = GetStringAttribute(path, "created_utc");
  EXPECT_EQ(GetStringAttribute(path, "modified_utc"), created);
  // The stamped file holds the same data: the hash is that of a copy
  // without any header.
  EXPECT_EQ(hash, ComputeContentHash(h5::File::Open(MakeFile(dir, "q.h5", "", 0, {7, 8, 9}),
                                                    h5::File::Access::kReadOnly)));
  EXPECT_EQ(OpenBrushlabFile(path, FileKind::kPlan).GetIntAttribute("schema_version"), kPlanSchemaVersion);
}

}  // namespace
}  // namespace brushlab
