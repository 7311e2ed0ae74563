#include "andp/eval/certificate.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/eval/batch_stepper.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp {

namespace {

// The typical size of x_c in the data the network was normalised on (|std| over the controlled entries), 0
// when the network does not record it (no normalisation fitted: the identity map).
double normalisation_scale(const AndpModel& model) {
  const int dc = model.config().controlled_dim;
  if (const auto* mlp = dynamic_cast<const Mlp*>(&model.network())) {
    const bool fitted = !mlp->input_shift().isZero(0.0) || !mlp->input_scale().isOnes(0.0);
    return fitted ? mlp->input_scale().head(dc).cwiseInverse().norm() : 0.0;
  }
  if (const auto* cnn = dynamic_cast<const Cnn*>(&model.network())) {
    const bool fitted = !cnn->xc_mean().isZero(0.0) || !cnn->xc_std().isOnes(0.0);
    return fitted ? cnn->xc_std().norm() : 0.0;
  }
  return 0;
}

// Why a check that passed would prove nothing, or "" when it is meaningful: numbers that over- or underflow
// (eps = 1e300 gives sigma^2 = inf, an Euler bound of 0 and a horizon of 1e-299 s), or a start box shrunk
// onto the attractor, far below the data the model was trained on.
std::string vacuity(const Vec& attractor, double scale, const MatrixCertificate& m, const StabilityCheck& e) {
  std::ostringstream why;
  why << std::setprecision(4);
  const auto normal = [](double v) { return std::isnormal(v) && v > 0; };
  if (m.premise && (!normal(m.sigma * m.sigma) || !normal(m.euler_step_bound) || !normal(1 / m.sigma)))
    why << "the systems' scale is outside double precision (mu = " << m.mu << ", sigma = " << m.sigma
        << " 1/s, Euler bound " << m.euler_step_bound << " s); ";
  if (!normal(e.dt) || !normal(e.horizon) || !normal(e.radius))
    why << "degenerate check: dt " << e.dt << " s, horizon " << e.horizon << " s, radius " << e.radius
        << "; ";
  const double magnitude = attractor.lpNorm<Eigen::Infinity>();
  if (e.radius < kMinRelativeRadius * magnitude)
    why << "the radius r = " << e.radius << " is below " << kMinRelativeRadius
        << " x |x*| = " << kMinRelativeRadius * magnitude
        << ": the start box has collapsed onto the attractor; ";
  const double box = 2 * m.farthest_start;
  if (scale > 0 && box < kMinBoxToDataScale * scale)
    why << "the start box (R0 = " << m.farthest_start << ") is below " << kMinBoxToDataScale
        << " of the data scale the network was normalised on (" << scale << "): it does not cover the data; ";
  std::string out = why.str();
  if (out.size() >= 2) out.resize(out.size() - 2);
  return out;
}

// The rollouts of part (b) for the systems of part (a): RK4, stopped inside the radius, with the step
// resolving the fastest system and a horizon covering the guaranteed time, capped by the step budget.
struct CheckRun {
  StabilityCheckConfig cfg;
  bool have_sigma = false, capped = false;
  double resolution = 0;           // dt * sigma (0 where sigma is unknown)
  double needed = 0, allowed = 0;  // steps per rollout: what the horizon needs, what the budget allows
};

CheckRun plan_run(const MatrixCertificate& m, const StabilityCheckConfig& cfg) {
  CheckRun p;
  StabilityCheckConfig& run = p.cfg;
  run = cfg;
  run.integrator = Integrator::kRk4;  // the tolerance below is RK4's
  run.stop_inside_radius = true;      // sound: inside the sublevel set V cannot grow (part (a))
  p.have_sigma = m.sigma > 0 && std::isfinite(m.sigma);
  if (run.dt <= 0) run.dt = p.have_sigma ? kStepResolution / m.sigma : 0.01;
  if (run.horizon <= 0)
    run.horizon =
        std::isfinite(m.guaranteed_time) ? std::max(kHorizonFactor * m.guaranteed_time, 10 * run.dt) : 10.0;
  p.resolution = p.have_sigma ? run.dt * m.sigma : 0.0;
  if (run.v_tolerance < 0) run.v_tolerance = v_increase_tolerance(Integrator::kRk4, p.resolution);
  // Bounded time: rollouts are capped at the step budget's share (part (a) stands as computed). Rollouts stop
  // once inside the radius, so most checks end long before the cap; one that reaches it unconverged is
  // reported as not checked, not as a defect.
  p.needed = std::ceil(run.horizon / run.dt - 1e-9);
  p.allowed = run.max_steps > 0 ? run.max_steps
                                : std::min(kCheckStepsPerRollout, std::floor(kCheckStepBudget / run.starts));
  p.capped = !(p.needed <= p.allowed);
  if (p.capped) run.max_steps = static_cast<int>(std::min(p.allowed, 2e9));
  return p;
}

// Why the certificate did not pass ("" when it did).
std::string failure_reason(const Certificate& c, const CheckRun& p, const StabilityCheckConfig& cfg,
                           const std::string& vacuous) {
  const MatrixCertificate& m = c.matrices;
  const StabilityCheck& e = c.empirical;
  std::ostringstream why;
  why << std::setprecision(4);
  if (!vacuous.empty()) why << "nothing was certified: " << vacuous << "; ";
  if (!m.positive_definite) why << "mu = " << m.mu << " <= 0: some A_i + A_i^T is not positive definite; ";
  if (!std::isfinite(m.metric_condition)) why << "the metric R is singular; ";
  if (e.monotone < e.starts)
    why << e.starts - e.monotone << "/" << e.starts << " starts had a V increase beyond the tolerance "
        << e.v_tolerance << " that persisted under " << kRefinementSubsteps[1] << " substeps (worst "
        << e.worst_v_increase << "): the policy is not the certified field; ";
  if (c.over_budget) {
    why << "not checked: the horizon " << p.cfg.horizon << " s at dt " << p.cfg.dt << " s needs " << p.needed
        << " steps per rollout, above the budget of " << p.allowed << " ("
        << (cfg.max_steps > 0 ? "--max-steps" : "at most 1e5 per rollout and 1e8 over all starts")
        << "), and " << e.starts - e.converged << "/" << e.starts
        << " starts were not within r = " << e.radius << " after the budget's " << e.horizon
        << " s (guaranteed time " << m.guaranteed_time << " s; mu = " << m.mu << " 1/s); ";
  } else if (e.converged < e.starts) {
    why << e.starts - e.converged << "/" << e.starts << " starts not within r = " << e.radius << " after "
        << e.horizon << " s";
    why << (e.horizon < m.guaranteed_time ? " (below the guaranteed time: raise the horizon); " : "; ");
  }
  if (e.diverged) why << e.diverged << " starts diverged; ";
  if (!c.passed && !e.dt_resolves)
    why << "dt = " << e.dt << " s is above the resolution bound " << kStepResolution
        << " / sigma: the integrator, not the policy, may be at fault; ";
  std::string reason = why.str();
  if (reason.size() >= 2) reason.resize(reason.size() - 2);
  return reason;
}

// Parts (a) and (b) for any model of the form xdot = sum_i w_i(x) A_i (x* - x): `matrices` is part (a),
// `scale` the data scale its network was normalised on (0: none), for the vacuity test.
Certificate certify_with(const MatrixCertificate& matrices, const Vec& attractor, double scale,
                         BatchStepper* stepper, VelocityField& policy, const Mat& data,
                         const StabilityCheckConfig& cfg) {
  if (policy.controlled_dim() != attractor.size())
    throw std::invalid_argument("certify: the policy's controlled_dim does not match the model's");
  validate(cfg);
  if (!data.allFinite()) throw std::invalid_argument("certify: the data box holds a non-finite value");
  Certificate c;
  MatrixCertificate& m = c.matrices;
  m = matrices;
  add_guaranteed_time(m, data, attractor, cfg);

  const CheckRun p = plan_run(m, cfg);
  FieldStepper one(policy, p.cfg.integrator);
  c.empirical = check_stability(stepper ? *stepper : one, policy, data, attractor, p.cfg, m.metric);
  c.empirical.step_resolution = p.resolution;
  c.empirical.dt_resolves = p.have_sigma && p.resolution <= kStepResolution * (1 + 1e-12);
  c.empirical.step_within_bound = c.empirical.dt < m.euler_step_bound;

  const StabilityCheck& e = c.empirical;
  // Capped short of the horizon, with starts not yet within the radius and no defect seen: not checked.
  c.over_budget = p.capped && e.converged < e.starts && e.monotone == e.starts && e.diverged == 0;
  const std::string vacuous = vacuity(attractor, scale, m, e);
  c.passed =
      m.premise && e.diverged == 0 && e.converged == e.starts && e.monotone == e.starts && vacuous.empty();
  c.reason = failure_reason(c, p, cfg, vacuous);
  return c;
}

}  // namespace

