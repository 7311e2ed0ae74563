// libFuzzer target: the demonstration CSV reader (load_demo_csv's parser). Any input must either be refused
// with an exception or give a set that satisfies the reader's own guarantees (validate_demo_set) and on which
// velocity estimation runs; a crash, a sanitizer report, a hang or an accepted set that breaks them is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  andp::DemoSet set;
  try {
    set = andp::parse_demo_csv(std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv");
  } catch (const std::bad_alloc&) {
    std::abort();  // the reader must bound what it allocates before allocating it
  } catch (const std::exception&) {
    return 0;  // refused with a message: what the reader must do with bad input
  }
  try {
    andp::validate_demo_set(set);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_demo_csv accepted a set that validate_demo_set refuses: %s\n", e.what());
    std::abort();
  }
  try {
    andp::VelocityConfig cfg;
    cfg.smoothing_window = 3;
    andp::estimate_velocities(set, set.state_dim(), cfg);
    andp::stack(set, set.state_dim());
  } catch (const std::bad_alloc&) {
    std::abort();
  } catch (const std::exception&) {
    // A demo that never moves is refused while trimming: a message, not a bug.
  }
  return 0;
}
