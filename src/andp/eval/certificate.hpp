#pragma once
// Stability certificate of a trained ANDP in two parts, and an empirical stability check for any policy.
//
// (a) The proof. The certified systems A_i act on y = R e (e = x_c - x*, R the model's Lyapunov metric,
// the identity unless learned_metric). With mu = min_i lambda_min(A_i + A_i^T) / 2 and
// sigma = max_i |A_i|_2, every convex combination M = sum_i w_i A_i has y^T M y >= mu |y|^2 and
// |M y| <= sigma |y|. Hence, for V = |R e|^2 = |y|^2:
//   - continuous time: dV/dt = -2 y^T M y <= -2 mu V, so |e(t)| <= cond(R) exp(-mu t) |e(0)| and every start
//     within R0 of x* is within r after t_guaranteed = ln(cond(R) R0 / r) / mu;
//   - Euler with step h (Euler in x is Euler in y, R being constant):
//     |y_{k+1}|^2 <= (1 - 2 h mu + h^2 sigma^2) |y_k|^2 < |y_k|^2 for 0 < h < 2 mu / sigma^2.
// (b) The numerical check of the implementation: RK4 rollouts from random starts in a box around the data
// (3x its extent by default), with dt <= kStepResolution / sigma so that the integrator resolves the
// fastest system, over a horizon covering t_guaranteed; V = |R e|^2 must not increase by more than the
// integrator's error allows (v_increase_tolerance) and every start must end within the radius.
// A step whose V increase exceeds the tolerance is integrated again in 16 and then 256 substeps: an
// increase that vanishes is the integrator's (e.g. at a ReLU kink of the network, where RK4's local error
// is O(h^2) rather than O(h^5)); one that persists is a defect of the field.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/eval/rollout.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "common/config_json.hpp"

