#include "sim/perturbation.hpp"

#include <cmath>
#include <stdexcept>

namespace andp::sim {

std::vector<Push> paper_pushes(double offset) {
  return {Push{offset + 0.0, offset + 0.2, Eigen::Vector3d(-50, -100, -80), Eigen::Vector3d::Zero()},
          Push{offset + 4.0, offset + 4.3, Eigen::Vector3d(0, 100, 100), Eigen::Vector3d::Zero()}};
}

Perturbation::Perturbation(const PerturbationConfig& config) : config_(config), rng_(config.seed) {
  for (size_t i = 0; i < config.pushes.size(); ++i) {
    const Push& p = config.pushes[i];
    if (!std::isfinite(p.start) || !std::isfinite(p.end) || !p.force.allFinite() || !p.torque.allFinite())
      throw std::runtime_error("PerturbationConfig.pushes[" + std::to_string(i) + "]: non-finite value");
    if (p.end < p.start)
      throw std::runtime_error("PerturbationConfig.pushes[" + std::to_string(i) + "]: end " +
                               std::to_string(p.end) + " s before start " + std::to_string(p.start) + " s");
  }
  if (!(config.position_noise_std >= 0) || !std::isfinite(config.position_noise_std))
    throw std::runtime_error("PerturbationConfig.position_noise_std must be finite and >= 0, got " +
                             std::to_string(config.position_noise_std));
}

void Perturbation::apply(const mjModel* model, mjData* data, int body, double t) const {
  if (body < 0 || body >= model->nbody) throw std::runtime_error("Perturbation::apply: bad body id");
  mjtNum* f = data->xfrc_applied + 6 * body;
  for (int k = 0; k < 6; ++k) f[k] = 0;
  for (const Push& p : config_.pushes) {
    if (t >= p.start && t < p.end) {
      for (int k = 0; k < 3; ++k) {
        f[k] += p.force[k];
        f[3 + k] += p.torque[k];
      }
    }
  }
}

Eigen::Vector3d Perturbation::observe_position(const Eigen::Vector3d& p) {
  if (config_.position_noise_std == 0) return p;
  Eigen::Vector3d n;
  for (int k = 0; k < 3; ++k) n[k] = normal_(rng_);
  return p + config_.position_noise_std * n;
}

}  // namespace andp::sim
