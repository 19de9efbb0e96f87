#include "tests/hdf5_c_api.h"

#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <type_traits>

namespace brushlab::test::c_api {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& object, const std::string& what) {
  throw std::runtime_error(path + ": " + object + ": " + what);
}

// An open HDF5 identifier, closed by `close` at the end of its scope.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(Id&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id& operator=(Id&&) = delete;
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

Id OpenFile(const std::string& path) {
  Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) Fail(path, "/", "H5Fopen failed");
  return file;
}

Id OpenDataset(hid_t file, const std::string& path, const std::string& dataset) {
  Id d(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) Fail(path, dataset, "H5Dopen2 failed");
  return d;
}

std::size_t NumElements(hid_t dataset) {
  Id space(H5Dget_space(dataset), H5Sclose);
  return static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
}

Id Utf8String() {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return type;
}

// `field` of the compound `dataset`, read as `member` (a native numeric type).
template <typename T>
std::vector<T> ReadNumericField(const std::string& path, const std::string& dataset,
                                const std::string& field, hid_t member) {
  const Id file = OpenFile(path);
  const Id d = OpenDataset(file, path, dataset);
  const Id type(H5Tcreate(H5T_COMPOUND, sizeof(T)), H5Tclose);
  H5Tinsert(type, field.c_str(), 0, member);
  std::vector<T> values(NumElements(d));
  if (H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    Fail(path, dataset, "H5Dread of the field '" + field + "' failed");
  }
  return values;
}

// The strings of a string-typed object read as `stored`: variable-length
// (read as UTF-8 char*) or fixed-length, `n` of them.
template <typename Read>
std::vector<std::string> ReadStrings(hid_t stored, std::size_t n, Read read) {
  std::vector<std::string> out;
  if (H5Tis_variable_str(stored) > 0) {
    std::vector<char*> text(n, nullptr);
    Id memory(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memory, H5T_VARIABLE);
    H5Tset_cset(memory, H5Tget_cset(stored));
    if (!read(memory, text.data())) return {};
    for (char* t : text) {
      out.push_back(t != nullptr ? t : "");
      H5free_memory(t);
    }
  } else {
    const std::size_t size = H5Tget_size(stored);
    std::vector<char> buffer(size * n + 1, '\0');
    if (!read(stored, buffer.data())) return {};
    for (std::size_t i = 0; i < n; ++i) {
      out.push_back(std::string(buffer.data() + i * size, strnlen(buffer.data() + i * size, size)));
    }
  }
  return out;
}

std::string ClassName(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "float";
    case H5T_STRING:
      return "string";
    default:
      return "other";
  }
}

Id OpenAttribute(hid_t file, const std::string& path, const std::string& object,
                 const std::string& name) {
  Id a(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) Fail(path, object, "no attribute '" + name + "'");
  return a;
}

template <typename T>
T NumericAttribute(const std::string& path, const std::string& object, const std::string& name,
                   hid_t memory) {
  const Id file = OpenFile(path);
  const Id a = OpenAttribute(file, path, object, name);
  T value{};
  if (H5Aread(a, memory, &value) < 0) Fail(path, object, "H5Aread of '" + name + "' failed");
  return value;
}

}  // namespace

bool Exists(const std::string& path, const std::string& object) {
  const Id file = OpenFile(path);
  const htri_t exists = H5Lexists(file, object.c_str(), H5P_DEFAULT);
  if (exists < 0) Fail(path, object, "H5Lexists failed");
  return exists > 0;
}

std::vector<double> ReadDoubles(const std::string& path, const std::string& dataset,
                                std::vector<std::uint64_t>* shape) {
  const Id file = OpenFile(path);
  const Id d = OpenDataset(file, path, dataset);
  if (shape != nullptr) {
    const Id space(H5Dget_space(d), H5Sclose);
    std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    shape->assign(dims.begin(), dims.end());
  }
  std::vector<double> values(NumElements(d));
  if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    Fail(path, dataset, "H5Dread as float64 failed");
  }
  return values;
}

std::vector<double> ReadDoubleField(const std::string& path, const std::string& dataset,
                                    const std::string& field) {
  return ReadNumericField<double>(path, dataset, field, H5T_NATIVE_DOUBLE);
}

std::vector<std::int64_t> ReadIntField(const std::string& path, const std::string& dataset,
                                       const std::string& field) {
  return ReadNumericField<std::int64_t>(path, dataset, field, H5T_NATIVE_INT64);
}

std::vector<std::string> ReadStringField(const std::string& path, const std::string& dataset,
                                         const std::string& field) {
  const Id file = OpenFile(path);
  const Id d = OpenDataset(file, path, dataset);
  const Id stored(H5Dget_type(d), H5Tclose);
  const int index = H5Tget_member_index(stored, field.c_str());
  if (index < 0) Fail(path, dataset, "no field '" + field + "'");
  const Id stored_member(H5Tget_member_type(stored, static_cast<unsigned>(index)), H5Tclose);
  const std::size_t n = NumElements(d);
  std::vector<std::string> out = ReadStrings(stored_member, n, [&](hid_t member, void* buffer) {
    const Id type(H5Tcreate(H5T_COMPOUND, H5Tget_size(member)), H5Tclose);
    H5Tinsert(type, field.c_str(), 0, member);
    if (H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer) < 0) {
      Fail(path, dataset, "H5Dread of the field '" + field + "' failed");
    }
    return true;
  });
  return out;
}

