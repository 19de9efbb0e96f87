#include "datasets/h5.h"
#include "datasets/hdf5_exit.h"

#include <hdf5.h>
#include <hdf5_hl.h>

#include <algorithm>
#include <cstring>
#include <sstream>

#include "datasets/deflated_chunks.h"
#include "datasets/error.h"
#include "datasets/huge_pages.h"

namespace brushlab::h5 {
namespace {

// Library code never prints: HDF5's automatic error printing is switched off
// once per thread (the thread-safe library keeps an error stack, and its
// printing, per thread: switched off once for the process, a file opened on
// a second thread printed HDF5's whole stack), and the innermost message of
// its error stack goes into our errors.
void SilenceHdf5() {
  thread_local bool silenced = false;
  if (silenced) return;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  silenced = true;
}

herr_t InnermostMessage(unsigned n, const H5E_error2_t* error, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && error->desc != nullptr) *out = error->desc;
  return 0;
}

// One line: HDF5's low-level messages carry newlines (its time stamps).
std::string Hdf5Message() {
  std::string message;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, InnermostMessage, &message);
  H5Eclear2(H5E_DEFAULT);
  std::string line;
  for (char c : message) {
    if (c == '\n' || c == '\r') {
      if (!line.empty() && line.back() != ' ') line += ' ';
    } else {
      line += c;
    }
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line;
}

[[noreturn]] void Fail(const std::string& what) {
  const std::string detail = Hdf5Message();
  throw Error(detail.empty() ? what : what + ": " + detail);
}

Id Check(hid_t id, Id::Kind kind, const std::string& what) {
  if (id < 0) Fail(what);
  return Id(id, kind);
}

void Check(herr_t status, const std::string& what) {
  if (status < 0) Fail(what);
}

Id Copy(hid_t type) { return Check(H5Tcopy(type), Id::Kind::kDatatype, "cannot copy a type"); }

Id Utf8StringType() {
  Id type = Copy(H5T_C_S1);
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "cannot make a string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "cannot make a string type");
  return type;
}

Id SimpleSpace(const Shape& shape) {
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  return Check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               Id::Kind::kDataspace, "cannot make a dataspace");
}

Id ScalarSpace() {
  return Check(H5Screate(H5S_SCALAR), Id::Kind::kDataspace, "cannot make a dataspace");
}

Shape SpaceShape(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) Fail("cannot read a dataspace");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return Shape(dims.begin(), dims.end());
}

