#include "andp/methods/lpvds/joint_lyapunov.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "andp/core/nlopt_minimizer.hpp"
#include "andp/methods/lpvds/lpv_regression.hpp"

namespace andp {

namespace {

constexpr double kBound = 4.0;  // |theta_i| <= 4: condition numbers of P up to about e^16

int num_params(int d) { return d * (d + 1) / 2 - 1; }

}  // namespace

Mat joint_lyapunov_matrix(const Vec& theta, int d) {
  if (d < 1 || theta.size() != num_params(d))
    throw std::invalid_argument("lpvds fit: the joint P search has a parameter vector of the wrong size");
  Mat l = Mat::Zero(d, d);
  l(0, 0) = 1;
  for (int i = 0, q = 0; i < d; ++i)
    for (int j = 0; j <= i; ++j) {
      if (i == 0 && j == 0) continue;
      l(i, j) = (i == j) ? std::exp(theta[q]) : theta[q];
      ++q;
    }
  const Mat p = l * l.transpose();
  const double lmin = Eigen::SelfAdjointEigenSolver<Mat>(p, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
  return p / lmin;
}

Vec joint_lyapunov_params(const Mat& p) {
  const int d = static_cast<int>(p.rows());
  Eigen::LLT<Mat> llt(0.5 * (p + p.transpose()));
  if (d < 1 || p.cols() != d || llt.info() != Eigen::Success)
    throw std::invalid_argument(
        "lpvds fit: a start of the joint P search is not symmetric positive definite");
  const Mat l = Mat(llt.matrixL()) / std::sqrt(p(0, 0));
  Vec theta(num_params(d));
  for (int i = 0, q = 0; i < d; ++i)
    for (int j = 0; j <= i; ++j) {
      if (i == 0 && j == 0) continue;
      theta[q++] = std::clamp((i == j) ? std::log(l(i, j)) : l(i, j), -kBound, kBound);
    }
  return theta;
}

Mat fit_joint_lyapunov(const Mat& x_rel, const Mat& xdot, const Mat& gamma, const std::vector<Mat>& starts,
                       const JointLyapunovOptions& options, JointLyapunovResult* result) {
  const int d = static_cast<int>(x_rel.rows());
  if (starts.empty()) throw std::invalid_argument("lpvds fit: the joint P search needs a start");
  if (options.max_evals < 1) throw std::invalid_argument("lpvds fit: joint_max_evals must be >= 1");
  const auto objective = [&](const Mat& p) {
    LpvRegressionResult rr;
    fit_lpv_systems(x_rel, xdot, gamma, p, options.epsilon, &rr);
    return rr.mse;
  };
  JointLyapunovResult res;
  Mat best;
  double best_j = std::numeric_limits<double>::infinity();
  for (size_t s = 0; s < starts.size(); ++s) {
    const Vec theta0 = joint_lyapunov_params(starts[s]);
    Mat p = joint_lyapunov_matrix(theta0, d);
    std::string stop = "no parameters (d = 1)";
    if (theta0.size() > 0) {
      NloptSettings settings;
      settings.algorithm = "LN_BOBYQA";
      settings.name = "joint P";
      settings.max_evals = options.max_evals;
      settings.hard_eval_limit = true;
      settings.xtol_rel = 1e-6;
      settings.ftol_rel = 1e-9;
      settings.lower = Vec::Constant(theta0.size(), -kBound);
      settings.upper = Vec::Constant(theta0.size(), kBound);
      const auto f = [&](const double* th, double*, bool*) {
        return objective(joint_lyapunov_matrix(Eigen::Map<const Vec>(th, theta0.size()), d));
      };
      const NloptOutcome out = nlopt_minimize(f, theta0, settings);
      res.evaluations += out.evaluations;
      stop = out.stop_reason;
      p = joint_lyapunov_matrix(out.x, d);
    }
    const double j = objective(p);
    res.per_start.push_back(j);
    if (j < best_j) {
      best_j = j;
      best = p;
      res.best_start = static_cast<int>(s);
      res.stop_reason = stop;
    }
  }
  res.objective = best_j;
  if (result) *result = res;
  return best;
}

}  // namespace andp
