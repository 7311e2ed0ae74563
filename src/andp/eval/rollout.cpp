#include "andp/eval/rollout.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace andp {

void RolloutWorkspace::resize(int state_dim, int controlled_dim) {
  if (controlled_dim <= 0 || state_dim < controlled_dim)
    throw std::invalid_argument("RolloutWorkspace: controlled_dim " + std::to_string(controlled_dim) +
                                " must be in [1, state_dim = " + std::to_string(state_dim) + "]");
  k1.setZero(controlled_dim);
  k2.setZero(controlled_dim);
  k3.setZero(controlled_dim);
  k4.setZero(controlled_dim);
  stage.setZero(state_dim);
}

void integrate_step(VelocityField& field, Integrator integrator, double dt, VecRef x, RolloutWorkspace& ws) {
  const int d = field.state_dim();
  const int dc = field.controlled_dim();
  if (x.size() != d)
    throw std::invalid_argument("integrate_step: x has " + std::to_string(x.size()) +
                                " entries, field.state_dim() = " + std::to_string(d));
  if (ws.k1.size() != dc || ws.k4.size() != dc || ws.stage.size() != d)
    throw std::invalid_argument(
        "integrate_step: workspace not sized for this field (construct it with "
        "RolloutWorkspace(field))");
  const auto velocity = [&field](const auto& state, Vec& k) { field.evaluate(state, k); };
  integrator_update(integrator, dt, velocity, x, ws.stage, ws.k1, ws.k2, ws.k3, ws.k4);
}

Rollout rollout(VelocityField& field, const Vec& x0_given, const RolloutConfig& cfg) {
  const int d = field.state_dim();
  const int dc = field.controlled_dim();
  if (dc <= 0 || d < dc)
    throw std::invalid_argument("rollout: field.controlled_dim() = " + std::to_string(dc) +
                                " must be in [1, state_dim = " + std::to_string(d) + "]");
  const int demo_d = demo_dim(field);
  if (x0_given.size() != d && x0_given.size() != demo_d)
    throw std::invalid_argument(
        "rollout: x0 has " + std::to_string(x0_given.size()) +
        " entries, field.state_dim() = " + std::to_string(d) +
        (demo_d != d ? " (or its demo coordinates, " + std::to_string(demo_d) + ")" : ""));
  for (int i = 0; i < x0_given.size(); ++i)
    if (!std::isfinite(x0_given(i)))
      throw std::invalid_argument("rollout: x0(" + std::to_string(i) + ") is not finite");
  const Vec x0 = x0_given.size() == d ? x0_given : rollout_start(field, x0_given);
  if (!(cfg.dt > 0.0) || !std::isfinite(cfg.dt))
    throw std::invalid_argument("rollout: RolloutConfig.dt = " + std::to_string(cfg.dt) + " must be > 0");
  if (cfg.max_steps <= 0 || cfg.max_steps > kMaxRolloutSteps)
    throw std::invalid_argument("rollout: RolloutConfig.max_steps = " + std::to_string(cfg.max_steps) +
                                " must be in [1, " + std::to_string(kMaxRolloutSteps) + "]");
  if (static_cast<std::int64_t>(cfg.max_steps + 1) * d > kMaxRolloutValues)
    throw std::invalid_argument("rollout: " + std::to_string(cfg.max_steps) + " steps of a " +
                                std::to_string(d) + "-D state are more than " +
                                std::to_string(kMaxRolloutValues) + " values to store");
  if (!(cfg.stop_radius >= 0.0) || !std::isfinite(cfg.stop_radius))
    throw std::invalid_argument("rollout: RolloutConfig.stop_radius = " + std::to_string(cfg.stop_radius) +
                                " must be >= 0 and finite");
  Vec target;
  if (cfg.stop_radius > 0.0) {
    const Vec a = field.attractor();
    // An attractor may be given for x_c alone or for the full state; only x_c is compared. A LiftedField's
    // is of its demo coordinates, the first demo_dim() entries of x_c.
    const int compared = demo_d != d ? demo_d : dc;
    if (a.size() != compared && a.size() != d)
      throw std::invalid_argument("rollout: RolloutConfig.stop_radius > 0 needs field.attractor() of size " +
                                  std::to_string(compared) + ", got size " + std::to_string(a.size()));
    target = a.head(compared);
  }

  Rollout out;
  out.x.resize(d, cfg.max_steps + 1);
  out.t.resize(cfg.max_steps + 1);
  out.x.col(0) = x0;
  out.t(0) = 0.0;
  RolloutWorkspace ws(field);
  Vec x = x0;
  int steps = 0;
  const auto reached = [&](const Vec& s) {
    return cfg.stop_radius > 0.0 && (s.head(target.size()) - target).norm() < cfg.stop_radius;
  };
  if (reached(x)) {
    out.stopped_early = true;
  } else {
    while (steps < cfg.max_steps) {
      integrate_step(field, cfg.integrator, cfg.dt, x, ws);
      ++steps;
      if (!x.allFinite())
        throw std::runtime_error("rollout: state became non-finite at step " + std::to_string(steps) +
                                 " (t = " + std::to_string(steps * cfg.dt) + " s)");
      out.x.col(steps) = x;
      out.t(steps) = steps * cfg.dt;  // multiply, not accumulate: no drift over thousands of steps
      if (reached(x)) {
        out.stopped_early = true;
        break;
      }
    }
  }
  out.x.conservativeResize(Eigen::NoChange, steps + 1);
  out.t.conservativeResize(steps + 1);
  return out;
}

}  // namespace andp