std::vector<StoredField> Fields(const std::string& path, const std::string& dataset) {
  const Id file = OpenFile(path);
  const Id d = OpenDataset(file, path, dataset);
  const Id type(H5Dget_type(d), H5Tclose);
  if (H5Tget_class(type) != H5T_COMPOUND) Fail(path, dataset, "not a compound dataset");
  std::vector<StoredField> fields;
  for (int i = 0; i < H5Tget_nmembers(type); ++i) {
    char* name = H5Tget_member_name(type, static_cast<unsigned>(i));
    const Id member(H5Tget_member_type(type, static_cast<unsigned>(i)), H5Tclose);
    fields.push_back({name, ClassName(member), H5Tget_size(member)});
    H5free_memory(name);
  }
  return fields;
}

std::string StringAttribute(const std::string& path, const std::string& object,
                            const std::string& name) {
  const Id file = OpenFile(path);
  const Id a = OpenAttribute(file, path, object, name);
  const Id stored(H5Aget_type(a), H5Tclose);
  const std::vector<std::string> text = ReadStrings(stored, 1, [&](hid_t memory, void* buffer) {
    if (H5Aread(a, memory, buffer) < 0) Fail(path, object, "H5Aread of '" + name + "' failed");
    return true;
  });
  return text.at(0);
}

std::vector<std::string> StringsAttribute(const std::string& path, const std::string& object,
                                          const std::string& name) {
  const Id file = OpenFile(path);
  const Id a = OpenAttribute(file, path, object, name);
  const Id stored(H5Aget_type(a), H5Tclose);
  const Id space(H5Aget_space(a), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  return ReadStrings(stored, n, [&](hid_t memory, void* buffer) {
    if (H5Aread(a, memory, buffer) < 0) Fail(path, object, "H5Aread of '" + name + "' failed");
    return true;
  });
}

std::int64_t IntAttribute(const std::string& path, const std::string& object,
                          const std::string& name) {
  return NumericAttribute<std::int64_t>(path, object, name, H5T_NATIVE_INT64);
}

double DoubleAttribute(const std::string& path, const std::string& object,
                       const std::string& name) {
  return NumericAttribute<double>(path, object, name, H5T_NATIVE_DOUBLE);
}

void WriteCompound(const std::string& path, const std::string& dataset,
                   const std::vector<CompoundColumn>& columns) {
  if (columns.empty()) Fail(path, dataset, "no columns to write");
  const std::size_t rows = std::visit([](const auto& v) { return v.size(); }, columns[0].values);
  const Id string = Utf8String();
  std::size_t row_bytes = 0;
  std::vector<std::size_t> offsets;
  for (const CompoundColumn& c : columns) {
    offsets.push_back(row_bytes);
    row_bytes += std::visit(
        [&](const auto& v) -> std::size_t {
          if (v.size() != rows) Fail(path, dataset, "the column '" + c.name + "' has another length");
          using T = typename std::decay_t<decltype(v)>::value_type;
          return std::is_same_v<T, std::string> ? sizeof(const char*) : sizeof(T);
        },
        c.values);
  }
  const Id type(H5Tcreate(H5T_COMPOUND, row_bytes), H5Tclose);
  std::vector<unsigned char> buffer(row_bytes * rows);
  for (std::size_t k = 0; k < columns.size(); ++k) {
    std::visit(
        [&](const auto& v) {
          using T = typename std::decay_t<decltype(v)>::value_type;
          hid_t member = H5T_NATIVE_DOUBLE;
          if constexpr (std::is_same_v<T, std::int32_t>) member = H5T_NATIVE_INT32;
          if constexpr (std::is_same_v<T, std::int64_t>) member = H5T_NATIVE_INT64;
          if constexpr (std::is_same_v<T, std::string>) member = string;
          H5Tinsert(type, columns[k].name.c_str(), offsets[k], member);
          for (std::size_t i = 0; i < rows; ++i) {
            unsigned char* at = buffer.data() + i * row_bytes + offsets[k];
            if constexpr (std::is_same_v<T, std::string>) {
              const char* text = v[i].c_str();
              std::memcpy(at, &text, sizeof(text));
            } else {
              std::memcpy(at, &v[i], sizeof(T));
            }
          }
        },
        columns[k].values);
  }
  const Id file(std::filesystem::exists(path)
                    ? H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)
                    : H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT),
                H5Fclose);
  if (!file.ok()) Fail(path, "/", "cannot open the file for writing");
  const hsize_t dims[1] = {rows};
  const Id space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  const Id links(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(links, 1);
  const Id d(H5Dcreate2(file, dataset.c_str(), type, space, links, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
  if (!d.ok()) Fail(path, dataset, "H5Dcreate2 failed");
  if (H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0) {
    Fail(path, dataset, "H5Dwrite failed");
  }
}

}  // namespace brushlab::test::c_api
