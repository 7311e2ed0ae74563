#include "shapes_2d/shapes_2d.hpp"

#include <memory>

namespace andp::bench::shapes_2d {

nlohmann::json score_json(const EvaluationReport& r) {
  return {
      {"seds_error", r.seds_error}, {"velocity_rmse", r.velocity_rmse},   {"dtw_per_point", r.dtw_per_point},
      {"frechet", r.frechet},       {"final_distance", r.final_distance}, {"converged", r.converged},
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

StabilityCheck far_check(const Settings& s, VelocityField& policy, const Mat& x, const Vec& attractor,
                         uint64_t seed, const Mat& lyapunov_factor) {
  StabilityCheckConfig scfg;
  scfg.starts = s.far_starts;
  scfg.horizon = s.far_horizon;
  scfg.dt = 0.01;
  scfg.seed = seed;
  return check_stability(policy, x, attractor, scfg, lyapunov_factor);
}

}  // namespace andp::bench::shapes_2d
