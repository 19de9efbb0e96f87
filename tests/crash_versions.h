#pragma once

// The numbered versions of a session that crash_writer commits, shared with
// the crash test that checks what a kill -9 left behind. Version k is
// recognisable as a whole: every quality value is k and every vertex is a
// function of k and its index, so that a file mixing two versions (a torn
// write) is told apart from a clean version. Version 0 is the file as
// CreateSessionFile made it (no /footprints/auto).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "datasets/h5.h"
#include "datasets/session.h"

namespace brushlab::test {

// Bytes of the raw photo that version 1 adds. Large enough that every later
// commit, which copies the whole file, takes a noticeable time, so that a
// kill at a random instant often lands inside a write.
inline constexpr std::size_t kCrashPhotoBytes = 6 << 20;

inline AutoFootprints CrashVersionFootprints(std::int64_t version, std::size_t num_strokes) {
  AutoFootprints footprints;
  const double k = static_cast<double>(version);
  footprints.quality.assign(num_strokes, k);
  footprints.flags.assign(num_strokes, 0);
  footprints.flag_names = {"low_contrast"};
  footprints.vertices_mm.resize(num_strokes * 16);
  for (std::size_t i = 0; i < footprints.vertices_mm.size(); ++i) {
    footprints.vertices_mm[i] = k + 1e-3 * static_cast<double>(i % 997);
  }
  return footprints;
}

// Pseudo-random so that no filesystem or HDF5 layer can make it cheap.
inline RawPhoto CrashPhoto() {
  RawPhoto photo;
  photo.sheet = 0;
  photo.file_name = "crash_writer.png";
  photo.mime_type = "image/png";
  std::mt19937_64 rng(20090101);
  photo.bytes.resize(kCrashPhotoBytes);
  for (std::size_t i = 0; i < photo.bytes.size(); i += 8) {
    std::uint64_t word = rng();
    for (std::size_t b = 0; b < 8 && i + b < photo.bytes.size(); ++b, word >>= 8) {
      photo.bytes[i + b] = static_cast<std::uint8_t>(word);
    }
  }
  return photo;
}

// The version `root` holds; throws brushlab::Error if its footprints are not
// exactly one version's (a torn or foreign write).
inline std::int64_t ReadCrashVersion(const h5::Group& root) {
  const std::optional<AutoFootprints> footprints = ReadAutoFootprints(root);
  if (!footprints) return 0;
  if (footprints->quality.empty()) throw Error("/footprints/auto: no strokes");
  const std::int64_t version = static_cast<std::int64_t>(footprints->quality.front());
  const AutoFootprints expected = CrashVersionFootprints(version, footprints->size());
  if (footprints->quality != expected.quality || footprints->vertices_mm != expected.vertices_mm ||
      footprints->flags != expected.flags) {
    throw Error("/footprints/auto: not one whole crash_writer version (quality[0] = " +
                std::to_string(footprints->quality.front()) + ")");
  }
  return version;
}

}  // namespace brushlab::test
