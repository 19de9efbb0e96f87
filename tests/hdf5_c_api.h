#pragma once

// What a file holds, read (and tables written) through the HDF5 C API alone,
// with no brushlab code: the independent side of the tests that check files
// against the names, types and units docs/schema.md documents. Each call
// opens and closes the file; a failure of the C API throws
// std::runtime_error naming the file, the object and what failed.

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace brushlab::test::c_api {

// Whether the link `object` (a group or a dataset, by its full path, every
// group on the way existing) is in the file.
bool Exists(const std::string& path, const std::string& object);

// A whole dataset as float64 (HDF5 converts any stored numeric type); its
// shape in `shape` when given.
std::vector<double> ReadDoubles(const std::string& path, const std::string& dataset,
                                std::vector<std::uint64_t>* shape = nullptr);

// One field of a compound dataset, converted by HDF5 to float64, int64 or a
// UTF-8 string.
std::vector<double> ReadDoubleField(const std::string& path, const std::string& dataset,
                                    const std::string& field);
std::vector<std::int64_t> ReadIntField(const std::string& path, const std::string& dataset,
                                       const std::string& field);
std::vector<std::string> ReadStringField(const std::string& path, const std::string& dataset,
                                         const std::string& field);

// A compound dataset's fields, in stored order, and the HDF5 class of each
// ("integer", "float", "string", or "other") with its stored size in bytes.
struct StoredField {
  std::string name;
  std::string type_class;
  std::size_t size = 0;
};
std::vector<StoredField> Fields(const std::string& path, const std::string& dataset);

// An attribute of `object` (a group or a dataset, "/" for the root):
// string (fixed or variable length), integer, float64, or a list of
// strings (as the per-field `units` of a table).
std::string StringAttribute(const std::string& path, const std::string& object,
                            const std::string& name);
std::int64_t IntAttribute(const std::string& path, const std::string& object,
                          const std::string& name);
double DoubleAttribute(const std::string& path, const std::string& object,
                       const std::string& name);
std::vector<std::string> StringsAttribute(const std::string& path, const std::string& object,
                                          const std::string& name);

// One column of a compound table to write: float64, int32, int64 or
// variable-length UTF-8 strings.
struct CompoundColumn {
  std::string name;
  std::variant<std::vector<double>, std::vector<std::int32_t>, std::vector<std::int64_t>,
               std::vector<std::string>>
      values;
};

// Creates the file at `path` if it does not exist and writes the 1-D
// compound dataset `dataset` (its parent groups created) of `columns`, all of
// the same length, packed in the given order, as another tool would.
void WriteCompound(const std::string& path, const std::string& dataset,
                   const std::vector<CompoundColumn>& columns);

}  // namespace brushlab::test::c_api
