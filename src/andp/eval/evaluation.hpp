#pragma once
// Scores a policy against demonstrations with the metrics of the stable-DS literature (metrics.hpp):
// velocity-field errors at the demo states, and rollout errors of the learned system started at each demo's
// first state. Used by `andp eval` and by the benchmark drivers, so every table computes them the same way.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/data/demonstrations.hpp"
#include "andp/eval/rollout.hpp"
#include "common/config_json.hpp"

namespace andp {

struct EvaluationConfig {
  double dt = 0;                    // rollout step [s]; 0 = the demo's median sample time
  double horizon_factor = 3.0;      // rollout length = horizon_factor x the demo's duration
  double converge_fraction = 0.01;  // converged radius = fraction x the demos' extent (x_c)
  int frechet_points = 200;         // arc-length resampling of both curves before discrete Frechet
  Integrator integrator = Integrator::kEuler;
};
ANDP_CONFIG_JSON(EvaluationConfig, dt, horizon_factor, converge_fraction, frechet_points, integrator)

struct DemoScore {
  int demo_id = 0;
  // Velocity field at the demo states (samples whose demo velocity is non-zero: the SEDS error of a zero
  // demo velocity is undefined). NaN for a LiftedField (a DMP), whose velocity depends on more than the
  // demo state; its rollouts start at lift(x0) and are compared on its demo coordinates.
  double seds_error = 0, velocity_rmse = 0, cosine_error = 0;
  // Rollout from the demo's first state.
  double dtw_per_point = 0, frechet = 0, swept_area = 0;  // swept_area: 2-D only (NaN otherwise)
  double final_distance = 0, time_to_converge = 0;        // time: +inf if it never stays within the radius
  bool converged = false;
  Mat rollout;  // d x steps+1, for plots
};

struct EvaluationReport {
  std::vector<DemoScore> demos;
  double radius = 0;
  // Means over demos (time_to_converge: median, since it may be infinite).
  double seds_error = 0, velocity_rmse = 0, cosine_error = 0, dtw_per_point = 0, frechet = 0, swept_area = 0,
         final_distance = 0, time_to_converge = 0;
  int converged = 0;
};

// `demos` must have velocities estimated for field.controlled_dim(); `attractor` is the x_c target.
EvaluationReport evaluate_on_demos(VelocityField& field, const DemoSet& demos, const Vec& attractor,
                                   const EvaluationConfig& cfg);
nlohmann::json to_json(const EvaluationReport& r);
std::string to_text(const EvaluationReport& r);

}  // namespace andp
