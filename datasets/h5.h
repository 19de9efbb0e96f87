#pragma once

// A small RAII layer over the HDF5 C API (with the hdf5_hl helpers).
//
// Conventions every brushlab file follows, enforced here so that callers
// cannot get them wrong:
// - strings are variable-length UTF-8 (h5py reads attributes as `str`, and
//   string datasets with `.asstr()`);
// - arrays are row-major, as numpy sees them: the caller passes a flat buffer
//   in C order and its shape;
// - every numeric dataset gets a `units` attribute (for a table, one entry
//   per field, in field order);
// - failures throw brushlab::Error naming the file and the HDF5 path, with
//   the innermost HDF5 message. The HDF5 library never prints.
//
// The header does not include hdf5.h: identifiers are int64_t (hid_t).

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace brushlab::h5 {

using Shape = std::vector<std::uint64_t>;
using Hid = std::int64_t;

// Owns one HDF5 identifier and closes it with the matching H5xclose.
class Id {
 public:
  enum class Kind { kFile, kGroup, kDataset, kAttribute, kDatatype, kDataspace, kPropertyList };

  Id() = default;
  Id(Hid id, Kind kind) : id_(id), kind_(kind) {}
  ~Id() { Reset(); }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& other) noexcept : id_(other.id_), kind_(other.kind_) { other.id_ = -1; }
  Id& operator=(Id&& other) noexcept;

  Hid get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();
  // Gives up ownership without closing.
  Hid Release() {
    const Hid id = id_;
    id_ = -1;
    return id;
  }

 private:
  Hid id_ = -1;
  Kind kind_ = Kind::kGroup;
};

// Element types of numeric arrays.
enum class ElementType { kFloat64, kFloat32, kInt8, kUInt8, kInt32, kUInt32, kInt64, kUInt64 };
std::string ElementTypeToString(ElementType type);

// How a dataset is laid out on disk.
struct StorageOptions {
  // Chunk shape; empty = contiguous storage.
  Shape chunk;
  // gzip level 0..9; 0 = no compression. Needs a chunk shape.
  int deflate_level = 0;
  // Byte shuffle before compression (helps images and integers).
  bool shuffle = false;
};

// The type of a dataset or attribute as a validator needs to see it.
struct TypeInfo {
  enum class Class { kFloat, kInteger, kString, kCompound, kEnum, kOther };
  Class type_class = Class::kOther;
  // Bytes per element (for a variable-length string, the pointer size).
  std::size_t size = 0;
  bool is_signed = false;
  bool is_variable_string = false;
  bool is_utf8 = false;
  // For compounds: the field names, in order, and each field's type.
  std::vector<std::string> field_names;
  std::vector<TypeInfo> field_types;

  std::string ToString() const;
};

// A compound table: named columns of equal length. One HDF5 compound dataset,
// one row per record.
struct Column {
  using Values = std::variant<std::vector<double>, std::vector<std::int32_t>,
                              std::vector<std::int64_t>, std::vector<std::string>>;
  std::string name;
  Values values;
  // Unit of the field ("mm", "deg", "1" for a count or an index, "" for text).
  std::string units;

  std::size_t size() const;
};

class Table {
 public:
  Table& Add(std::string name, std::vector<double> values, std::string units);
  Table& Add(std::string name, std::vector<std::int32_t> values, std::string units);
  Table& Add(std::string name, std::vector<std::int64_t> values, std::string units);
  Table& Add(std::string name, std::vector<std::string> values);

  std::size_t rows() const { return columns_.empty() ? 0 : columns_.front().size(); }
  const std::vector<Column>& columns() const { return columns_; }
  bool Has(const std::string& name) const;
  const Column& Get(const std::string& name) const;
  const std::vector<double>& Doubles(const std::string& name) const;
  const std::vector<std::int32_t>& Int32s(const std::string& name) const;
  const std::vector<std::int64_t>& Int64s(const std::string& name) const;
  const std::vector<std::string>& Strings(const std::string& name) const;

 private:
  std::vector<Column> columns_;
};

class Dataset;
class Group;

// Something that carries attributes: a group, a file's root or a dataset.
class Object {
 public:
  Hid id() const { return id_.get(); }
  // The object's HDF5 path ("/plan/strokes").
  std::string path() const;
  // The name of the file the object lives in.
  std::string file_name() const;

