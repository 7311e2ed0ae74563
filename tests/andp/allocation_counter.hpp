#pragma once
// Counts heap allocations made by this test binary: malloc and friends are interposed in
// allocation_counter.cpp (which catches operator new and Eigen's aligned_malloc alike), so tests can prove
// that control-loop calls never touch the heap.
//
// Under AddressSanitizer (or another sanitizer with its own allocator) the interposition is left out: the
// sanitizer owns malloc and free, and memory from glibc's allocator freed through it (or the other way round)
// would be a crash. Tests that count call ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS() first.
#include <atomic>
#include <cstddef>

#include "../sanitizer_allocator.hpp"

namespace andp::test {
#ifdef ANDP_SANITIZER_ALLOCATOR
inline constexpr bool kCountsAllocations = false;
#else
inline constexpr bool kCountsAllocations = true;
#endif

extern std::atomic<std::size_t> g_allocations;
// Number of allocations performed while running fn.
template <typename Fn>
std::size_t count_allocations(Fn&& fn) {
  const std::size_t before = g_allocations.load();
  fn();
  return g_allocations.load() - before;
}
}  // namespace andp::test

// In a GoogleTest body: skip the rest of the test (with the reason) when allocations are not counted.
#define ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS()                                                            \
  if (!::andp::test::kCountsAllocations)                                                                   \
  GTEST_SKIP() << "allocations are not counted under a sanitizer (it replaces malloc); the Release build " \
                  "runs this check"
