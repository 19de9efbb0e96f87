#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace brushlab {

// A problem with the user's input or with the run (a file, an HDF5 path, a
// stroke, a line). The message says what and where, so that the CLI can print
// it as one line and exit with code 1.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A programmer error: a broken invariant inside brushlab. Carries file:line.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& message) : std::logic_error(message) {}
};

namespace internal {
[[noreturn]] inline void ThrowCheckFailure(const char* file, int line, const char* condition,
                                           const std::string& detail) {
  std::ostringstream out;
  out << file << ":" << line << ": check failed: " << condition;
  if (!detail.empty()) out << " (" << detail << ")";
  throw InternalError(out.str());
}
}  // namespace internal

}  // namespace brushlab

// THROW_CHECK(cond) / THROW_CHECK_MSG(cond, "detail"): invariants that only a
// bug can break. Library code never aborts; it throws InternalError.
#define THROW_CHECK(condition)                                                          \
  do {                                                                                  \
    if (!(condition)) ::brushlab::internal::ThrowCheckFailure(__FILE__, __LINE__, #condition, ""); \
  } while (false)
#define THROW_CHECK_MSG(condition, detail)                                              \
  do {                                                                                  \
    if (!(condition))                                                                   \
      ::brushlab::internal::ThrowCheckFailure(__FILE__, __LINE__, #condition, (detail)); \
  } while (false)
