#include "datasets/huge_pages.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

namespace brushlab {
namespace {

constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;

// The kernel's own record of the advice: the VmFlags of the mapping that
// holds `address` in /proc/self/smaps ("hg" = MADV_HUGEPAGE was given).
std::string VmFlagsAt(const void* address) {
  const auto at = reinterpret_cast<std::uintptr_t>(address);
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    std::uintptr_t begin = 0, end = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> begin >> dash >> end && dash == '-') {
      inside = begin <= at && at < end;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line;
    }
  }
  return "";
}

bool HasFlag(const std::string& vm_flags, const std::string& flag) {
  std::istringstream words(vm_flags);
  std::string word;
  while (words >> word) {
    if (word == flag) return true;
  }
  return false;
}

bool KernelTakesAdvice() {
  std::ifstream enabled("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(enabled, modes);
  return modes.find("[madvise]") != std::string::npos || modes.find("[always]") != std::string::npos;
}

TEST(LargeVector, HoldsValueInitialisedElements) {
  const std::vector<double> v = LargeVector<double>(3'000'000);
  ASSERT_EQ(v.size(), 3'000'000u);
  for (std::size_t i = 0; i < v.size(); i += 4099) ASSERT_EQ(v[i], 0.0) << i;
  EXPECT_EQ(v.back(), 0.0);
  EXPECT_TRUE(LargeVector<int>(0).empty());
  const std::vector<std::uint8_t> small = LargeVector<std::uint8_t>(17);
  EXPECT_EQ(small, std::vector<std::uint8_t>(17, 0));
}

// The whole huge pages inside the buffer are advised, and only those: a
// buffer that holds none asks for nothing.
TEST(AdviseHugePages, AdvisesTheWholeHugePagesInside) {
  if (!KernelTakesAdvice()) GTEST_SKIP() << "transparent huge pages are off on this kernel";
  const std::vector<std::uint8_t> large = LargeVector<std::uint8_t>(6 * kHugePage);
  const auto begin = reinterpret_cast<std::uintptr_t>(large.data());
  const std::uintptr_t first = (begin + kHugePage - 1) & ~(kHugePage - 1);
  EXPECT_TRUE(HasFlag(VmFlagsAt(reinterpret_cast<const void*>(first)), "hg"))
      << VmFlagsAt(reinterpret_cast<const void*>(first));

  // A buffer of its own mapping, smaller than a huge page: no advice, so its
  // mapping keeps the flags it had.
  const std::vector<std::uint8_t> small(kHugePage / 2 + 4096);
  const bool before = HasFlag(VmFlagsAt(small.data()), "hg");
  AdviseHugePages(small.data(), small.size());
  EXPECT_EQ(HasFlag(VmFlagsAt(small.data()), "hg"), before);
}

}  // namespace
}  // namespace brushlab
