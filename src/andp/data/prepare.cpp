#include "andp/data/prepare.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace andp {

PreparedData prepare(DemoSet demos, int controlled_dim, const std::optional<VelocityConfig>& velocity,
                     const std::optional<Vec>& attractor) {
  PreparedData p;
  if (attractor) {
    if (attractor->size() != controlled_dim)
      throw std::invalid_argument("prepare: the attractor has " + std::to_string(attractor->size()) +
                                  " entries, the controlled part " + std::to_string(controlled_dim));
    p.attractor = *attractor;
  } else {
    p.attractor = mean_final_point(demos, controlled_dim);  // before trimming: the recorded ends
  }
  if (velocity) estimate_velocities(demos, controlled_dim, *velocity);
  TrainingData stacked = stack(demos, controlled_dim);
  p.x = std::move(stacked.x);
  p.xdot = std::move(stacked.xdot);
  p.demo_of_sample = std::move(stacked.demo_of_sample);
  p.demos = std::move(demos);
  return p;
}

}  // namespace andp
