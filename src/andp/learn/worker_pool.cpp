#include "andp/learn/worker_pool.hpp"

#include <algorithm>
#include <chrono>

#include <sched.h>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace andp {
namespace {

// Spins while done() is false, for at most WorkerPool::kSpinMicroseconds (a pause instruction lasts 3 to
// 140 cycles depending on the CPU, so the bound is on the clock); the caller checks again under the lock.
template <class Done>
void spin_until(const Done& done, int microseconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(microseconds);
  for (int k = 1; !done(); ++k) {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#else
    std::this_thread::yield();
#endif
    if (k % 32 == 0 && std::chrono::steady_clock::now() > until) return;
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) {
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work_loop(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  start_.notify_all();
  for (auto& w : workers_) w.join();
}

int WorkerPool::threads_for(int parts) {
  // The CPU set (taskset, cgroups, Slurm's binding), not the machine's core count.
  cpu_set_t set;
  int cores = 0;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) cores = CPU_COUNT(&set);
  if (cores < 1) cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, std::min(parts, cores));
}

void WorkerPool::run_parts() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (next_part_ < parts_) {
    const int part = next_part_++;
    lock.unlock();
    std::exception_ptr failure;
    try {
      call_(ctx_, part);
    } catch (...) {
      failure = std::current_exception();
    }
    lock.lock();
    if (failure && !error_) error_ = failure;
    if (--unfinished_ == 0) done_.notify_all();
  }
}

void WorkerPool::work_loop() {
  std::uint64_t seen = 0;
  for (;;) {
    spin_until([&] { return generation_.load(std::memory_order_acquire) != seen; }, kSpinMicroseconds);
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return quit_ || generation_ != seen; });
      if (quit_) return;
      seen = generation_;
    }
    run_parts();
  }
}

void WorkerPool::run_erased(int parts, Call call, void* ctx) {
  if (parts <= 0) return;
  if (workers_.empty() || parts == 1) {
    // As with threads: every part runs, then the first failure is rethrown.
    std::exception_ptr failure;
    for (int p = 0; p < parts; ++p) {
      try {
        call(ctx, p);
      } catch (...) {
        if (!failure) failure = std::current_exception();
      }
    }
    if (failure) std::rethrow_exception(failure);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    call_ = call;
    ctx_ = ctx;
    parts_ = parts;
    next_part_ = 0;
    unfinished_ = parts;
    error_ = nullptr;
    ++generation_;
  }
  start_.notify_all();
  run_parts();
  spin_until([&] { return unfinished_.load(std::memory_order_acquire) == 0; }, kSpinMicroseconds);
  std::exception_ptr failure;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return unfinished_ == 0; });
    failure = error_;
    error_ = nullptr;
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace andp
