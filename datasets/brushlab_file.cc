#include "datasets/brushlab_file.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <string_view>
#include <vector>

#include "brushlab_version.h"
#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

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

// SHA-256 on a second thread: one dataset's bytes are hashed while the
// next one is read (and inflated). The bytes go in in the order given, so
// the digest is the one a single thread computes.
class PipelinedSha256 {
 public:
  PipelinedSha256() = default;
  PipelinedSha256(const PipelinedSha256&) = delete;
  PipelinedSha256& operator=(const PipelinedSha256&) = delete;
  ~PipelinedSha256() {
    if (hashing_.valid()) hashing_.wait();
  }

  void Update(const void* data, std::size_t size) {
    if (batch_.empty() || batch_.back().size() >= kPiece) batch_.emplace_back();
    const auto* bytes = static_cast<const unsigned char*>(data);
    batch_.back().insert(batch_.back().end(), bytes, bytes + size);
    batch_bytes_ += size;
  }
  void Update(std::string_view text) { Update(text.data(), text.size()); }
  // Takes a dataset's bytes without copying them.
  void Update(std::vector<unsigned char> bytes) {
    batch_bytes_ += bytes.size();
    batch_.push_back(std::move(bytes));
    batch_.emplace_back();  // what follows goes after them
  }

  // Hands what was given so far to the hashing thread once it is worth one.
  void MaybeFlush() {
    if (batch_bytes_ >= kFlush) Flush();
  }

  std::string Hex() {
    Flush();
    hashing_.get();
    return sha_.Hex();
  }

 private:
  static constexpr std::size_t kPiece = 64 << 10;
  static constexpr std::size_t kFlush = 1 << 20;

  void Flush() {
    if (hashing_.valid()) hashing_.get();
    hashing_ = std::async(std::launch::async, [this, batch = std::move(batch_)] {
      for (const auto& piece : batch) sha_.Update(piece.data(), piece.size());
    });
    batch_.clear();
    batch_bytes_ = 0;
  }

  Sha256 sha_;
  std::vector<std::vector<unsigned char>> batch_;
  std::size_t batch_bytes_ = 0;
  std::future<void> hashing_;
};

void HashUInt64(PipelinedSha256& sha, std::uint64_t value) { sha.Update(&value, sizeof(value)); }

void HashStrings(PipelinedSha256& sha, const std::vector<std::string>& strings) {
  for (const auto& s : strings) {
    HashUInt64(sha, s.size());
    sha.Update(s);
  }
}

}  // namespace

void CheckReadableHdf5(const std::string& path) {
  std::error_code error;
  if (!fs::exists(path, error)) throw Error(path + ": no such file");
  const fs::file_status status = fs::status(path, error);
  if (fs::is_directory(status)) throw Error(path + ": is a folder, not a file");
  if (!fs::is_regular_file(status)) {
    const char* what = fs::is_fifo(status)     ? "a named pipe"
                       : fs::is_socket(status) ? "a socket"
                       : fs::is_block_file(status) || fs::is_character_file(status) ? "a device"
                                                                                      : "a special file";
    throw Error(path + ": is " + std::string(what) + ", not a regular file; brushlab reads only files");
  }
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw Error(path + ": cannot read: " + std::strerror(errno));
  if (!HasHdf5Signature(path)) throw Error(path + ": not an HDF5 file");
}

FileKind ReadFileKind(const h5::File& file, const std::string& path) {
  if (!file.HasAttribute("schema")) {
    throw Error(path + ": no root attribute 'schema': not a brushlab file");
  }
  const std::string schema = file.GetStringAttribute("schema");
  try {
    return StringToFileKind(schema);
  } catch (const Error&) {
    throw Error(path + ": schema is '" + schema + "', not a brushlab file");
  }
}

void RefuseToReplaceOtherKind(const std::string& path, const std::string& schema) {
  std::string kind;
  try {
    CheckReadableHdf5(path);
    const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
    kind = file.HasAttribute("schema") ? file.GetStringAttribute("schema") : "";
  } catch (const Error&) {
    kind = "";
  }
  if (kind == schema) return;
  throw Error(path + ": is " + (kind.empty() ? std::string("not a brushlab file") : "a " + kind + " file") +
              "; --force replaces only a " + schema + " file: choose another name");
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
  if (version > CurrentSchemaVersion(kind)) {
    throw Error(path + ": written by a newer brushlab: schema_version " + std::to_string(version) +
                " > " + std::to_string(CurrentSchemaVersion(kind)) + "; update brushlab to read it");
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
  PipelinedSha256 sha;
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
      default: sha.Update(dataset.ReadNativeBytes());
    }
    sha.MaybeFlush();
  }
  return sha.Hex();
}

std::string StampHeader(h5::File& file, FileKind kind) {
  const std::string now = UtcNowIso8601();
  file.SetAttribute("schema", FileKindToString(kind));
  file.SetAttribute("schema_version", CurrentSchemaVersion(kind));
  file.SetAttribute("software_version", std::string("brushlab ") + BRUSHLAB_VERSION);
  if (!file.HasAttribute("created_utc")) file.SetAttribute("created_utc", now);
  file.SetAttribute("modified_utc", now);
  const std::string hash = ComputeContentHash(file);
  file.SetAttribute("content_sha256", hash);
  return hash;
}

}  // namespace brushlab
