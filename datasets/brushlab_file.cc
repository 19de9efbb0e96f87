#include "datasets/brushlab_file.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include "brushlab_version.h"
#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

std::int64_t CurrentVersion(FileKind kind) {
  return kind == FileKind::kSession ? kSessionSchemaVersion : kModelSchemaVersion;
}

// The HDF5 signature sits at offset 0 or after a user block (512, 1024, ...).
bool HasHdf5Signature(const std::string& path) {
  static const char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  for (std::streamoff offset = 0; in; offset = offset == 0 ? 512 : offset * 2) {
    char bytes[8];
    in.seekg(offset);
    if (!in.read(bytes, 8)) return false;
    if (std::memcmp(bytes, kSignature, 8) == 0) return true;
    if (offset > (1 << 20)) return false;
  }
  return false;
}

void HashUInt64(Sha256& sha, std::uint64_t value) { sha.Update(&value, sizeof(value)); }

void HashStrings(Sha256& sha, const std::vector<std::string>& strings) {
  for (const auto& s : strings) {
    HashUInt64(sha, s.size());
    sha.Update(s);
  }
}

}  // namespace

void CheckReadableHdf5(const std::string& path) {
  std::error_code error;
  if (!fs::exists(path, error)) throw Error(path + ": no such file");
  if (fs::is_directory(path, error)) throw Error(path + ": is a folder, not a file");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw Error(path + ": cannot read: " + std::strerror(errno));
  if (!HasHdf5Signature(path)) throw Error(path + ": not an HDF5 file");
}

FileKind ReadFileKind(const h5::File& file, const std::string& path) {
  if (!file.HasAttribute("schema")) {
    throw Error(path + ": no root attribute 'schema': not a brushlab file");
  }
  const std::string schema = file.GetStringAttribute("schema");
  if (schema == FileKindToString(FileKind::kSession)) return FileKind::kSession;
  if (schema == FileKindToString(FileKind::kModel)) return FileKind::kModel;
  throw Error(path + ": schema is '" + schema + "', not a brushlab file");
}

std::int64_t CheckHeader(const h5::File& file, FileKind expected, const std::string& path) {
  const FileKind kind = ReadFileKind(file, path);
  if (kind != expected) {
    throw Error(path + ": is a " + FileKindToString(kind) + " file, expected " +
                FileKindToString(expected));
  }
  if (!file.HasAttribute("schema_version")) {
    throw Error(path + ":/: missing root attribute 'schema_version'");
  }
  const std::int64_t version = file.GetIntAttribute("schema_version");
  if (version > CurrentVersion(kind)) {
    throw Error(path + ": written by a newer brushlab: schema_version " + std::to_string(version) +
                " > " + std::to_string(CurrentVersion(kind)) + "; update brushlab to read it");
  }
  if (version < 1) {
    throw Error(path + ":/: schema_version " + std::to_string(version) + " is not valid");
  }
  return version;
}

h5::File OpenBrushlabFile(const std::string& path, FileKind expected) {
  CheckReadableHdf5(path);
  h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  CheckHeader(file, expected, path);
  return file;
}

std::string ComputeContentHash(const h5::Group& root) {
  Sha256 sha;
  for (const std::string& path : root.DatasetPathsRecursive()) {
    const h5::Dataset dataset = root.OpenDataset(path);
    const h5::TypeInfo type = dataset.type();
    const h5::Shape shape = dataset.shape();
    sha.Update(path);
    sha.Update(type.ToString());
    HashUInt64(sha, shape.size());
    for (auto d : shape) HashUInt64(sha, d);
    switch (type.type_class) {
      case h5::TypeInfo::Class::kString: HashStrings(sha, dataset.ReadStrings()); break;
      case h5::TypeInfo::Class::kCompound:
        for (std::size_t i = 0; i < type.field_names.size(); ++i) {
          const std::string& field = type.field_names[i];
          sha.Update(field);
          switch (type.field_types[i].type_class) {
            case h5::TypeInfo::Class::kString:
              HashStrings(sha, dataset.ReadStringField(field));
              break;
            case h5::TypeInfo::Class::kInteger: {
              const auto values = dataset.ReadIntField(field);
              sha.Update(values.data(), values.size() * sizeof(values[0]));
              break;
            }
            default: {
              const auto values = dataset.ReadDoubleField(field);
              sha.Update(values.data(), values.size() * sizeof(values[0]));
            }
          }
        }
        break;
      default: {
        const auto bytes = dataset.ReadNativeBytes();
        sha.Update(bytes.data(), bytes.size());
      }
    }
  }
  return sha.Hex();
}

void StampHeader(h5::File& file, FileKind kind) {
  const std::string now = UtcNowIso8601();
  file.SetAttribute("schema", FileKindToString(kind));
  file.SetAttribute("schema_version", CurrentVersion(kind));
  file.SetAttribute("software_version", std::string("brushlab ") + BRUSHLAB_VERSION);
  if (!file.HasAttribute("created_utc")) file.SetAttribute("created_utc", now);
  file.SetAttribute("modified_utc", now);
  file.SetAttribute("content_sha256", ComputeContentHash(file));
}

}  // namespace brushlab
