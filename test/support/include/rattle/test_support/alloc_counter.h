#pragma once
/// \file
/// Heap-allocation counter for tests and benchmarks that prove a loop does not allocate.
/// Replaces the global operator new/delete, so include it in exactly ONE source file of a test or
/// benchmark executable (never in a library). Usage:
///   const auto n0 = rattle::test_support::allocationCount();  loop();  EXPECT_EQ(allocationCount() - n0, 0u);
#include <atomic>
#include <cstdlib>
#include <new>

namespace rattle {
namespace test_support {
namespace detail {
inline std::atomic<unsigned long>& allocationCounter() {
  static std::atomic<unsigned long> n{0};
  return n;
}
}  // namespace detail

/// Number of calls to the global operator new since the program started.
inline unsigned long allocationCount() { return detail::allocationCounter().load(); }

}  // namespace test_support
}  // namespace rattle

void* operator new(std::size_t n) {
  ++rattle::test_support::detail::allocationCounter();
  if (void* p = std::malloc(n ? n : 1)) return p;  // new of size 0 must still return a unique pointer
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
