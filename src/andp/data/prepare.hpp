#pragma once
// Training data from demonstrations in one call: the attractor, the velocities and the stacked arrays,
// always in the one order that is right.
//
// The order matters: estimate_velocities() trims the motionless head and tail, and a demo that slows down
// smoothly loses its slow final approach with the tail, so its last kept point can lie short of where it
// ended. The attractor is therefore the mean *recorded* end point, taken before the velocities are
// estimated; the arrays are stacked after, from the trimmed demos, so that every velocity column pairs with
// its state column.
#include <optional>
#include <vector>

#include "andp/data/demonstrations.hpp"

namespace andp {

struct PreparedData {
  Mat x;                            // d x M states of all demos (trimmed), in demo order
  Mat xdot;                         // d_c x M velocities, column m pairs with x column m
  std::vector<int> demo_of_sample;  // M entries: index into demos.demos
  Vec attractor;                    // d_c
  DemoSet demos;                    // the demos as trained on: trimmed, with their velocities
};

// 1. attractor = `attractor` if given, else mean_final_point of the demos as recorded;
// 2. velocities estimated with `velocity` (which may trim); std::nullopt keeps the velocities the demos
//    carry (a data set that records them, LASA);
// 3. x, xdot stacked from the result.
// Throws what those steps throw (bad controlled_dim, a demo that never moves, velocities missing), and
// std::invalid_argument if a given attractor does not have controlled_dim entries.
PreparedData prepare(DemoSet demos, int controlled_dim, const std::optional<VelocityConfig>& velocity,
                     const std::optional<Vec>& attractor = std::nullopt);

}  // namespace andp