  bool HasAttribute(const std::string& name) const;
  std::vector<std::string> AttributeNames() const;
  void SetAttribute(const std::string& name, const std::string& value) const;
  void SetAttribute(const std::string& name, const char* value) const {
    SetAttribute(name, std::string(value));
  }
  void SetAttribute(const std::string& name, double value) const;
  void SetAttribute(const std::string& name, std::int64_t value) const;
  void SetAttribute(const std::string& name, int value) const {
    SetAttribute(name, static_cast<std::int64_t>(value));
  }
  void SetAttribute(const std::string& name, const std::vector<double>& values) const;
  void SetAttribute(const std::string& name, const std::vector<std::string>& values) const;
  // Fixed-length ASCII, for the attributes of the HDF5 image specification
  // (CLASS=IMAGE, ...), which viewers expect in that form.
  void SetFixedStringAttribute(const std::string& name, const std::string& value) const;
  void DeleteAttribute(const std::string& name) const;

  TypeInfo AttributeType(const std::string& name) const;
  Shape AttributeShape(const std::string& name) const;
  std::string GetStringAttribute(const std::string& name) const;
  std::vector<std::string> GetStringsAttribute(const std::string& name) const;
  double GetDoubleAttribute(const std::string& name) const;
  std::int64_t GetIntAttribute(const std::string& name) const;
  std::vector<double> GetDoublesAttribute(const std::string& name) const;

  // "file.h5:/plan/strokes", for messages.
  std::string Where() const;

 protected:
  Object() = default;
  explicit Object(Id id) : id_(std::move(id)) {}
  Id id_;
};

class Dataset : public Object {
 public:
  Dataset() = default;
  explicit Dataset(Id id) : Object(std::move(id)) {}

  Shape shape() const;
  std::uint64_t num_elements() const;
  TypeInfo type() const;

  // Reads a numeric dataset of any shape, converted to T, in C order.
  template <typename T>
  std::vector<T> Read() const;
  std::vector<std::string> ReadStrings() const;
  Table ReadTable() const;
  // One field of a compound table, converted to T.
  std::vector<double> ReadDoubleField(const std::string& field) const;
  std::vector<std::int64_t> ReadIntField(const std::string& field) const;
  std::vector<std::string> ReadStringField(const std::string& field) const;
  // Raw stored bytes of a numeric or fixed-size dataset, converted to the
  // native type of its stored type; for hashing.
  std::vector<unsigned char> ReadNativeBytes() const;
};

class Group : public Object {
 public:
  Group() = default;
  explicit Group(Id id) : Object(std::move(id)) {}

  // `path` is relative to this group (or absolute), components split by '/'.
  bool Exists(const std::string& path) const;
  bool IsGroup(const std::string& path) const;
  bool IsDataset(const std::string& path) const;
  // Creates the group and any missing parent groups.
  Group CreateGroup(const std::string& path) const;
  Group OpenGroup(const std::string& path) const;
  Group OpenOrCreateGroup(const std::string& path) const;
  Dataset OpenDataset(const std::string& path) const;
  // Removes a link (a dataset or a whole group). The space is reused later.
  void Remove(const std::string& path) const;
  // Names of the direct children, sorted.
  std::vector<std::string> Children() const;
  // Every dataset below this group, as absolute paths, sorted.
  std::vector<std::string> DatasetPathsRecursive() const;
  // Every group below this group, as absolute paths, sorted.
  std::vector<std::string> GroupPathsRecursive() const;

  template <typename T>
  Dataset Write(const std::string& name, const Shape& shape, const std::vector<T>& values,
                const std::string& units, const StorageOptions& storage = {}) const;
  Dataset WriteStrings(const std::string& name, const std::vector<std::string>& values) const;
  Dataset WriteTable(const std::string& name, const Table& table) const;
  // An 8-bit image as the HDF5 image specification has it (CLASS=IMAGE):
  // shape (height, width) grayscale or (height, width, 3) RGB, chunked in
  // tiles, shuffled and deflated.
  Dataset WriteImage(const std::string& name, const Shape& shape,
                     const std::vector<std::uint8_t>& pixels, int tile = 256) const;
};

class File : public Group {
 public:
  enum class Access { kReadOnly, kReadWrite };
  File() = default;

  // Creates a new file; fails if it exists.
  static File Create(const std::string& path);
  static File Open(const std::string& path, Access access);
  // True if `path` names a readable file with an HDF5 signature.
  static bool IsHdf5(const std::string& path);

  // Flushes and closes; throws if HDF5 reports a failure (a full disk shows
  // up here). The destructor closes quietly.
  void Close();

 private:
  explicit File(Id id) : Group(std::move(id)) {}
};

}  // namespace brushlab::h5
