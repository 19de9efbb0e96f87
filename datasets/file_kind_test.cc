// File kinds as the files spell them (DESIGN: root attribute `schema`).

#include "datasets/file_kind.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "datasets/error.h"

namespace brushlab {
namespace {

TEST(FileKind, RoundTripsTheNamesTheFilesCarry) {
  EXPECT_EQ(FileKindToString(FileKind::kSession), "brushlab.session");
  EXPECT_EQ(FileKindToString(FileKind::kModel), "brushlab.model");
  EXPECT_EQ(FileKindToString(FileKind::kPlan), "brushlab.plan");
  for (FileKind kind : {FileKind::kSession, FileKind::kModel, FileKind::kPlan}) {
    EXPECT_EQ(StringToFileKind(FileKindToString(kind)), kind);
  }
  EXPECT_EQ(CurrentSchemaVersion(FileKind::kSession), kSessionSchemaVersion);
  EXPECT_EQ(CurrentSchemaVersion(FileKind::kModel), kModelSchemaVersion);
  EXPECT_EQ(CurrentSchemaVersion(FileKind::kPlan), kPlanSchemaVersion);
}

TEST(FileKind, AnUnknownNameIsRefusedWithTheKnownOnes) {
  for (const char* text : {"brushlab.Session", "session", "", "brushlab.sessions"}) {
    try {
      StringToFileKind(text);
      ADD_FAILURE() << "'" << text << "' accepted";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(std::string("'") + text + "' is not a brushlab file kind"));
      EXPECT_THAT(e.what(), ::testing::HasSubstr("brushlab.session, brushlab.model, brushlab.plan"));
    }
  }
}

}  // namespace
}  // namespace brushlab
