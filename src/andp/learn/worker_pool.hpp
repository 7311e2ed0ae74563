#pragma once
// A fixed set of threads that run the numbered parts of one job: run(parts, fn) calls fn(0) ... fn(parts -
// 1), each exactly once, spread over the pool's threads and the caller, and returns when all have finished
// (the first exception thrown by a part is rethrown in the caller). Which thread runs which part is not
// fixed, so a caller that wants the same bits on any machine gives every part its own output and combines
// them in part order afterwards (RegressionObjective does): the result then depends on the number of parts,
// never on the number of threads.
//
// A worker between jobs, and the caller waiting for the last part, first spin for a few microseconds
// (kSpinMicroseconds) before they block on the condition variable: a training step hands out
// jobs every ~100 us, and a futex sleep and wake-up per job cost ~13 % of a pouring-sized step.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace andp {

class WorkerPool {
 public:
  // threads <= 1: no extra thread, run() calls every part in the caller, in order.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Not re-entrant: one run() at a time per pool. No heap allocation.
  template <class F>
  void run(int parts, F& fn) {
    run_erased(
        parts, [](void* ctx, int part) { (*static_cast<F*>(ctx))(part); }, &fn);
  }

  // The threads worth using for `parts` parts here: min(parts, the cores this process may use), at least 1.
  static int threads_for(int parts);

 private:
  using Call = void (*)(void*, int);
  void run_erased(int parts, Call call, void* ctx);
  void work_loop();
  void run_parts();  // claims and runs parts of the current job until none is left

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  static constexpr int kSpinMicroseconds = 50;
  // Written under mutex_, read without it only by the spins (which then take the lock and check again).
  std::atomic<std::uint64_t> generation_{0};  // one per job
  bool quit_ = false;
  // The current job, written by run() before it wakes the workers.
  Call call_ = nullptr;
  void* ctx_ = nullptr;
  int parts_ = 0, next_part_ = 0;   // under mutex_
  std::atomic<int> unfinished_{0};  // written under mutex_, as generation_
  std::exception_ptr error_;        // under mutex_
};

}  // namespace andp