std::uint64_t NumElements(const Shape& shape) {
  std::uint64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

template <typename T>
hid_t NativeType();
template <> hid_t NativeType<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t NativeType<float>() { return H5T_NATIVE_FLOAT; }
template <> hid_t NativeType<std::int8_t>() { return H5T_NATIVE_INT8; }
template <> hid_t NativeType<std::uint8_t>() { return H5T_NATIVE_UINT8; }
template <> hid_t NativeType<std::int32_t>() { return H5T_NATIVE_INT32; }
template <> hid_t NativeType<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <> hid_t NativeType<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t NativeType<std::uint64_t>() { return H5T_NATIVE_UINT64; }

TypeInfo DescribeType(hid_t type) {
  TypeInfo info;
  info.size = H5Tget_size(type);
  switch (H5Tget_class(type)) {
    case H5T_FLOAT:
      info.type_class = TypeInfo::Class::kFloat;
      info.is_signed = true;
      break;
    case H5T_INTEGER:
      info.type_class = TypeInfo::Class::kInteger;
      info.is_signed = H5Tget_sign(type) == H5T_SGN_2;
      break;
    case H5T_STRING:
      info.type_class = TypeInfo::Class::kString;
      info.is_variable_string = H5Tis_variable_str(type) > 0;
      info.is_utf8 = H5Tget_cset(type) == H5T_CSET_UTF8;
      break;
    case H5T_ENUM:
      info.type_class = TypeInfo::Class::kEnum;
      break;
    case H5T_COMPOUND: {
      info.type_class = TypeInfo::Class::kCompound;
      const int n = H5Tget_nmembers(type);
      for (int i = 0; i < n; ++i) {
        char* name = H5Tget_member_name(type, static_cast<unsigned>(i));
        info.field_names.emplace_back(name != nullptr ? name : "");
        H5free_memory(name);
        Id member(H5Tget_member_type(type, static_cast<unsigned>(i)), Id::Kind::kDatatype);
        info.field_types.push_back(DescribeType(member.get()));
      }
      break;
    }
    default:
      info.type_class = TypeInfo::Class::kOther;
  }
  return info;
}

// Splits "a/b/c" (or "/a/b") into components.
std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  for (char c : path) {
    if (c == '/') {
      if (!part.empty()) parts.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  if (!part.empty()) parts.push_back(part);
  return parts;
}

std::string ObjectName(hid_t id) {
  const ssize_t n = H5Iget_name(id, nullptr, 0);
  if (n <= 0) return "?";
  std::string name(static_cast<std::size_t>(n) + 1, '\0');
  H5Iget_name(id, name.data(), name.size());
  name.resize(static_cast<std::size_t>(n));
  return name;
}

std::string JoinPath(const std::string& base, const std::string& name) {
  if (!name.empty() && name.front() == '/') return name;
  if (base == "/" || base.empty()) return "/" + name;
  return base + "/" + name;
}

Id OpenAttribute(const Object& object, const std::string& name) {
  return Check(H5Aopen(object.id(), name.c_str(), H5P_DEFAULT), Id::Kind::kAttribute,
               "cannot open attribute '" + name + "' of " + object.Where());
}

// Replaces an attribute: HDF5 cannot change the type or shape of one in place.
Id CreateAttribute(const Object& object, const std::string& name, hid_t type, hid_t space) {
  if (H5Aexists(object.id(), name.c_str()) > 0) {
    Check(H5Adelete(object.id(), name.c_str()),
          "cannot replace attribute '" + name + "' of " + object.Where());
  }
  return Check(H5Acreate2(object.id(), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
               Id::Kind::kAttribute, "cannot write attribute '" + name + "' of " + object.Where());
}

// Reads variable-length strings from a dataset or an attribute, freeing
// HDF5's copies.
std::vector<std::string> CollectStrings(std::vector<char*>& raw) {
  std::vector<std::string> out;
  out.reserve(raw.size());
  for (char* s : raw) {
    out.emplace_back(s != nullptr ? s : "");
    H5free_memory(s);
  }
  return out;
}

// Element count of an attribute.
std::uint64_t AttributeElements(hid_t attribute) {
  Id space(H5Aget_space(attribute), Id::Kind::kDataspace);
  return static_cast<std::uint64_t>(H5Sget_simple_extent_npoints(space.get()));
}

std::vector<std::string> ReadStringsFrom(hid_t object, bool is_attribute, std::uint64_t n,
                                         hid_t stored_type, const std::string& where) {
  TypeInfo info = DescribeType(stored_type);
  if (info.type_class != TypeInfo::Class::kString) throw Error(where + ": is not a string");
  if (info.is_variable_string) {
    Id mem = Utf8StringType();
    if (!info.is_utf8) H5Tset_cset(mem.get(), H5T_CSET_ASCII);
    std::vector<char*> raw(n, nullptr);
    const herr_t status = is_attribute ? H5Aread(object, mem.get(), raw.data())
                                       : H5Dread(object, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                                 raw.data());
    Check(status, "cannot read strings of " + where);
    return CollectStrings(raw);
  }
  // Fixed-length strings (other tools write them): trim at the first NUL.
  const std::size_t width = info.size;
  std::vector<char> buffer(n * width + 1, '\0');
  Id mem = Copy(stored_type);
  const herr_t status = is_attribute ? H5Aread(object, mem.get(), buffer.data())
                                     : H5Dread(object, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                               buffer.data());
  Check(status, "cannot read strings of " + where);
  std::vector<std::string> out;
  for (std::uint64_t i = 0; i < n; ++i) {
    const char* s = buffer.data() + i * width;
    out.emplace_back(s, strnlen(s, width));
  }
  return out;
}

herr_t CollectLinks(hid_t group, const char* name, const H5L_info_t* /*info*/, void* data) {
  H5O_info_t info;
  if (H5Oget_info_by_name2(group, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return -1;
  auto* out = static_cast<std::pair<std::vector<std::string>, H5O_type_t>*>(data);
  if (info.type == out->second) out->first.push_back(std::string("/") + name);
  return 0;
}

std::vector<std::string> PathsOfType(const Group& group, H5O_type_t type) {
  std::pair<std::vector<std::string>, H5O_type_t> out{{}, type};
  Check(H5Lvisit(group.id(), H5_INDEX_NAME, H5_ITER_INC, CollectLinks, &out),
        "cannot list " + group.Where());
  const std::string base = group.path();
  for (auto& p : out.first) p = base == "/" ? p : base + p;
  std::sort(out.first.begin(), out.first.end());
  return out.first;
}

}  // namespace

// ---------------------------------------------------------------------------
// Id

Id& Id::operator=(Id&& other) noexcept {
  if (this != &other) {
    Reset();
    id_ = other.id_;
    kind_ = other.kind_;
    other.id_ = -1;
  }
  return *this;
}

void Id::Reset() {
  if (id_ < 0) return;
  switch (kind_) {
    case Kind::kFile: H5Fclose(id_); break;
    case Kind::kGroup: H5Gclose(id_); break;
    case Kind::kDataset: H5Dclose(id_); break;
    case Kind::kAttribute: H5Aclose(id_); break;
    case Kind::kDatatype: H5Tclose(id_); break;
    case Kind::kDataspace: H5Sclose(id_); break;
    case Kind::kPropertyList: H5Pclose(id_); break;
  }
  id_ = -1;
}

std::string ElementTypeToString(ElementType type) {
  switch (type) {
    case ElementType::kFloat64: return "float64";
    case ElementType::kFloat32: return "float32";
    case ElementType::kInt8: return "int8";
    case ElementType::kUInt8: return "uint8";
    case ElementType::kInt32: return "int32";
    case ElementType::kUInt32: return "uint32";
    case ElementType::kInt64: return "int64";
    case ElementType::kUInt64: return "uint64";
  }
  return "?";
}

std::string TypeInfo::ToString() const {
  switch (type_class) {
    case Class::kFloat: return "float" + std::to_string(size * 8);
    case Class::kInteger: return (is_signed ? "int" : "uint") + std::to_string(size * 8);
    case Class::kString: return is_variable_string ? "string" : "fixed-length string";
    case Class::kEnum: return "enum";
    case Class::kCompound: {
      std::string s = "compound{";
      for (std::size_t i = 0; i < field_names.size(); ++i) {
        if (i) s += ", ";
        s += field_names[i] + ": " + field_types[i].ToString();
      }
      return s + "}";
    }
    case Class::kOther: return "unsupported type";
  }
  return "?";
}

// ---------------------------------------------------------------------------
// Table

std::size_t Column::size() const {
  return std::visit([](const auto& v) { return v.size(); }, values);
}

Table& Table::Add(std::string name, std::vector<double> values, std::string units) {
  columns_.push_back({std::move(name), std::move(values), std::move(units)});
  return *this;
}
Table& Table::Add(std::string name, std::vector<std::int32_t> values, std::string units) {
  columns_.push_back({std::move(name), std::move(values), std::move(units)});
  return *this;
}
Table& Table::Add(std::string name, std::vector<std::int64_t> values, std::string units) {
  columns_.push_back({std::move(name), std::move(values), std::move(units)});
  return *this;
}
Table& Table::Add(std::string name, std::vector<std::string> values) {
  columns_.push_back({std::move(name), std::move(values), ""});
  return *this;
}

bool Table::Has(const std::string& name) const {
  return std::any_of(columns_.begin(), columns_.end(),
                     [&](const Column& c) { return c.name == name; });
}

const Column& Table::Get(const std::string& name) const {
  for (const auto& c : columns_)
    if (c.name == name) return c;
  throw Error("table has no field '" + name + "'");
}

namespace {
template <typename T>
const std::vector<T>& ColumnAs(const Table& table, const std::string& name) {
  const Column& c = table.Get(name);
  if (const auto* v = std::get_if<std::vector<T>>(&c.values)) return *v;
  throw Error("table field '" + name + "' has another type");
}
}  // namespace

const std::vector<double>& Table::Doubles(const std::string& name) const {
  return ColumnAs<double>(*this, name);
}
const std::vector<std::int32_t>& Table::Int32s(const std::string& name) const {
  return ColumnAs<std::int32_t>(*this, name);
}
const std::vector<std::int64_t>& Table::Int64s(const std::string& name) const {
  return ColumnAs<std::int64_t>(*this, name);
}
const std::vector<std::string>& Table::Strings(const std::string& name) const {
  return ColumnAs<std::string>(*this, name);
}

// ---------------------------------------------------------------------------
// Object

std::string Object::path() const { return ObjectName(id()); }

std::string Object::file_name() const {
  const ssize_t n = H5Fget_name(id(), nullptr, 0);
  if (n <= 0) return "?";
  std::string name(static_cast<std::size_t>(n) + 1, '\0');
  H5Fget_name(id(), name.data(), name.size());
  name.resize(static_cast<std::size_t>(n));
  return name;
}

std::string Object::Where() const { return file_name() + ":" + path(); }

bool Object::HasAttribute(const std::string& name) const {
  return H5Aexists(id(), name.c_str()) > 0;
}

std::vector<std::string> Object::AttributeNames() const {
  H5O_info_t info;
  Check(H5Oget_info2(id(), &info, H5O_INFO_NUM_ATTRS), "cannot list attributes of " + Where());
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    const ssize_t n = H5Aget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0,
                                         H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(n) + 1, '\0');
    H5Aget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(n));
    names.push_back(name);
  }
  return names;
}

void Object::SetAttribute(const std::string& name, const std::string& value) const {
  SilenceHdf5();
  Id type = Utf8StringType();
  Id space = ScalarSpace();
  Id attribute = CreateAttribute(*this, name, type.get(), space.get());
  const char* data = value.c_str();
  Check(H5Awrite(attribute.get(), type.get(), &data), "cannot write attribute '" + name + "'");
}

void Object::SetAttribute(const std::string& name, double value) const {
  Id space = ScalarSpace();
  Id attribute = CreateAttribute(*this, name, H5T_IEEE_F64LE, space.get());
  Check(H5Awrite(attribute.get(), H5T_NATIVE_DOUBLE, &value),
        "cannot write attribute '" + name + "'");
}

void Object::SetAttribute(const std::string& name, std::int64_t value) const {
  Id space = ScalarSpace();
  Id attribute = CreateAttribute(*this, name, H5T_STD_I64LE, space.get());
  Check(H5Awrite(attribute.get(), H5T_NATIVE_INT64, &value),
        "cannot write attribute '" + name + "'");
}

void Object::SetAttribute(const std::string& name, const std::vector<double>& values) const {
  Id space = SimpleSpace({values.size()});
  Id attribute = CreateAttribute(*this, name, H5T_IEEE_F64LE, space.get());
  Check(H5Awrite(attribute.get(), H5T_NATIVE_DOUBLE, values.data()),
        "cannot write attribute '" + name + "'");
}

void Object::SetAttribute(const std::string& name, const std::vector<std::string>& values) const {
  Id type = Utf8StringType();
  Id space = SimpleSpace({values.size()});
  Id attribute = CreateAttribute(*this, name, type.get(), space.get());
  std::vector<const char*> data;
  for (const auto& v : values) data.push_back(v.c_str());
  Check(H5Awrite(attribute.get(), type.get(), data.data()),
        "cannot write attribute '" + name + "'");
}

void Object::SetFixedStringAttribute(const std::string& name, const std::string& value) const {
  if (HasAttribute(name)) DeleteAttribute(name);
  Check(H5LTset_attribute_string(id(), ".", name.c_str(), value.c_str()),
        "cannot write attribute '" + name + "' of " + Where());
}

void Object::DeleteAttribute(const std::string& name) const {
  Check(H5Adelete(id(), name.c_str()), "cannot delete attribute '" + name + "' of " + Where());
}

TypeInfo Object::AttributeType(const std::string& name) const {
  Id attribute = OpenAttribute(*this, name);
  Id type(H5Aget_type(attribute.get()), Id::Kind::kDatatype);
  return DescribeType(type.get());
}

Shape Object::AttributeShape(const std::string& name) const {
  Id attribute = OpenAttribute(*this, name);
  Id space(H5Aget_space(attribute.get()), Id::Kind::kDataspace);
  return SpaceShape(space.get());
}

std::vector<std::string> Object::GetStringsAttribute(const std::string& name) const {
  SilenceHdf5();
  Id attribute = OpenAttribute(*this, name);
  Id type(H5Aget_type(attribute.get()), Id::Kind::kDatatype);
  return ReadStringsFrom(attribute.get(), true, AttributeElements(attribute.get()), type.get(),
                         Where() + " attribute '" + name + "'");
}

std::string Object::GetStringAttribute(const std::string& name) const {
  std::vector<std::string> values = GetStringsAttribute(name);
  if (values.size() != 1) {
    throw Error(Where() + ": attribute '" + name + "' holds " + std::to_string(values.size()) +
                " strings, expected one");
  }
  return values.front();
}

std::vector<double> Object::GetDoublesAttribute(const std::string& name) const {
  SilenceHdf5();
  Id attribute = OpenAttribute(*this, name);
  Id type(H5Aget_type(attribute.get()), Id::Kind::kDatatype);
  const TypeInfo info = DescribeType(type.get());
  if (info.type_class != TypeInfo::Class::kFloat && info.type_class != TypeInfo::Class::kInteger) {
    throw Error(Where() + ": attribute '" + name + "' is " + info.ToString() + ", not a number");
  }
  std::vector<double> values(AttributeElements(attribute.get()));
  Check(H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, values.data()),
        "cannot read attribute '" + name + "' of " + Where());
  return values;
}

