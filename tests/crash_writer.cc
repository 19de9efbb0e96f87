// crash_writer SESSION_FILE COUNT
//
// Commits COUNT successive versions of an existing session file through one
// SessionWriter, for the kill -9 test (tests/crash_test.cc). Each version
// continues from the version the file holds, so that runs killed one after
// the other number their versions consecutively; version 1 also adds a
// multi-MB raw photo, which every later commit copies. After each Commit
// returns it prints "committed K" and flushes: a line the test has read is a
// version brushlab acknowledged, which a kill must never lose.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "datasets/session.h"
#include "tests/crash_versions.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: crash_writer SESSION_FILE COUNT\n");
    return 2;
  }
  const std::string path = argv[1];
  char* end = nullptr;
  const long count = std::strtol(argv[2], &end, 10);
  if (*end != '\0' || count < 0) {
    std::fprintf(stderr, "crash_writer: COUNT must be a non-negative integer, not '%s'\n", argv[2]);
    return 2;
  }
  try {
    brushlab::SessionWriter writer(path);
    const std::size_t num_strokes =
        brushlab::ReadPlan(brushlab::OpenSessionFile(path)).strokes.size();
    // Made once: regenerating 6 MB per commit would only slow the loop.
    const brushlab::RawPhoto photo = brushlab::test::CrashPhoto();
    for (long i = 0; i < count; ++i) {
      std::int64_t version = 0;
      writer.Commit([&](brushlab::h5::File& file) {
        version = brushlab::test::ReadCrashVersion(file) + 1;
        if (version == 1) brushlab::AddRawPhoto(file, photo);
        brushlab::WriteAutoFootprints(file,
                                      brushlab::test::CrashVersionFootprints(version, num_strokes));
      });
      std::printf("committed %lld\n", static_cast<long long>(version));
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crash_writer: %s\n", e.what());
    return 1;
  }
  return 0;
}
