#pragma once
// Open-loop rollouts of any learned first-order system xdot_c = f(x) (ANDP, behaviour cloning, SEDS).
// Units: time in seconds, the state in whatever units the field was trained on. Only the controlled part
// x_c (the first controlled_dim() entries) is integrated; the non-controlled part x_nc is held at its start
// value, since a rollout has no simulator to tell it how x_nc evolves.
#include <cstdint>
#include <stdexcept>

#include "andp/core/velocity_field.hpp"
#include "common/config_json.hpp"

namespace andp {

enum class Integrator { kEuler, kRk4 };
ANDP_ENUM_JSON(Integrator, {Integrator::kEuler, "euler"}, {Integrator::kRk4, "rk4"})

// The longest rollout stored (its states are kept: 10^7 steps of a 2-D state are 240 MB).
inline constexpr int kMaxRolloutSteps = 10'000'000;
inline constexpr std::int64_t kMaxRolloutValues = 50'000'000;

struct RolloutConfig {
  double dt = 0.01;      // s, integration step
  int max_steps = 3000;  // at most kMaxRolloutSteps
  Integrator integrator = Integrator::kEuler;
  // Stop early once |x_c - attractor| < stop_radius (0 = never). Needs field.attractor() to be non-empty.
  double stop_radius = 0.0;
};
ANDP_CONFIG_JSON(RolloutConfig, dt, max_steps, integrator, stop_radius)

struct Rollout {
  Vec t;                       // (steps+1), s, t(0) = 0
  Mat x;                       // d x (steps+1): full state per column, x_nc held at its start value
  bool stopped_early = false;  // true when the rollout ended because it came within stop_radius
};

// Scratch space for integrate_step, sized once for a field so the control loop never allocates.
struct RolloutWorkspace {
  RolloutWorkspace() = default;
  explicit RolloutWorkspace(const VelocityField& field) { resize(field.state_dim(), field.controlled_dim()); }
  void resize(int state_dim, int controlled_dim);

  Vec k1, k2, k3, k4;  // d_c, stage velocities
  Vec stage;           // d, state at an intermediate RK4 stage (x_nc copied from x)
};

// Integrates the whole trajectory from x0: a state, or for a LiftedField (a DMP) also a point of its demo
// coordinates, which starts the rollout at lift(x0) (Rollout::x then holds the lifted states). Throws
// std::invalid_argument naming the offending field for a bad x0 (dimension, NaN/Inf) or config,
// std::runtime_error with the step number if the state turns non-finite.
Rollout rollout(VelocityField& field, const Vec& x0, const RolloutConfig& cfg);

// The one Euler / classical RK4 update, on the controlled rows of x: one state (a vector) or one state per
// column (a block of a batch). velocity(s, k) writes the controlled velocity of each column of s into k
// (d_c rows). The stage states carry x_nc unchanged: the field sees the same non-controlled context at every
// stage. Every rollout of the suite, single or batched, integrates through this function, so that a batched
// integrator cannot drift from the single-state one.
template <class Velocity, class X, class Stage, class K>
void integrator_update(Integrator integrator, double dt, Velocity&& velocity, X&& x, Stage&& stage, K&& k1,
                       K&& k2, K&& k3, K&& k4) {
  const Eigen::Index dc = k1.rows();
  switch (integrator) {
    case Integrator::kEuler:
      velocity(x, k1);
      x.topRows(dc).noalias() += dt * k1;
      return;
    case Integrator::kRk4:
      stage = x;
      velocity(x, k1);
      stage.topRows(dc) = x.topRows(dc) + (0.5 * dt) * k1;
      velocity(stage, k2);
      stage.topRows(dc) = x.topRows(dc) + (0.5 * dt) * k2;
      velocity(stage, k3);
      stage.topRows(dc) = x.topRows(dc) + dt * k3;
      velocity(stage, k4);
      x.topRows(dc).noalias() += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      return;
  }
  throw std::invalid_argument("integrate_step: unknown integrator");
}

// One integration step in place, x <- x + dt f(x) (Euler) or the classical RK4 update, on x_c only.
// The allocation-free core for control loops: `ws` must be sized for the field (std::invalid_argument if
// not, or if x has the wrong dimension). Does not check finiteness: the caller decides what to do.
void integrate_step(VelocityField& field, Integrator integrator, double dt, VecRef x, RolloutWorkspace& ws);

}  // namespace andp
