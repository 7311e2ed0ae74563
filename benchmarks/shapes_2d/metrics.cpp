#include "shapes_2d/shapes_2d.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace andp::bench::shapes_2d {

nlohmann::json score_json(const EvaluationReport& r) {
  // NaN velocity errors: a DMP's, which has no velocity at a state.
  const auto velocity_metric = [](double v) {
    return std::isnan(v) ? nlohmann::json(kNotApplicable) : nlohmann::json(v);
  };
  return {{"seds_error", velocity_metric(r.seds_error)},
          {"velocity_rmse", velocity_metric(r.velocity_rmse)},
          {"dtw_per_point", r.dtw_per_point},
          {"frechet", r.frechet},
          {"final_distance", r.final_distance},
          {"converged", r.converged},
          {"demos", r.demos.size()}};
}

nlohmann::json stability_extras(const MethodFit& fit, Mat& lyapunov_factor) {
  if (const auto andp = std::dynamic_pointer_cast<AndpModel>(fit.model)) {
    const MatrixCertificate mc_cert = certify_matrices(*andp);
    lyapunov_factor = andp->metric();
    return {{"positive_definite", mc_cert.positive_definite},
            {"mu", mc_cert.mu},
            {"euler_step_bound", mc_cert.euler_step_bound}};
  }
  if (const auto lpvds = std::dynamic_pointer_cast<LpvdsModel>(fit.model)) {
    const MatrixCertificate mc_cert = certify_matrices(*lpvds);
    lyapunov_factor = mc_cert.metric;  // V = |R (x - x*)|^2, P = R^T R
    return {{"positive_definite", mc_cert.positive_definite},
            {"mu", mc_cert.mu},
            {"euler_step_bound", mc_cert.euler_step_bound},
            {"components", fit.summary.at("components")}};
  }
  if (fit.summary.contains("feasible")) return {{"feasible", fit.summary.at("feasible")}};
  return nlohmann::json::object();
}

namespace {

// far_check for a LiftedField: the same starts, integrator, step and horizon, one rollout at a time.
StabilityCheck far_check_lifted(const StabilityCheckConfig& cfg, VelocityField& policy, const Mat& x,
                                const Vec& attractor) {
  const auto t0 = std::chrono::steady_clock::now();
  StabilityCheck r;
  r.radius = convergence_radius(x, static_cast<int>(x.rows()), cfg.converge_fraction);
  r.dt = cfg.dt;
  r.horizon = cfg.horizon;
  r.integrator = cfg.integrator;
  r.v_tolerance = 1e-12;  // V's rounding
  const Mat starts = sample_starts(x, cfg.box_scale, cfg.starts, cfg.seed);
  RolloutConfig rc;
  rc.dt = cfg.dt;
  rc.max_steps = static_cast<int>(std::ceil(cfg.horizon / cfg.dt));
  rc.integrator = cfg.integrator;
  for (Eigen::Index k = 0; k < starts.cols(); ++k) {
    ++r.starts;
    Rollout path;
    try {
      path = rollout(policy, starts.col(k), rc);
    } catch (const std::runtime_error&) {
      ++r.diverged;
      r.worst_final_distance = std::numeric_limits<double>::infinity();
      continue;
    }
    const Mat e = path.x.topRows(x.rows()).colwise() - attractor;
    const Vec v = e.colwise().squaredNorm().transpose();
    double worst = 0;
    for (Eigen::Index i = 1; i < v.size(); ++i)
      if (v(i - 1) > 0) worst = std::max(worst, v(i) / v(i - 1) - 1);
    r.worst_v_increase = std::max(r.worst_v_increase, worst);
    r.monotone += worst <= r.v_tolerance;
    const double final_distance = std::sqrt(v(v.size() - 1));
    r.converged += final_distance < r.radius;
    r.worst_final_distance = std::max(r.worst_final_distance, final_distance);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

StabilityCheck far_check(const Settings& s, VelocityField& policy, const Mat& x, const Vec& attractor,
                         uint64_t seed, const Mat& lyapunov_factor) {
  StabilityCheckConfig scfg;
  scfg.starts = s.far_starts;
  scfg.horizon = s.far_horizon;
  scfg.dt = 0.01;
  scfg.seed = seed;
  if (dynamic_cast<const LiftedField*>(&policy)) return far_check_lifted(scfg, policy, x, attractor);
  return check_stability(policy, x, attractor, scfg, lyapunov_factor);
}

}  // namespace andp::bench::shapes_2d
