// The gtest main of every brushlab test: reseeds the shared generator before
// each test from the test's full name, so that a failure reproduces alone.

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "tests/test_support.h"

namespace {

class ReseedListener : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo& info) override {
    const std::string name = std::string(info.test_suite_name()) + "." + info.name();
    brushlab::test::ReseedRng(std::hash<std::string>{}(name));
  }
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new ReseedListener);
  return RUN_ALL_TESTS();
}
