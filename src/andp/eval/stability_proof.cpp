#include "andp/eval/stability_proof.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"
#include "common/eigen_json.hpp"

namespace andp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Part (a) for systems xdot = A_i (x* - x) in the metric R (any method of that form).
MatrixCertificate certify_systems(const std::vector<Mat>& systems, const Mat& metric) {
  MatrixCertificate c;
  c.mu = kInf;
  for (const Mat& a : systems) {
    const Mat sym = a + a.transpose();
    const double lmin = Eigen::SelfAdjointEigenSolver<Mat>(sym).eigenvalues().minCoeff();
    const double norm = Eigen::JacobiSVD<Mat>(a).singularValues()(0);
    c.lambda_min_sym.push_back(lmin);
    c.spectral_norm.push_back(norm);
    c.mu = std::min(c.mu, lmin / 2);
    c.sigma = std::max(c.sigma, norm);
  }
  c.metric = metric;
  const Vec sv = Eigen::JacobiSVD<Mat>(c.metric).singularValues();
  c.metric_sigma_min = sv(sv.size() - 1);
  c.metric_condition = c.metric_sigma_min > 0 ? sv(0) / c.metric_sigma_min : kInf;
  c.positive_definite = c.mu > 0;
  c.premise = c.positive_definite && std::isfinite(c.metric_condition) && std::isfinite(c.sigma);
  c.euler_step_bound = c.positive_definite ? 2 * c.mu / (c.sigma * c.sigma) : 0.0;
  return c;
}
}  // namespace

MatrixCertificate certify_matrices(const AndpModel& model) {
  std::vector<Mat> systems;
  for (int i = 0; i < model.config().num_systems; ++i) systems.push_back(model.system_matrix(i));
  return certify_systems(systems, model.metric());
}

MatrixCertificate certify_matrices(const SedsModel& model) {
  // SEDS writes xdot = A_k (x - x*): in the ANDP's form xdot = (-A_k) (x* - x), with V = |x - x*|^2.
  std::vector<Mat> systems;
  for (const auto& c : model.components()) systems.push_back(-c.a);
  return certify_systems(systems, Mat::Identity(model.dim(), model.dim()));
}

MatrixCertificate certify_matrices(const LpvdsModel& model) {
  const Mat r = Eigen::LLT<Mat>(model.lyapunov_matrix()).matrixU();
  const Mat r_inv = r.inverse();
  std::vector<Mat> systems;
  for (const auto& c : model.mixture().components()) systems.push_back(-r * c.a * r_inv);
  return certify_systems(systems, r);
}

double guaranteed_time(double mu, double metric_condition, double farthest_start, double radius) {
  if (!(mu > 0) || !std::isfinite(metric_condition)) return kInf;
  const double ratio = metric_condition * farthest_start / radius;
  return ratio > 1 ? std::log(ratio) / mu : 0.0;
}

nlohmann::json to_json(const MatrixCertificate& c) {
  return {{"lambda_min_sym", c.lambda_min_sym},
          {"spectral_norm", c.spectral_norm},
          {"mu", c.mu},
          {"sigma", c.sigma},
          {"euler_step_bound", c.euler_step_bound},
          {"metric", c.metric},
          {"metric_condition", c.metric_condition},
          {"metric_sigma_min", c.metric_sigma_min},
          {"positive_definite", c.positive_definite},
          {"premise", c.premise},
          {"farthest_start", c.farthest_start},
          {"radius", c.radius},
          {"guaranteed_time", c.guaranteed_time}};
}

std::string to_text(const MatrixCertificate& m) {
  std::ostringstream os;
  os << std::setprecision(6);
  os << "  system  lambda_min(A+A^T)   |A|_2\n";
  for (size_t i = 0; i < m.lambda_min_sym.size(); ++i)
    os << "  " << std::setw(6) << i << "  " << std::setw(17) << m.lambda_min_sym[i] << "  " << std::setw(9)
       << m.spectral_norm[i] << "\n";
  os << "  all symmetric parts positive definite: " << (m.positive_definite ? "yes" : "NO") << "\n";
  const bool identity = m.metric.size() == 0 || m.metric.isIdentity(0.0);
  os << "  Lyapunov metric R: " << (identity ? "identity" : "learned") << ", cond(R) = " << m.metric_condition
     << "\n";
  os << "  mu = " << m.mu << " 1/s, sigma = " << m.sigma
     << " 1/s, Euler step bound h < 2 mu / sigma^2 = " << m.euler_step_bound << " s\n";
  if (m.radius > 0)
    os << "  guaranteed time from R0 = " << m.farthest_start
       << " (farthest start-box corner) to r = " << m.radius
       << ": ln(cond(R) R0 / r) / mu = " << m.guaranteed_time << " s\n";
  return os.str();
}

}  // namespace andp