namespace andp {

// dt * sigma of the certificate's RK4 rollouts: the step resolves the fastest system's time scale 1/sigma.
inline constexpr double kStepResolution = 0.25;
// Default horizon of the certificate's rollouts, relative to the guaranteed time.
inline constexpr double kHorizonFactor = 1.5;
// A certificate is refused as vacuous (it would prove nothing) when its radius is below kMinRelativeRadius x
// |x*|_inf (a start box collapsed onto the attractor), when the start box is below kMinBoxToDataScale of the
// data scale the network was normalised on, or when mu, sigma, the step or the horizon leave double's
// normal range (a model with eps = 1e300).
inline constexpr double kMinRelativeRadius = 1e-6;
// The numerical check's budget: at most kCheckStepsPerRollout steps per rollout and kCheckStepBudget over
// all its rollouts (about 50 s for 1000 starts of a small state ANDP, at 0.5 us per batched RK4 step).
// Where the horizon needs more (a tiny mu makes the guaranteed time, and with it the horizon, huge; a huge
// sigma the step tiny), the rollouts stop at the budget; starts not within the radius by then make the
// certificate NOT CHECKED (over_budget), never PASSED, instead of an integration of hours.
// StabilityCheckConfig::max_steps, when set, replaces the per-rollout budget.
inline constexpr double kCheckStepsPerRollout = 1e5;
inline constexpr double kCheckStepBudget = 1e8;
inline constexpr double kMinBoxToDataScale = 1e-3;

struct MatrixCertificate {
  std::vector<double> lambda_min_sym;  // lambda_min(A_i + A_i^T) per certified system (> 0 required)
  std::vector<double> spectral_norm;   // |A_i|_2 per system
  double mu = 0, sigma = 0;            // [1/s]
  double euler_step_bound = 0;         // 2 mu / sigma^2 [s]
  Mat metric;                          // R (d_c x d_c), the identity unless learned_metric
  double metric_condition = 1;         // cond(R) = sigma_max(R) / sigma_min(R)
  double metric_sigma_min = 1;         // sigma_min(R)
  bool positive_definite = false;      // every A_i + A_i^T positive definite
  bool premise = false;                // positive_definite and cond(R) finite: the proof applies
  // Filled by certify() / add_guaranteed_time() from the start box (0 until then):
  double farthest_start = 0;   // R0 = max |x_c - x*| over the start box's corners
  double radius = 0;           // r = converge_fraction x the data's extent
  double guaranteed_time = 0;  // ln(cond(R) R0 / r) / mu [s] (0 if cond(R) R0 <= r)
};

MatrixCertificate certify_matrices(const AndpModel& model);
// SEDS (xdot = sum_k h_k(x) A_k (x - x*)) is of the same form with the systems -A_k and R = I: every
// A_k + A_k^T negative definite makes V = |x - x*|^2 decrease at rate >= 2 mu, mu = min_k
// lambda_min(-(A_k + A_k^T)) / 2, with the same Euler bound and guaranteed time.
class SedsModel;
MatrixCertificate certify_matrices(const SedsModel& model);
// LPV-DS (xdot = sum_k gamma_k(x) A_k (x - x*), A_k^T P + P A_k negative definite): in y = R (x - x*),
// P = R^T R (R the upper Cholesky factor), the systems are S_k = -R A_k R^-1 with S_k + S_k^T =
// -R^-T (A_k^T P + P A_k) R^-1 positive definite: the ANDP's proof in the metric R.
class LpvdsModel;
MatrixCertificate certify_matrices(const LpvdsModel& model);

// ln(metric_condition * farthest_start / radius) / mu, 0 when the right side is not positive; +inf when
// mu <= 0 (no guarantee).
double guaranteed_time(double mu, double metric_condition, double farthest_start, double radius);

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
// the derivation in certificate.cpp).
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

// The starts of the checks: column k holds start k, entries uniform in box_scale x the bounding box of
// `data` (d x M) about its centre, drawn in order from mt19937_64(seed) (a degenerate extent gets a
// small box). Exposed so that tests can reproduce them.
Mat sample_starts(const Mat& data, double box_scale, int count, uint64_t seed);
// The radius of the checks: converge_fraction x |extent of data's first controlled_dim rows|.
double convergence_radius(const Mat& data, int controlled_dim, double converge_fraction);
// R0: the largest |x_c - attractor| over the corners of box_scale x the data's bounding box.
double farthest_start(const Mat& data, const Vec& attractor, double box_scale);

// Rollouts of any policy from sample_starts(data, ...) (x_nc entries are sampled in the same box and held).
// `attractor` is the x_c target; V = |lyapunov_factor (x_c - x*)|^2 (empty: the identity). For a policy
// without a stability proof (SEDS, BC) this is an empirical check with a plain horizon.
StabilityCheck check_stability(VelocityField& field, const Mat& data, const Vec& attractor,
                               const StabilityCheckConfig& cfg, const Mat& lyapunov_factor = Mat());

struct Certificate {
  MatrixCertificate matrices;
  StabilityCheck empirical;
  // The premise holds, the numerical check agrees with the proof and the check is not vacuous (see
  // kMinRelativeRadius).
  bool passed = false;
  // The rollouts were capped by kCheckStepBudget (or max_steps) short of the horizon and some start had not
  // reached the radius, with no defect seen: neither PASSED nor FAILED; `reason` says what it would need.
  bool over_budget = false;
  std::string reason;  // why it failed (empty when passed)
};

Certificate certify(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The same with the rollouts run on `policy`, a field built on `model` -- for an image ANDP, the policy with
// one image fixed (FixedImageField): the matrix part holds for every image, the rollouts test one.
// Throws std::invalid_argument when the policy's controlled_dim differs from the model's.
Certificate certify(const AndpModel& model, VelocityField& policy, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The SEDS certificate: part (a) from certify_matrices(SedsModel), part (b) the same RK4 check.
Certificate certify(const std::shared_ptr<const SedsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The LPV-DS certificate: part (a) from certify_matrices(LpvdsModel), part (b) the same RK4 check.
Certificate certify(const std::shared_ptr<const LpvdsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// Fills farthest_start, radius and guaranteed_time of `c` for starts in cfg's box around `data`.
void add_guaranteed_time(MatrixCertificate& c, const Mat& data, const Vec& attractor,
                         const StabilityCheckConfig& cfg);

// Time to converge from random starts: how long a policy takes to come within the radius.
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

nlohmann::json to_json(const MatrixCertificate& c);
nlohmann::json to_json(const StabilityCheck& c);
nlohmann::json to_json(const Certificate& c);
nlohmann::json to_json(const ConvergenceTimes& c);
std::string to_text(const MatrixCertificate& c);
std::string to_text(const Certificate& c);
std::string to_text(const StabilityCheck& c);
std::string to_text(const ConvergenceTimes& c);

}  // namespace andp
