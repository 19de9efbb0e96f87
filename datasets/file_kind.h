#pragma once

// The kinds of brushlab file and the schema version of each that this build
// writes and reads. A file's root attribute `schema` names its kind; one
// with a newer `schema_version` is refused ("written by a newer brushlab");
// older versions are read as they are (readers find fields by name).

#include <cstdint>
#include <string>

namespace brushlab {

enum class FileKind { kSession, kModel, kPlan };
// "brushlab.session", "brushlab.model", "brushlab.plan".
std::string FileKindToString(FileKind kind);
// Throws brushlab::Error for a string that names no kind.
FileKind StringToFileKind(const std::string& text);

inline constexpr std::int64_t kSessionSchemaVersion = 1;
inline constexpr std::int64_t kModelSchemaVersion = 1;
// 2: /program, /sheet and /writing; per-sample out_of_range, the model's
// training range and the range policy; stroke holes.
inline constexpr std::int64_t kPlanSchemaVersion = 2;

std::int64_t CurrentSchemaVersion(FileKind kind);

}  // namespace brushlab
