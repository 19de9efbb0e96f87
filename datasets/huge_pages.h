#pragma once

// Large buffers on transparent huge pages. Memory new to the process is
// zeroed by the kernel at its first touch, one page fault per 4 KB page; on
// a virtual machine such faults are dear (zeroing 24 MB of new memory took
// 220-310 ms here, 31-39 ms on huge pages). Where the kernel offers
// transparent huge pages on request, large buffers ask for them.

#include <cstddef>
#include <vector>

namespace brushlab {

// Asks for huge pages for the whole 2 MB pages inside [data, data + bytes).
// Only advice: without them the memory is the same.
void AdviseHugePages(const void* data, std::size_t bytes);

// `n` value-initialised elements, their memory advised before its first
// touch.
template <typename T>
std::vector<T> LargeVector(std::size_t n) {
  std::vector<T> v;
  v.reserve(n);
  AdviseHugePages(v.data(), n * sizeof(T));
  v.resize(n);
  return v;
}

}  // namespace brushlab
