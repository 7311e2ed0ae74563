#pragma once
// Disturbances of a simulated run: external pushes on a body for given time windows (mjData::xfrc_applied,
// world frame, applied at the body's centre of mass) and Gaussian noise on the observed TCP position.
#include <random>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Core>

#include "common/config_json.hpp"
#include "common/eigen_json.hpp"

namespace andp::sim {

struct Push {
  double start = 0;                                  // s, inclusive
  double end = 0;                                    // s, exclusive
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // N, world frame
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // Nm, world frame
};
ANDP_CONFIG_JSON(Push, start, end, force, torque)

struct PerturbationConfig {
  std::vector<Push> pushes;
  double position_noise_std = 0;  // m, per axis, on observe_position()
  unsigned long long seed = 0;    // std::mt19937_64 seed of the noise
};
ANDP_CONFIG_JSON(PerturbationConfig, pushes, position_noise_std, seed)

// The pushes of the paper's robot experiments (reference code): [-50, -100, -80] N for 0-0.2 s and
// [0, 100, 100] N for 4-4.3 s. `offset` shifts both windows (s).
std::vector<Push> paper_pushes(double offset = 0);

class Perturbation {
 public:
  // Throws std::runtime_error on a window with end < start, non-finite values or negative noise.
  explicit Perturbation(const PerturbationConfig& config);

  const PerturbationConfig& config() const { return config_; }

  // Sets xfrc_applied of `body` to the sum of the pushes active at time t (zero outside every window).
  void apply(const mjModel* model, mjData* data, int body, double t) const;
  // p plus N(0, std^2) per axis; advances the generator. Returns p unchanged when std == 0.
  Eigen::Vector3d observe_position(const Eigen::Vector3d& p);
  // Restarts the noise sequence from the configured seed.
  void reseed() {
    rng_.seed(config_.seed);
    normal_.reset();
  }

 private:
  PerturbationConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace andp::sim