double Object::GetDoubleAttribute(const std::string& name) const {
  std::vector<double> values = GetDoublesAttribute(name);
  if (values.size() != 1) {
    throw Error(Where() + ": attribute '" + name + "' holds " + std::to_string(values.size()) +
                " numbers, expected one");
  }
  return values.front();
}

std::int64_t Object::GetIntAttribute(const std::string& name) const {
  SilenceHdf5();
  Id attribute = OpenAttribute(*this, name);
  Id type(H5Aget_type(attribute.get()), Id::Kind::kDatatype);
  const TypeInfo info = DescribeType(type.get());
  if (info.type_class != TypeInfo::Class::kInteger || AttributeElements(attribute.get()) != 1) {
    throw Error(Where() + ": attribute '" + name + "' is " + info.ToString() +
                ", expected one integer");
  }
  std::int64_t value = 0;
  Check(H5Aread(attribute.get(), H5T_NATIVE_INT64, &value),
        "cannot read attribute '" + name + "' of " + Where());
  return value;
}

// ---------------------------------------------------------------------------
// Dataset

Shape Dataset::shape() const {
  Id space(H5Dget_space(id()), Id::Kind::kDataspace);
  return SpaceShape(space.get());
}

std::uint64_t Dataset::num_elements() const { return NumElements(shape()); }

