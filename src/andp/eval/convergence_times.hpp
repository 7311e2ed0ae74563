#pragma once
// Time to converge from random starts: how long a policy takes to come within the radius of the stability
// check (check_starts.hpp), on the rollout integrator (a state ANDP batched, any field one start at a time).
#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "andp/eval/check_starts.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "common/config_json.hpp"

namespace andp {

struct ConvergenceTimeConfig {
  int starts = 10000;
  double box_scale = 3.0;           // starts as in sample_starts
  double converge_fraction = 0.01;  // radius as in convergence_radius
  double dt = 0;                    // [s]; 0: kStepResolution / sigma if sigma is given, else 0.01 s
  double max_time = 60;             // [s] a start not within the radius by then has not converged
  Integrator integrator = Integrator::kRk4;
  uint64_t seed = 1;
};
ANDP_CONFIG_JSON(ConvergenceTimeConfig, starts, box_scale, converge_fraction, dt, max_time, integrator, seed)

struct ConvergenceTimes {
  int starts = 0, not_converged = 0, diverged = 0;  // diverged (non-finite) starts count as not converged
  // Percentiles over all starts with a start that did not converge at +inf; max over converged starts.
  double p50 = 0, p99 = 0, max = 0;  // [s]
  double radius = 0, dt = 0, max_time = 0, seconds = 0;
};

// The time of each start is interpolated inside the step that crosses the radius (exact for exponential
// decay). `sigma` (> 0) sets the default step from the field's fastest rate (certify_matrices().sigma).
ConvergenceTimes convergence_times(VelocityField& field, const Mat& data, const Vec& attractor,
                                   const ConvergenceTimeConfig& cfg, double sigma = 0);
// The same for a state ANDP (its network sees the full state), several times faster: the starts are
// integrated in batches through AndpModel::forward; sigma comes from certify_matrices(). The same starts
// and steps as convergence_times(AndpStatePolicy(model), ...), equal up to rounding.
ConvergenceTimes convergence_times(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                                   const ConvergenceTimeConfig& cfg);

nlohmann::json to_json(const ConvergenceTimes& c);
std::string to_text(const ConvergenceTimes& c);

}  // namespace andp
