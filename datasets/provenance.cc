#include "datasets/provenance.h"

#include <libdeflate.h>
#include <openssl/evp.h>
#include <uuid/uuid.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "datasets/error.h"

namespace brushlab {

std::string NewUuid() {
  uuid_t uuid;
  uuid_generate_random(uuid);
  char text[37];
  uuid_unparse_lower(uuid, text);
  return text;
}

std::string UtcNowIso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

struct Sha256::Impl {
  EVP_MD_CTX* context = nullptr;
};

Sha256::Sha256() : impl_(std::make_unique<Impl>()) {
  impl_->context = EVP_MD_CTX_new();
  THROW_CHECK(impl_->context != nullptr);
  THROW_CHECK(EVP_DigestInit_ex(impl_->context, EVP_sha256(), nullptr) == 1);
}

Sha256::~Sha256() { EVP_MD_CTX_free(impl_->context); }

void Sha256::Update(const void* data, std::size_t size) {
  THROW_CHECK(EVP_DigestUpdate(impl_->context, data, size) == 1);
}

std::string Sha256::Hex() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  THROW_CHECK(EVP_DigestFinal_ex(impl_->context, digest, &length) == 1);
  static const char* kHex = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

std::string Sha256Hex(const void* data, std::size_t size) {
  Sha256 sha;
  sha.Update(data, size);
  return sha.Hex();
}

std::uint32_t Crc32(const void* data, std::size_t size) { return libdeflate_crc32(0, data, size); }

namespace {
// ReadFileBytes' blocks beyond the file's size as it was taken.
constexpr std::size_t kReadBlockBytes = 1 << 20;
}  // namespace

std::vector<std::uint8_t> ReadFileBytes(const std::string& path) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (!std::filesystem::exists(status)) throw Error(path + ": no such file");
  if (std::filesystem::is_directory(status)) throw Error(path + ": is a folder, not a file");
  if (!std::filesystem::is_regular_file(status)) throw Error(path + ": is not a regular file (a pipe or a device?)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read: " + std::strerror(errno));
  // Read whole, into a buffer of the file's size (byte by byte through a
  // stream iterator the buffer grew and was copied again and again: 15 ms
  // for a 3 MB photo); one byte more asked for, and blocks after it, for a
  // file that grew since its size was taken.
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  std::vector<std::uint8_t> bytes;
  std::size_t want = error ? kReadBlockBytes : static_cast<std::size_t>(size) + 1;
  while (in) {
    const std::size_t have = bytes.size();
    bytes.resize(have + want);
    in.read(reinterpret_cast<char*>(bytes.data() + have), static_cast<std::streamsize>(want));
    bytes.resize(have + static_cast<std::size_t>(in.gcount()));
    want = kReadBlockBytes;
  }
  if (in.bad()) throw Error(path + ": read failed");
  return bytes;
}

}  // namespace brushlab
