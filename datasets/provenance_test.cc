// Digests against published test vectors (FIPS 180-2 for SHA-256, the
// "check" value of CRC-32/ISO-HDLC), identifiers against RFC 4122's layout.

#include "datasets/provenance.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <ctime>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

TEST(Sha256, MatchesThePublishedTestVectors) {
  EXPECT_EQ(Sha256Hex("", 0), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc", 3), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two_blocks = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(Sha256Hex(two_blocks.data(), two_blocks.size()),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // One million 'a', fed in pieces that do not fall on the 64-byte blocks.
  Sha256 sha;
  const std::string piece(1000, 'a');
  for (int i = 0; i < 1000; ++i) {
    sha.Update(piece.substr(0, 7));
    sha.Update(piece.substr(7));
  }
  EXPECT_EQ(sha.Hex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Crc32, MatchesTheCheckValueOfZlibAndPng) {
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
  // The CRC of a PNG's IEND chunk (type and empty data), as every PNG holds it.
  EXPECT_EQ(Crc32("IEND", 4), 0xAE426082u);
}

TEST(NewUuid, IsARandomVersion4UuidInLowerCase) {
  std::set<std::string> seen;
  for (int i = 0; i < 100; ++i) {
    const std::string uuid = NewUuid();
    EXPECT_THAT(uuid, MatchesRegex("[0-9a-f]{8}-[0-9a-f]{4}-4[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}"));
    seen.insert(uuid);
  }
  EXPECT_EQ(seen.size(), 100u);
}

TEST(UtcNowIso8601, IsTheClocksUtcTimeToTheSecond) {
  const std::time_t before = std::time(nullptr);
  const std::string text = UtcNowIso8601();
  const std::time_t after = std::time(nullptr);
  ASSERT_THAT(text, MatchesRegex("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}Z"));
  std::tm utc{};
  ASSERT_NE(strptime(text.c_str(), "%Y-%m-%dT%H:%M:%SZ", &utc), nullptr);
  const std::time_t parsed = timegm(&utc);
  EXPECT_GE(parsed, before);
  EXPECT_LE(parsed, after);
}

TEST(ReadFileBytes, ReadsEveryByteAndNamesWhatIsWrong) {
  test::TempDir dir;
  std::vector<std::uint8_t> bytes(70'000);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7 + i / 256);
  bytes[10] = 0;
  bytes[11] = 0x1A;
  {
    std::ofstream out(dir.File("a.bin"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  EXPECT_EQ(ReadFileBytes(dir.File("a.bin")), bytes);
  // A photo's size, over several of the reader's blocks.
  std::vector<std::uint8_t> large(3'000'005);
  for (std::size_t i = 0; i < large.size(); ++i) large[i] = static_cast<std::uint8_t>(i * 13 + i / 4099);
  {
    std::ofstream out(dir.File("large.bin"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(large.data()), static_cast<std::streamsize>(large.size()));
  }
  EXPECT_EQ(ReadFileBytes(dir.File("large.bin")), large);
  std::ofstream(dir.File("empty.bin"));
  EXPECT_TRUE(ReadFileBytes(dir.File("empty.bin")).empty());

  EXPECT_THAT(ErrorOf([&] { ReadFileBytes(dir.File("missing.bin")); }), HasSubstr("missing.bin: no such file"));
  EXPECT_THAT(ErrorOf([&] { ReadFileBytes(dir.path().string()); }), HasSubstr("is a folder, not a file"));
  ASSERT_EQ(mkfifo(dir.File("pipe").c_str(), 0600), 0);
  EXPECT_THAT(ErrorOf([&] { ReadFileBytes(dir.File("pipe")); }), HasSubstr("pipe: is not a regular file"));
}

}  // namespace
}  // namespace brushlab
