#include "andp/certificate.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>
#include <stdexcept>

#include "andp/rollout.hpp"

namespace andp {

MatrixCertificate certify_matrices(const AndpModel& model) {
  MatrixCertificate c;
  const int n = model.config().num_systems;
  c.mu = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const Mat a = model.system_matrix(i);
    const Mat sym = a + a.transpose();
    const double lmin = Eigen::SelfAdjointEigenSolver<Mat>(sym).eigenvalues().minCoeff();
    const double norm = Eigen::JacobiSVD<Mat>(a).singularValues()(0);
    c.lambda_min_sym.push_back(lmin);
    c.spectral_norm.push_back(norm);
    c.mu = std::min(c.mu, lmin / 2);
    c.sigma = std::max(c.sigma, norm);
  }
  c.positive_definite = c.mu > 0;
  c.euler_step_bound = c.positive_definite ? 2 * c.mu / (c.sigma * c.sigma) : 0.0;
  return c;
}

StabilityCheck check_stability(VelocityField& field, const Mat& data, const Vec& attractor,
                               const StabilityCheckConfig& cfg, double rate_hint) {
  const auto t0 = std::chrono::steady_clock::now();
  const int d = field.state_dim(), dc = field.controlled_dim();
  if (data.rows() != d || data.cols() < 1) throw std::invalid_argument("stability check: data must be d x M");
  if (attractor.size() != dc) throw std::invalid_argument("stability check: attractor must have d_c entries");
  const Vec lo = data.rowwise().minCoeff(), hi = data.rowwise().maxCoeff();
  const Vec centre = 0.5 * (lo + hi);
  Vec half = 0.5 * cfg.box_scale * (hi - lo);
  const double extent = (hi - lo).head(dc).norm();
  half = half.cwiseMax(1e-3 * std::max(extent, 1e-12));
  StabilityCheck r;
  r.radius = cfg.converge_fraction * extent;
  r.dt = cfg.dt > 0 ? cfg.dt : 0.01;
  const double rate = rate_hint > 0 ? rate_hint : 1.0;
  r.horizon = cfg.horizon > 0 ? cfg.horizon : 10.0 / rate;
  const int steps = std::max(1, std::min(cfg.max_steps, static_cast<int>(std::ceil(r.horizon / r.dt))));
  r.horizon = steps * r.dt;
  std::mt19937_64 rng(cfg.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RolloutWorkspace ws(field);
  Vec x(d);
  for (int s = 0; s < cfg.starts; ++s) {
    for (int k = 0; k < d; ++k) x[k] = centre[k] + half[k] * u(rng);
    const double v0 = (x.head(dc) - attractor).squaredNorm();
    double v_prev = v0, worst = -std::numeric_limits<double>::infinity();
    bool finite = true;
    for (int k = 0; k < steps; ++k) {
      integrate_step(field, cfg.integrator, r.dt, x, ws);
      if (!x.allFinite()) {
        finite = false;
        break;
      }
      const double v = (x.head(dc) - attractor).squaredNorm();
      worst = std::max(worst, (v - v_prev) / std::max(v0, 1e-300));
      v_prev = v;
      if (std::sqrt(v) < 1e-2 * r.radius) break;  // deep inside the radius: nothing left to learn
    }
    ++r.starts;
    if (!finite) {
      ++r.diverged;
      r.worst_final_distance = std::numeric_limits<double>::infinity();
      r.worst_v_increase = std::numeric_limits<double>::infinity();
      continue;
    }
    const double dist = std::sqrt(v_prev);
    r.worst_final_distance = std::max(r.worst_final_distance, dist);
    r.worst_v_increase = s == 0 ? worst : std::max(r.worst_v_increase, worst);
    r.monotone += worst <= 1e-12;  // relative to V0: rounding near the attractor is not an increase
    r.converged += dist < r.radius;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

Certificate certify(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  AndpStatePolicy policy(model);
  return certify(*model, policy, data, cfg);
}

Certificate certify(const AndpModel& model, VelocityField& policy, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  if (policy.controlled_dim() != model.config().controlled_dim)
    throw std::invalid_argument("certify: the policy's controlled_dim does not match the model's");
  Certificate c;
  c.matrices = certify_matrices(model);
  StabilityCheckConfig run = cfg;
  // The guaranteed rate mu is a worst case; learned mixtures contract far faster. The horizon is the time
  // the mean rate of the systems needs to shrink the error by e^-20.
  double mean_rate = 0;
  for (double l : c.matrices.lambda_min_sym) mean_rate += 0.5 * l;
  mean_rate /= static_cast<double>(c.matrices.lambda_min_sym.size());
  if (run.horizon <= 0) run.horizon = 20.0 / mean_rate;
  // Step: half the certified Euler bound (then every step contracts by construction) unless that needs more
  // than max_steps; the report says which.
  if (run.dt <= 0) run.dt = std::max(0.5 * c.matrices.euler_step_bound, run.horizon / run.max_steps);
  const bool within = run.dt < c.matrices.euler_step_bound;
  run.integrator = within ? Integrator::kEuler : Integrator::kRk4;
  c.empirical = check_stability(policy, data, model.attractor(), run, mean_rate);
  c.empirical.step_within_bound = within;
  c.passed = c.matrices.positive_definite && c.empirical.diverged == 0 &&
             c.empirical.converged == c.empirical.starts && c.empirical.monotone == c.empirical.starts;
  return c;
}

nlohmann::json to_json(const MatrixCertificate& c) {
  return {{"lambda_min_sym", c.lambda_min_sym},
          {"spectral_norm", c.spectral_norm},
          {"mu", c.mu},
          {"sigma", c.sigma},
          {"euler_step_bound", c.euler_step_bound},
          {"positive_definite", c.positive_definite}};
}

nlohmann::json to_json(const StabilityCheck& c) {
  return {{"starts", c.starts},
          {"converged", c.converged},
          {"monotone", c.monotone},
          {"diverged", c.diverged},
          {"worst_final_distance", c.worst_final_distance},
          {"worst_v_increase", c.worst_v_increase},
          {"radius", c.radius},
          {"dt", c.dt},
          {"horizon", c.horizon},
          {"step_within_bound", c.step_within_bound},
          {"seconds", c.seconds}};
}

nlohmann::json to_json(const Certificate& c) {
  return {{"matrices", to_json(c.matrices)}, {"empirical", to_json(c.empirical)}, {"passed", c.passed}};
}

std::string to_text(const StabilityCheck& e) {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "rollouts from " << e.starts << " random starts ("
     << (e.step_within_bound ? "Euler, dt " : "RK4, dt ") << e.dt << " s"
     << (e.step_within_bound ? ", within the certified Euler bound"
                             : ", above the Euler bound: RK4 follows the flow")
     << ", horizon " << e.horizon << " s):\n"
     << "  converged (|x_c - x*| < " << e.radius << "): " << e.converged << "/" << e.starts << "\n"
     << "  V monotone decreasing: " << e.monotone << "/" << e.starts << ", diverged: " << e.diverged << "\n"
     << "  worst final distance " << e.worst_final_distance << ", worst V increase per step (relative to V0) "
     << e.worst_v_increase << "\n";
  return os.str();
}

std::string to_text(const MatrixCertificate& m) {
  std::ostringstream os;
  os << std::setprecision(6);
  os << "  system  lambda_min(A+A^T)   |A|_2\n";
  for (size_t i = 0; i < m.lambda_min_sym.size(); ++i)
    os << "  " << std::setw(6) << i << "  " << std::setw(17) << m.lambda_min_sym[i] << "  " << std::setw(9)
       << m.spectral_norm[i] << "\n";
  os << "  all symmetric parts positive definite: " << (m.positive_definite ? "yes" : "NO") << "\n";
  os << "  mu = " << m.mu << " 1/s, sigma = " << m.sigma
     << " 1/s, Euler step bound h < 2 mu / sigma^2 = " << m.euler_step_bound << " s\n";
  return os.str();
}

std::string to_text(const Certificate& c) {
  std::ostringstream os;
  os << "stability certificate: " << (c.passed ? "PASSED" : "FAILED") << "\n";
  os << to_text(c.matrices) << to_text(c.empirical);
  return os.str();
}

}  // namespace andp
