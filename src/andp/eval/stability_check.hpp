#pragma once
// Part (b) of the stability certificate, and an empirical stability check for any policy.
//
// (b) The numerical check of the implementation: RK4 rollouts from random starts in a box around the data
// (3x its extent by default), with dt <= kStepResolution / sigma so that the integrator resolves the
// fastest system, over a horizon covering t_guaranteed; V = |R e|^2 must not increase by more than the
// integrator's error allows (v_increase_tolerance) and every start must end within the radius.
// A step whose V increase exceeds the tolerance is integrated again in 16 and then 256 substeps: an
// increase that vanishes is the integrator's (e.g. at a ReLU kink of the network, where RK4's local error
// is O(h^2) rather than O(h^5)); one that persists is a defect of the field.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "andp/eval/check_starts.hpp"
#include "andp/eval/rollout.hpp"
#include "common/config_json.hpp"

namespace andp {

class BatchStepper;

// Substep counts tried on a step whose V increase exceeds the tolerance, coarsest first.
inline constexpr int kRefinementSubsteps[] = {16, 256};

struct StabilityCheckConfig {
  int starts = 1000;       // random initial states
  double box_scale = 3.0;  // the box is the data's bounding box scaled by this about its centre
  // Simulated seconds per rollout. 0: certify() takes kHorizonFactor x t_guaranteed, check_stability 10 s.
  double horizon = 0;
  // Step [s]. 0: certify() takes kStepResolution / sigma, check_stability 0.01 s.
  double dt = 0;
  double converge_fraction = 0.01;  // converged if |x_c - x*| < converge_fraction * data extent at the end
  int max_steps = 0;                // cap on the steps of one rollout; 0 = none (the horizon decides)
  Integrator integrator = Integrator::kRk4;  // check_stability only: certify() always uses RK4
  // Largest V increase of one step relative to V before it that is not a defect; < 0: derived from the
  // integrator's local error at kStepResolution (v_increase_tolerance).
  double v_tolerance = -1;
  // Stop a rollout once the sublevel set of V = |R e|^2 it is in lies inside the radius
  // (|R e| <= sigma_min(R) r). Sound only where V provably cannot grow (certify() sets it); otherwise a
  // rollout runs until |e| < r / 100.
  bool stop_inside_radius = false;
  uint64_t seed = 1;
};
ANDP_CONFIG_JSON(StabilityCheckConfig, starts, box_scale, horizon, dt, converge_fraction, max_steps,
                 integrator, v_tolerance, stop_inside_radius, seed)

// Per-step bound on V_{k+1} / V_k - 1 from the integrator's local error at resolution c = dt sigma (see
// the derivation in stability_check.cpp).
double v_increase_tolerance(Integrator integrator, double c);

struct StabilityCheck {
  int starts = 0, converged = 0, monotone = 0, diverged = 0;
  int refined_steps = 0;            // steps whose V increase beyond the tolerance vanished when subdivided
  double worst_final_distance = 0;  // over all starts
  double worst_v_increase = 0;      // max over starts and steps of V_{k+1} / V_k - 1; <= 0 is monotone
  double v_tolerance = 0;           // the tolerance applied to it
  double radius = 0, dt = 0, horizon = 0;
  Integrator integrator = Integrator::kRk4;
  double step_resolution = 0;      // dt * sigma (ANDP; 0 where sigma is unknown)
  bool dt_resolves = false;        // dt <= kStepResolution / sigma (ANDP)
  bool step_within_bound = false;  // dt below the certified Euler bound (ANDP)
  bool metric_used = false;        // V measured as |R e|^2 with a non-identity R
  double seconds = 0;
};

// Rollouts of any policy from sample_starts(data, ...) (x_nc entries are sampled in the same box and held).
// `attractor` is the x_c target; V = |lyapunov_factor (x_c - x*)|^2 (empty: the identity). For a policy
// without a stability proof (BC) this is an empirical check with a plain horizon.
StabilityCheck check_stability(VelocityField& field, const Mat& data, const Vec& attractor,
                               const StabilityCheckConfig& cfg, const Mat& lyapunov_factor = Mat());
// The same on the lanes of `stepper` (the dynamics of `field`, batched); `field`, one sample at a time,
// subdivides suspect steps. For the certificate, whose state-ANDP rollouts are batched.
StabilityCheck check_stability(BatchStepper& stepper, VelocityField& field, const Mat& data,
                               const Vec& attractor, const StabilityCheckConfig& cfg,
                               const Mat& lyapunov_factor);
// Throws std::invalid_argument naming the field of `cfg` that no check can run with.
void validate(const StabilityCheckConfig& cfg);

nlohmann::json to_json(const StabilityCheck& c);
std::string to_text(const StabilityCheck& c);

}  // namespace andp
