// The control step must not touch the heap: global operator new is replaced in this binary and counts calls
// while counting is switched on; MuJoCo's own allocator (mju_user_malloc) is counted too. Under a sanitizer
// with its own allocator (ASan) the replacement is left out, so that its new/delete checks stay on, and the
// counting tests skip themselves.
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "sim/panda_sim.hpp"
#include "sim/perturbation.hpp"
#include "sim/pouring.hpp"
#include "sim/run_log.hpp"
#include "sim_test_support.hpp"

#include "../sanitizer_allocator.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

[[maybe_unused]] void* counted_alloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}

void* mujoco_counted_malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::aligned_alloc(64, (n + 63) / 64 * 64);
}
void mujoco_free(void* p) { std::free(p); }
}  // namespace

#ifndef ANDP_SANITIZER_ALLOCATOR
void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace andp::sim {
namespace {

#ifdef ANDP_SANITIZER_ALLOCATOR
#define ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS()                                                            \
  GTEST_SKIP() << "allocations are not counted under a sanitizer (it replaces operator new); the Release " \
                  "build runs this check"
#else
#define ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS() (void)0
#endif

struct CountScope {
  CountScope() {
    g_allocations = 0;
    g_counting = true;
  }
  ~CountScope() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

TEST(Allocation, CounterSeesAllocations) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  // The counter works: a vector allocation is counted.
  long n = 0;
  {
    CountScope scope;
    std::vector<double>* v = new std::vector<double>(100);
    n = scope.count();
    delete v;
  }
  EXPECT_GE(n, 2);
}

TEST(Allocation, ControlStepDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  mju_user_malloc = mujoco_counted_malloc;
  mju_user_free = mujoco_free;
  {
    Scene scene(test::model_path("panda.xml"));
    for (TaskMode mode : {TaskMode::kPosition, TaskMode::kTwist}) {
      PandaSimConfig cfg;
      cfg.controller.mode = mode;
      PandaSim sim(scene, cfg);
      PerturbationConfig pc;
      pc.pushes = paper_pushes(0.0);
      pc.position_noise_std = 0.005;
      Perturbation perturbation(pc);
      sim.set_perturbation(&perturbation);
      RunLog log;
      Vector6d twist;
      twist << 0.05, -0.03, 0.02, 0.0, 0.0, 0.1;
      sim.control_step(twist);  // warm-up outside the counted region
      long n = 0;
      {
        CountScope scope;
        for (int k = 0; k < 200; ++k) {
          sim.observe();
          const Eigen::Vector3d seen = perturbation.observe_position(sim.tcp_position());
          log.append(make_row(sim, twist, k));
          twist.head<3>() = 0.1 * (Eigen::Vector3d(0.5, 0.1, 0.5) - seen);
          sim.control_step(twist);
        }
        n = scope.count();
      }
      EXPECT_EQ(n, 0) << "allocations in 200 control steps (mode " << static_cast<int>(mode) << ")";
      EXPECT_EQ(log.size(), 200u);
    }
  }
  mju_user_malloc = nullptr;
  mju_user_free = nullptr;
}

TEST(Allocation, ControlStepWithTheKeepOutBoxBoundDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  PouringSceneConfig sc;
  sc.num_particles = 1;
  PouringScene ps(sc);
  PandaSim sim(ps.scene(), pouring_sim_config());
  sim.reset({0.0, 0.3, 0.0, -1.9, 0.0, 2.2, kPi / 4});
  Vector6d down = Vector6d::Zero();
  down[2] = -0.1;
  sim.control_step(down);  // warm-up outside the counted region
  long n = 0;
  int active = 0;
  {
    CountScope scope;
    for (int k = 0; k < 300; ++k) {
      sim.observe();
      sim.control_step(down);
      active = std::max(active, sim.controller().last_keep_out_active());
    }
    n = scope.count();
  }
  EXPECT_EQ(n, 0) << "allocations in 300 control steps against the keep-out box";
  EXPECT_GT(active, 0);  // the damper did bind
}

}  // namespace
}  // namespace andp::sim
