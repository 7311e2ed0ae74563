#pragma once
// Synthetic LASA-like 2-D point-to-point motions for tests and benchmarks (the LASA data itself may not be
// redistributed). Every demo ends exactly at the origin (0, 0) with exactly zero velocity, in LASA-like
// units (|coordinate| <= 45 before per-demo variation; <= 60 for variation <= 0.05).
//
// A shape is a path p(u), u = 1 - s the fraction of the path still to go (p(0) = 0 exactly). A demo follows
// q(u) = scale * R(angle) * p(u) + u^2 * offset, u = 1 - sigma(w(tau)), tau = t / duration_k in [0, 1],
// sigma the minimum-jerk profile 10 tau^3 - 15 tau^4 + 6 tau^5 (starts and ends at rest: accelerate, then
// decelerate) and w(tau) = tau + skew tau (1 - tau) a per-demo timing warp. Per demo, drawn from
// std::mt19937_64(seed): scale 1 + v N, rotation v N [rad], start offset 30 v N per axis, duration
// (1 + v N) * duration, skew 2 v N, with v = variation and every N a standard normal clipped to +-2.
//
// Shapes (monotone = the Euclidean distance to the origin decreases along the base path, which a quadratic
// Lyapunov function such as ANDP's needs; non-monotone shapes stress it, like LASA's BendedLine):
//   line     straight line from (-45, 30)                                    monotone
//   angle    rounded corner: quadratic Bezier (-45, 40) -> (-45, -5) -> 0    monotone
//   sine     x from -45 to 0 with a decaying sine of 1.5 periods in y       monotone
//   s_shape  an S from (0, 45): x = -25 sin(2 pi u), y = 45 u               NOT monotone
//   c_shape  half ellipse from the top (0, 45) round the left to the origin monotone
//   spiral   2.25 turns inwards, radius 45 u                                monotone (distance = radius)
// Demo ids are 1..demos; state names "x", "y"; xdot holds the exact analytic velocity (2 x T), which
// estimate_velocities overwrites like for loaded data.
#include <cstdint>
#include <string>
#include <vector>

#include "andp/data/demonstrations.hpp"
#include "common/config_json.hpp"

namespace andp {

struct ShapeConfig {
  std::string name = "s_shape";
  int demos = 4;            // >= 1
  int samples = 1000;       // T per demo, >= 3
  double duration = 4.0;    // nominal seconds per demo (each demo varies by the variation), > 0
  double variation = 0.05;  // relative spread between demos, 0 (identical demos) .. 0.25
  uint64_t seed = 1;
};
ANDP_CONFIG_JSON(ShapeConfig, name, demos, samples, duration, variation, seed)

std::vector<std::string> synthetic_shape_names();
// Whether the base path (variation 0) gets strictly closer to the origin all along (see table above).
bool synthetic_shape_is_monotone(const std::string& name);
// Unknown name -> std::invalid_argument listing the names; bad numbers -> std::invalid_argument.
DemoSet make_synthetic_shape(const ShapeConfig& cfg);

}  // namespace andp