void add_guaranteed_time(MatrixCertificate& c, const Mat& data, const Vec& attractor,
                         const StabilityCheckConfig& cfg) {
  c.farthest_start = farthest_start(data, attractor, cfg.box_scale);
  c.radius = convergence_radius(data, static_cast<int>(attractor.size()), cfg.converge_fraction);
  c.guaranteed_time = guaranteed_time(c.mu, c.metric_condition, c.farthest_start, c.radius);
}

Certificate certify(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  AndpStatePolicy policy(model);
  AndpStepper stepper(*model, Integrator::kRk4, kAndpLanes);
  return certify_with(certify_matrices(*model), model->attractor(), normalisation_scale(*model), &stepper,
                      policy, data, cfg);
}

namespace {
// SEDS and LPV-DS: the matrix part from the model, the rollouts on its own policy (no input normalisation).
template <class MixtureModel>
Certificate certify_mixture(const MixtureModel& model, const Mat& data, const StabilityCheckConfig& cfg) {
  auto policy = model.make_policy();
  return certify_with(certify_matrices(model), model.attractor(), 0.0, nullptr, *policy, data, cfg);
}
}  // namespace

Certificate certify(const std::shared_ptr<const SedsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  return certify_mixture(*model, data, cfg);
}

Certificate certify(const std::shared_ptr<const LpvdsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  return certify_mixture(*model, data, cfg);
}

