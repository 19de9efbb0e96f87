#include "datasets/file_kind.h"

#include "datasets/error.h"

namespace brushlab {

std::string FileKindToString(FileKind kind) {
  switch (kind) {
    case FileKind::kSession: return "brushlab.session";
    case FileKind::kModel: return "brushlab.model";
    case FileKind::kPlan: return "brushlab.plan";
  }
  return "?";
}

FileKind StringToFileKind(const std::string& text) {
  for (FileKind kind : {FileKind::kSession, FileKind::kModel, FileKind::kPlan}) {
    if (FileKindToString(kind) == text) return kind;
  }
  throw Error("'" + text + "' is not a brushlab file kind (brushlab.session, brushlab.model, "
              "brushlab.plan)");
}

std::int64_t CurrentSchemaVersion(FileKind kind) {
  switch (kind) {
    case FileKind::kSession: return kSessionSchemaVersion;
    case FileKind::kModel: return kModelSchemaVersion;
    case FileKind::kPlan: return kPlanSchemaVersion;
  }
  return 0;
}

}  // namespace brushlab
