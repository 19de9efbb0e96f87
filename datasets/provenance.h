#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace brushlab {

// A fresh random RFC 4122 version-4 UUID, lower case ("1b4e28ba-2fa1-...").
std::string NewUuid();

// The current UTC time as ISO 8601 with seconds ("2026-12-13T01:11:33Z").
std::string UtcNowIso8601();

// Incremental SHA-256 (OpenSSL); Hex() gives 64 lower-case hex digits.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void Update(const void* data, std::size_t size);
  void Update(std::string_view text) { Update(text.data(), text.size()); }
  // Finishes the digest; the object cannot be updated afterwards.
  std::string Hex();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string Sha256Hex(const void* data, std::size_t size);

// CRC-32 as zlib and PNG compute it (libdeflate).
std::uint32_t Crc32(const void* data, std::size_t size);

// Reads a whole file; throws brushlab::Error naming the file on failure.
std::vector<std::uint8_t> ReadFileBytes(const std::string& path);

}  // namespace brushlab
