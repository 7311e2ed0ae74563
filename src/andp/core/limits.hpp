#pragma once
// The sizes the learner accepts. Model files, demo files and options come from users: every size is checked
// against these limits, in 64-bit arithmetic, before anything is allocated, so a 32 KB file cannot ask for
// gigabytes or overflow an int. Each limit is far above anything the project's experiments use.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace andp {

inline constexpr int kMaxControlledDim = 16;  // a pose at most; the stable matrices are fixed-capacity
inline constexpr int kMaxStateDim = 256;      // controlled state plus observations
inline constexpr int kMaxSystems = 1024;      // N linear systems
inline constexpr int kMaxLayerWidth = 16384;  // units in one network layer (a 128x128 image as input)
inline constexpr int kMaxLayers = 64;
inline constexpr std::int64_t kMaxParams = 20'000'000;  // 160 MB of doubles

// a * b, or std::invalid_argument "<what> overflows" when the product is above `limit` (a, b >= 0).
inline std::int64_t checked_product(std::int64_t a, std::int64_t b, std::int64_t limit,
                                    const std::string& what) {
  if (a < 0 || b < 0) throw std::invalid_argument(what + " is negative");
  if (a != 0 && b > limit / a) throw std::invalid_argument(what + " is above " + std::to_string(limit));
  return a * b;
}

// Throws std::invalid_argument "<what> is <n>, above the limit of <limit>" (or "... below 1").
inline void check_size_limit(std::int64_t n, std::int64_t limit, const std::string& what) {
  if (n < 1) throw std::invalid_argument(what + " is " + std::to_string(n) + ", must be >= 1");
  if (n > limit)
    throw std::invalid_argument(what + " is " + std::to_string(n) + ", above the limit of " +
                                std::to_string(limit));
}

}  // namespace andp
