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
#include <string>
#include <vector>

#include "andp/data/demonstrations.hpp"

namespace andp {

struct PreparedData {
  Mat x;                            // d x M states of all demos (trimmed), in demo order
  Mat xdot;                         // d_c x M velocities, column m pairs with x column m
  std::vector<int> demo_of_sample;  // M entries: index into demos.demos
  Vec attractor;                    // d_c
  DemoSet demos;                    // the demos as trained on: trimmed, with their velocities
  // What a user should know before trusting the fit, one line each (empty when nothing): demos whose
  // recorded end lies farther than kEndPointSpread x the data's extent from the demos' median end point, and
  // an attractor that far from it.
  std::vector<std::string> warnings;
};

// A demo's recorded end farther than this fraction of the data's extent (the diagonal of the controlled
// states' bounding box) from the demos' median end point is named in PreparedData::warnings: the demos may
// not share one goal, and the field will converge to a point some of them do not reach.
inline constexpr double kEndPointSpread = 0.1;
// The range of extents (largest range of a controlled coordinate) prepare() accepts. Some of the learners'
// tolerances are absolute (normalisation floors, optimiser tolerances): fits were measured unchanged from
// 1e-7 to 1e8 and degrade below; data outside is refused with the reason instead of fitted badly.
inline constexpr double kMinDataExtent = 1e-6;
inline constexpr double kMaxDataExtent = 1e8;

// 1. attractor = `attractor` if given, else mean_final_point of the demos as recorded;
// 2. velocities estimated with `velocity` (which may trim); std::nullopt keeps the velocities the demos
//    carry (a data set that records them, LASA);
// 3. x, xdot stacked from the result.
// Throws what those steps throw (bad controlled_dim, a demo that never moves, velocities missing), and
// std::invalid_argument if a given attractor does not have controlled_dim entries or the data's extent is
// outside [kMinDataExtent, kMaxDataExtent] (the message says how to rescale).
PreparedData prepare(DemoSet demos, int controlled_dim, const std::optional<VelocityConfig>& velocity,
                     const std::optional<Vec>& attractor = std::nullopt);

}  // namespace andp
