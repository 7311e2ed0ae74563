#pragma once
// Counts heap allocations made by this test binary: malloc and friends are interposed in
// allocation_counter.cpp (which catches operator new and Eigen's aligned_malloc alike), so tests can prove
// that control-loop calls never touch the heap.
#include <atomic>
#include <cstddef>

namespace andp::test {
extern std::atomic<std::size_t> g_allocations;
// Number of allocations performed while running fn.
template <typename Fn>
std::size_t count_allocations(Fn&& fn) {
  const std::size_t before = g_allocations.load();
  fn();
  return g_allocations.load() - before;
}
}  // namespace andp::test