Certificate certify(const AndpModel& model, VelocityField& policy, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  if (policy.controlled_dim() != model.config().controlled_dim)
    throw std::invalid_argument("certify: the policy's controlled_dim does not match the model's");
  return certify_with(certify_matrices(model), model.attractor(), normalisation_scale(model), nullptr, policy,
                      data, cfg);
}

nlohmann::json to_json(const Certificate& c) {
  return {{"matrices", to_json(c.matrices)},
          {"empirical", to_json(c.empirical)},
          {"passed", c.passed},
          {"over_budget", c.over_budget},
          {"reason", c.reason}};
}

std::string to_text(const Certificate& c) {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "stability certificate: " << (c.passed ? "PASSED" : c.over_budget ? "NOT CHECKED" : "FAILED") << "\n";
  os << "(a) proof: V = |R (x_c - x*)|^2 decreases at rate >= 2 mu along the continuous flow\n"
     << to_text(c.matrices);
  os << "(b) numerical check of the implementation";
  if (c.matrices.guaranteed_time > 0 && std::isfinite(c.matrices.guaranteed_time))
    os << " (horizon " << c.empirical.horizon / c.matrices.guaranteed_time << " x the guaranteed time)";
  os << ": " << to_text(c.empirical);
  if (!c.passed) os << (c.over_budget ? "NOT CHECKED: " : "FAILED: ") << c.reason << "\n";
  return os.str();
}

}  // namespace andp