TypeInfo Dataset::type() const {
  Id type(H5Dget_type(id()), Id::Kind::kDatatype);
  return DescribeType(type.get());
}

template <typename T>
std::vector<T> Dataset::Read() const {
  SilenceHdf5();
  const TypeInfo info = type();
  if (info.type_class != TypeInfo::Class::kFloat && info.type_class != TypeInfo::Class::kInteger) {
    throw Error(Where() + ": is " + info.ToString() + ", expected numbers");
  }
  std::vector<T> values = LargeVector<T>(num_elements());
  if (values.empty()) return values;
  const auto chunks = FindDeflatedChunkLayout(id(), NativeType<T>());
  if (chunks && ReadDeflatedChunks(id(), *chunks, values.data(), Where())) return values;
  Check(H5Dread(id(), NativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
        "cannot read " + Where());
  return values;
}

template std::vector<double> Dataset::Read<double>() const;
template std::vector<float> Dataset::Read<float>() const;
template std::vector<std::int8_t> Dataset::Read<std::int8_t>() const;
template std::vector<std::uint8_t> Dataset::Read<std::uint8_t>() const;
template std::vector<std::int32_t> Dataset::Read<std::int32_t>() const;
template std::vector<std::uint32_t> Dataset::Read<std::uint32_t>() const;
template std::vector<std::int64_t> Dataset::Read<std::int64_t>() const;
template std::vector<std::uint64_t> Dataset::Read<std::uint64_t>() const;

std::vector<std::string> Dataset::ReadStrings() const {
  SilenceHdf5();
  Id type(H5Dget_type(id()), Id::Kind::kDatatype);
  return ReadStringsFrom(id(), false, num_elements(), type.get(), Where());
}

namespace {
// Reads one field of a compound dataset through a one-member memory type;
// HDF5 converts the stored field to `mem_type`.
void ReadField(const Dataset& dataset, const std::string& field, hid_t mem_type,
               std::size_t element_size, void* out) {
  const TypeInfo info = dataset.type();
  if (info.type_class != TypeInfo::Class::kCompound) {
    throw Error(dataset.Where() + ": is " + info.ToString() + ", expected a table");
  }
  if (std::find(info.field_names.begin(), info.field_names.end(), field) ==
      info.field_names.end()) {
    throw Error(dataset.Where() + ": has no field '" + field + "'");
  }
  Id compound =
      Check(H5Tcreate(H5T_COMPOUND, element_size), Id::Kind::kDatatype, "cannot make a type");
  Check(H5Tinsert(compound.get(), field.c_str(), 0, mem_type), "cannot make a type");
  if (dataset.num_elements() == 0) return;
  // HDF5 converts through a buffer of 1 MB by default, allocated and zeroed
  // for every read; sized to the table instead (with room for the native,
  // padded layout of a row, and 4 KB at least), reading a session's plan
  // costs no megabytes of page faults (archive refits read thousands).
  Id file_type = Check(H5Dget_type(dataset.id()), Id::Kind::kDatatype,
                       "cannot read the type of " + dataset.Where());
  const std::size_t unit = std::max(H5Tget_size(file_type.get()), element_size);
  const std::size_t buffer = std::clamp<std::size_t>(4 * unit * dataset.num_elements(),
                                                     std::size_t{4} << 10, std::size_t{1} << 20);
  Id transfer = Check(H5Pcreate(H5P_DATASET_XFER), Id::Kind::kPropertyList,
                      "cannot read " + dataset.Where());
  Check(H5Pset_buffer(transfer.get(), buffer, nullptr, nullptr), "cannot read " + dataset.Where());
  Check(H5Dread(dataset.id(), compound.get(), H5S_ALL, H5S_ALL, transfer.get(), out),
        "cannot read field '" + field + "' of " + dataset.Where());
}
}  // namespace

std::vector<double> Dataset::ReadDoubleField(const std::string& field) const {
  SilenceHdf5();
  std::vector<double> values(num_elements());
  ReadField(*this, field, H5T_NATIVE_DOUBLE, sizeof(double), values.data());
  return values;
}

std::vector<std::int64_t> Dataset::ReadIntField(const std::string& field) const {
  SilenceHdf5();
  std::vector<std::int64_t> values(num_elements());
  ReadField(*this, field, H5T_NATIVE_INT64, sizeof(std::int64_t), values.data());
  return values;
}

std::vector<std::string> Dataset::ReadStringField(const std::string& field) const {
  SilenceHdf5();
  std::vector<char*> raw(num_elements(), nullptr);
  Id type = Utf8StringType();
  ReadField(*this, field, type.get(), sizeof(char*), raw.data());
  return CollectStrings(raw);
}

Table Dataset::ReadTable() const {
  const TypeInfo info = type();
  if (info.type_class != TypeInfo::Class::kCompound) {
    throw Error(Where() + ": is " + info.ToString() + ", expected a table");
  }
  std::vector<std::string> units;
  if (HasAttribute("units")) units = GetStringsAttribute("units");
  Table table;
  for (std::size_t i = 0; i < info.field_names.size(); ++i) {
    const std::string& name = info.field_names[i];
    const std::string unit = i < units.size() ? units[i] : "";
    switch (info.field_types[i].type_class) {
      case TypeInfo::Class::kFloat: table.Add(name, ReadDoubleField(name), unit); break;
      case TypeInfo::Class::kInteger: {
        std::vector<std::int64_t> v = ReadIntField(name);
        if (info.field_types[i].size <= 4) {
          table.Add(name, std::vector<std::int32_t>(v.begin(), v.end()), unit);
        } else {
          table.Add(name, std::move(v), unit);
        }
        break;
      }
      case TypeInfo::Class::kString: table.Add(name, ReadStringField(name)); break;
      default:
        throw Error(Where() + ": field '" + name + "' has an unsupported type");
    }
  }
  return table;
}

std::vector<unsigned char> Dataset::ReadNativeBytes() const {
  SilenceHdf5();
  Id stored(H5Dget_type(id()), Id::Kind::kDatatype);
  Id native = Check(H5Tget_native_type(stored.get(), H5T_DIR_ASCEND), Id::Kind::kDatatype,
                    "cannot read " + Where());
  std::vector<unsigned char> bytes =
      LargeVector<unsigned char>(num_elements() * H5Tget_size(native.get()));
  if (bytes.empty()) return bytes;
  const auto chunks = FindDeflatedChunkLayout(id(), native.get());
  if (chunks && ReadDeflatedChunks(id(), *chunks, bytes.data(), Where())) return bytes;
  Check(H5Dread(id(), native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()),
        "cannot read " + Where());
  return bytes;
}

// ---------------------------------------------------------------------------
// Group

bool Group::Exists(const std::string& path) const {
  SilenceHdf5();
  std::string prefix = !path.empty() && path.front() == '/' ? "/" : "";
  for (const std::string& part : SplitPath(path)) {
    prefix += (prefix.empty() || prefix == "/") ? part : "/" + part;
    if (H5Lexists(id(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (H5Oexists_by_name(id(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

namespace {
bool IsType(const Group& group, const std::string& path, H5O_type_t type) {
  if (!group.Exists(path)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name2(group.id(), path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  return info.type == type;
}
}  // namespace

bool Group::IsGroup(const std::string& path) const { return IsType(*this, path, H5O_TYPE_GROUP); }
bool Group::IsDataset(const std::string& path) const {
  return IsType(*this, path, H5O_TYPE_DATASET);
}

Group Group::CreateGroup(const std::string& path) const {
  SilenceHdf5();
  Id lcpl = Check(H5Pcreate(H5P_LINK_CREATE), Id::Kind::kPropertyList, "cannot create group");
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  H5Pset_char_encoding(lcpl.get(), H5T_CSET_UTF8);
  return Group(Check(H5Gcreate2(id(), path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                     Id::Kind::kGroup, "cannot create group " + JoinPath(this->path(), path)));
}

Group Group::OpenGroup(const std::string& path) const {
  SilenceHdf5();
  if (!IsGroup(path)) {
    throw Error(file_name() + ":" + JoinPath(this->path(), path) + ": missing group");
  }
  return Group(Check(H5Gopen2(id(), path.c_str(), H5P_DEFAULT), Id::Kind::kGroup,
                     "cannot open group " + file_name() + ":" + JoinPath(this->path(), path)));
}

Group Group::OpenOrCreateGroup(const std::string& path) const {
  return Exists(path) ? OpenGroup(path) : CreateGroup(path);
}

Dataset Group::OpenDataset(const std::string& path) const {
  SilenceHdf5();
  if (!IsDataset(path)) {
    throw Error(file_name() + ":" + JoinPath(this->path(), path) + ": missing dataset");
  }
  return Dataset(Check(H5Dopen2(id(), path.c_str(), H5P_DEFAULT), Id::Kind::kDataset,
                       "cannot open dataset " + file_name() + ":" + JoinPath(this->path(), path)));
}

void Group::Remove(const std::string& path) const {
  Check(H5Ldelete(id(), path.c_str(), H5P_DEFAULT),
        "cannot remove " + file_name() + ":" + JoinPath(this->path(), path));
}

std::vector<std::string> Group::Children() const {
  SilenceHdf5();
  H5G_info_t info;
  Check(H5Gget_info(id(), &info), "cannot list " + Where());
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n =
        H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(n) + 1, '\0');
    H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(n));
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> Group::DatasetPathsRecursive() const {
  SilenceHdf5();
  return PathsOfType(*this, H5O_TYPE_DATASET);
}

std::vector<std::string> Group::GroupPathsRecursive() const {
  SilenceHdf5();
  return PathsOfType(*this, H5O_TYPE_GROUP);
}

namespace {
Id DatasetCreation(const Shape& shape, const StorageOptions& storage) {
  Id dcpl = Check(H5Pcreate(H5P_DATASET_CREATE), Id::Kind::kPropertyList,
                  "cannot make dataset properties");
  if (!storage.chunk.empty() && NumElements(shape) > 0) {
    std::vector<hsize_t> chunk(storage.chunk.size());
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      chunk[i] = std::max<hsize_t>(1, std::min<hsize_t>(storage.chunk[i], shape[i]));
    }
    Check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()),
          "cannot set chunking");
    if (storage.shuffle) Check(H5Pset_shuffle(dcpl.get()), "cannot set shuffle");
    if (storage.deflate_level > 0) {
      Check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(storage.deflate_level)),
            "cannot set deflate");
    }
  }
  return dcpl;
}

// Stored (file) type of a native element type: little-endian IEEE/two's
// complement, as numpy's '<f8', '<i4', ... describe them.
template <typename T>
hid_t FileType();
template <> hid_t FileType<double>() { return H5T_IEEE_F64LE; }
template <> hid_t FileType<float>() { return H5T_IEEE_F32LE; }
template <> hid_t FileType<std::int8_t>() { return H5T_STD_I8LE; }
template <> hid_t FileType<std::uint8_t>() { return H5T_STD_U8LE; }
template <> hid_t FileType<std::int32_t>() { return H5T_STD_I32LE; }
template <> hid_t FileType<std::uint32_t>() { return H5T_STD_U32LE; }
template <> hid_t FileType<std::int64_t>() { return H5T_STD_I64LE; }
template <> hid_t FileType<std::uint64_t>() { return H5T_STD_U64LE; }
}  // namespace

template <typename T>
Dataset Group::Write(const std::string& name, const Shape& shape, const std::vector<T>& values,
                     const std::string& units, const StorageOptions& storage) const {
  SilenceHdf5();
  const std::string where = file_name() + ":" + JoinPath(path(), name);
  if (NumElements(shape) != values.size()) {
    throw InternalError(where + ": shape holds " + std::to_string(NumElements(shape)) +
                        " elements, buffer " + std::to_string(values.size()));
  }
  if (Exists(name)) Remove(name);
  Id space = SimpleSpace(shape);
  Id dcpl = DatasetCreation(shape, storage);
  Id lcpl = Check(H5Pcreate(H5P_LINK_CREATE), Id::Kind::kPropertyList, "cannot create " + where);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Dataset dataset(Check(H5Dcreate2(id(), name.c_str(), FileType<T>(), space.get(), lcpl.get(),
                                   dcpl.get(), H5P_DEFAULT),
                        Id::Kind::kDataset, "cannot create " + where));
  if (!values.empty()) {
    const auto chunks = FindDeflatedChunkLayout(dataset.id(), NativeType<T>());
    if (chunks) {
      WriteDeflatedChunks(dataset.id(), *chunks, storage.deflate_level, values.data(), where);
    } else {
      Check(H5Dwrite(dataset.id(), NativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
            "cannot write " + where);
    }
  }
  dataset.SetAttribute("units", units);
  return dataset;
}

template Dataset Group::Write<double>(const std::string&, const Shape&,
                                      const std::vector<double>&, const std::string&,
                                      const StorageOptions&) const;
template Dataset Group::Write<float>(const std::string&, const Shape&, const std::vector<float>&,
                                     const std::string&, const StorageOptions&) const;
template Dataset Group::Write<std::int8_t>(const std::string&, const Shape&,
                                           const std::vector<std::int8_t>&, const std::string&,
                                           const StorageOptions&) const;
template Dataset Group::Write<std::uint8_t>(const std::string&, const Shape&,
                                            const std::vector<std::uint8_t>&, const std::string&,
                                            const StorageOptions&) const;
template Dataset Group::Write<std::int32_t>(const std::string&, const Shape&,
                                            const std::vector<std::int32_t>&, const std::string&,
                                            const StorageOptions&) const;
template Dataset Group::Write<std::uint32_t>(const std::string&, const Shape&,
                                             const std::vector<std::uint32_t>&,
                                             const std::string&, const StorageOptions&) const;
template Dataset Group::Write<std::int64_t>(const std::string&, const Shape&,
                                            const std::vector<std::int64_t>&, const std::string&,
                                            const StorageOptions&) const;
template Dataset Group::Write<std::uint64_t>(const std::string&, const Shape&,
                                             const std::vector<std::uint64_t>&,
                                             const std::string&, const StorageOptions&) const;

Dataset Group::WriteStrings(const std::string& name, const std::vector<std::string>& values) const {
  SilenceHdf5();
  const std::string where = file_name() + ":" + JoinPath(path(), name);
  if (Exists(name)) Remove(name);
  Id type = Utf8StringType();
  Id space = SimpleSpace({values.size()});
  Id lcpl = Check(H5Pcreate(H5P_LINK_CREATE), Id::Kind::kPropertyList, "cannot create " + where);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Dataset dataset(Check(H5Dcreate2(id(), name.c_str(), type.get(), space.get(), lcpl.get(),
                                   H5P_DEFAULT, H5P_DEFAULT),
                        Id::Kind::kDataset, "cannot create " + where));
  std::vector<const char*> data;
  for (const auto& v : values) data.push_back(v.c_str());
  if (!data.empty()) {
    Check(H5Dwrite(dataset.id(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
          "cannot write " + where);
  }
  return dataset;
}

Dataset Group::WriteTable(const std::string& name, const Table& table) const {
  SilenceHdf5();
  const std::string where = file_name() + ":" + JoinPath(path(), name);
  const std::size_t rows = table.rows();
  for (const Column& c : table.columns()) {
    if (c.size() != rows) {
      throw InternalError(where + ": field '" + c.name + "' has " + std::to_string(c.size()) +
                          " rows, expected " + std::to_string(rows));
    }
  }
  // Memory layout: each field at its natural alignment; strings as char*.
  Id string_type = Utf8StringType();
  std::vector<std::size_t> offsets;
  std::size_t row_size = 0;
  for (const Column& c : table.columns()) {
    const std::size_t size = std::visit(
        [](const auto& v) -> std::size_t {
          using V = typename std::decay_t<decltype(v)>::value_type;
          if constexpr (std::is_same_v<V, std::string>) return sizeof(const char*);
          else return sizeof(V);
        },
        c.values);
    row_size = (row_size + size - 1) / size * size;
    offsets.push_back(row_size);
    row_size += size;
  }
  row_size = (row_size + 7) / 8 * 8;
  Id mem_type =
      Check(H5Tcreate(H5T_COMPOUND, std::max<std::size_t>(row_size, 1)), Id::Kind::kDatatype,
            "cannot make a type for " + where);
  std::vector<unsigned char> buffer(rows * row_size);
  std::vector<std::string> units;
  for (std::size_t k = 0; k < table.columns().size(); ++k) {
    const Column& c = table.columns()[k];
    units.push_back(c.units);
    std::visit(
        [&](const auto& v) {
          using V = typename std::decay_t<decltype(v)>::value_type;
          hid_t member_type;
          if constexpr (std::is_same_v<V, std::string>) member_type = string_type.get();
          else member_type = NativeType<V>();
          Check(H5Tinsert(mem_type.get(), c.name.c_str(), offsets[k], member_type),
                "cannot add field '" + c.name + "' to " + where);
          for (std::size_t r = 0; r < rows; ++r) {
            unsigned char* cell = buffer.data() + r * row_size + offsets[k];
            if constexpr (std::is_same_v<V, std::string>) {
              const char* s = v[r].c_str();
              std::memcpy(cell, &s, sizeof(s));
            } else {
              std::memcpy(cell, &v[r], sizeof(V));
            }
          }
        },
        c.values);
  }
  // Stored type: the same fields, packed, little-endian.
  Id file_type = Copy(mem_type.get());
  Check(H5Tpack(file_type.get()), "cannot pack the type of " + where);
  if (Exists(name)) Remove(name);
  Id space = SimpleSpace({rows});
  Id lcpl = Check(H5Pcreate(H5P_LINK_CREATE), Id::Kind::kPropertyList, "cannot create " + where);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Dataset dataset(Check(H5Dcreate2(id(), name.c_str(), file_type.get(), space.get(), lcpl.get(),
                                   H5P_DEFAULT, H5P_DEFAULT),
                        Id::Kind::kDataset, "cannot create " + where));
  if (rows > 0) {
    Check(H5Dwrite(dataset.id(), mem_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
          "cannot write " + where);
  }
  dataset.SetAttribute("units", units);
  return dataset;
}

Dataset Group::WriteImage(const std::string& name, const Shape& shape,
                          const std::vector<std::uint8_t>& pixels, int tile) const {
  if (shape.size() != 2 && !(shape.size() == 3 && shape[2] == 3)) {
    throw InternalError("WriteImage: shape must be (h, w) or (h, w, 3)");
  }
  StorageOptions storage;
  storage.chunk = {static_cast<std::uint64_t>(tile), static_cast<std::uint64_t>(tile)};
  if (shape.size() == 3) storage.chunk.push_back(3);
  storage.shuffle = true;
  // Level 1: images are large and written at every calibration; level 4
  // saved under 1 % on the top views and cost ~0.2 s more per sheet.
  storage.deflate_level = 1;
  Dataset dataset = Write<std::uint8_t>(name, shape, pixels, "1", storage);
  // The attributes H5IMmake_image_24bit / _8bit write (HDF5 image spec 1.2).
  dataset.SetFixedStringAttribute("CLASS", "IMAGE");
  dataset.SetFixedStringAttribute("IMAGE_VERSION", "1.2");
  if (shape.size() == 3) {
    dataset.SetFixedStringAttribute("IMAGE_SUBCLASS", "IMAGE_TRUECOLOR");
    dataset.SetFixedStringAttribute("INTERLACE_MODE", "INTERLACE_PIXEL");
  } else {
    dataset.SetFixedStringAttribute("IMAGE_SUBCLASS", "IMAGE_GRAYSCALE");
    std::vector<double> range = {0.0, 255.0};
    dataset.SetAttribute("IMAGE_MINMAXRANGE", range);
  }
  return dataset;
}

// ---------------------------------------------------------------------------
// File

namespace {
Id FileAccess() {
  Id fapl = Check(H5Pcreate(H5P_FILE_ACCESS), Id::Kind::kPropertyList, "cannot open a file");
  // Closing the file closes every object in it: nothing dangles after Close().
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  return fapl;
}
}  // namespace

File File::Create(const std::string& path) {
  SilenceHdf5();
  Id fapl = FileAccess();
  return File(Check(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()),
                    Id::Kind::kFile, "cannot create " + path));
}

File File::Open(const std::string& path, Access access) {
  SilenceHdf5();
  Id fapl = FileAccess();
  const unsigned flags = access == Access::kReadOnly ? H5F_ACC_RDONLY : H5F_ACC_RDWR;
  return File(Check(H5Fopen(path.c_str(), flags, fapl.get()), Id::Kind::kFile,
                    path + ": cannot open as HDF5 (truncated or damaged?)"));
}

bool File::IsHdf5(const std::string& path) {
  SilenceHdf5();
  const htri_t result = H5Fis_hdf5(path.c_str());
  H5Eclear2(H5E_DEFAULT);
  return result > 0;
}

void SkipHdf5CleanupAtExit() { H5dont_atexit(); }

void File::Close() {
  if (!id_.valid()) return;
  const std::string name = file_name();
  const herr_t flushed = H5Fflush(id_.get(), H5F_SCOPE_LOCAL);
  // Taken before H5Fclose, whose own failure after a failed flush would
  // replace the cause (a full disk) with an internal HDF5 message.
  const std::string flush_detail = flushed < 0 ? Hdf5Message() : std::string();
  const herr_t closed = H5Fclose(id_.Release());
  if (flushed < 0) {
    throw Error(flush_detail.empty() ? "cannot write " + name
                                     : "cannot write " + name + ": " + flush_detail);
  }
  if (closed < 0) Fail("cannot write " + name);
}

}  // namespace brushlab::h5
