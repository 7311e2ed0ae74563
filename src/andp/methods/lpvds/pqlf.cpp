#include "andp/methods/lpvds/pqlf.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "andp/core/nlopt_minimizer.hpp"

namespace andp {

namespace {

// P = sqrt(d) S / |S|_F from the upper triangle of S, row by row.
Mat p_from_params(const double* s, int d) {
  Mat m(d, d);
  for (int i = 0, q = 0; i < d; ++i)
    for (int j = i; j < d; ++j, ++q) m(i, j) = m(j, i) = s[q];
  const double norm = m.norm();
  return norm > 0 ? Mat(std::sqrt(static_cast<double>(d)) * m / norm) : Mat(Mat::Zero(d, d));
}

double lambda_min(const Mat& p) {
  return Eigen::SelfAdjointEigenSolver<Mat>(p, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
}

}  // namespace

double pqlf_objective(const Mat& p, const Mat& x_rel, const Mat& xdot, double weight,
                      double* violating_fraction) {
  const Mat grad = p * x_rel;  // dV/dx up to the factor 2, which the cosine drops
  double j = 0;
  long counted = 0, violating = 0;
  for (Eigen::Index t = 0; t < x_rel.cols(); ++t) {
    const double ng = grad.col(t).norm(), nv = xdot.col(t).norm();
    if (!(ng > 0) || !(nv > 0)) continue;
    const double psi = grad.col(t).dot(xdot.col(t)) / (ng * nv);
    ++counted;
    if (psi > 0) {
      j += psi * psi;
      ++violating;
    } else {
      j -= weight * psi * psi;
    }
  }
  if (violating_fraction) *violating_fraction = counted > 0 ? static_cast<double>(violating) / counted : 0.0;
  return j;
}

Mat learn_pqlf(const Mat& x_rel, const Mat& xdot, const PqlfOptions& options, PqlfResult* result) {
  const int d = static_cast<int>(x_rel.rows());
  if (d < 1 || xdot.rows() != d || xdot.cols() != x_rel.cols())
    throw std::invalid_argument("lpvds fit: P-QLF needs x and xdot of the same size");
  if (!(options.eigen_floor > 0) || options.eigen_floor * std::sqrt(static_cast<double>(d)) > 1)
    throw std::invalid_argument("lpvds fit: pqlf_eigen_floor must be in (0, 1/sqrt(d)] (|P|_F^2 = d)");
  if (!(options.weight >= 0) || options.max_evals < 1)
    throw std::invalid_argument("lpvds fit: pqlf_weight must be >= 0 and pqlf_max_evals >= 1");
  const int n = d * (d + 1) / 2;
  Vec s0 = Vec::Zero(n);
  for (int i = 0, q = 0; i < d; ++i)
    for (int j = i; j < d; ++j, ++q) s0[q] = (i == j) ? 1.0 : 0.0;
  NloptSettings settings;
  settings.algorithm = "LN_COBYLA";
  settings.name = "pqlf";
  settings.max_evals = options.max_evals;
  settings.xtol_rel = 1e-10;
  settings.ftol_rel = 1e-12;
  settings.inequalities.push_back(
      [&](const double* s, double*) { return options.eigen_floor - lambda_min(p_from_params(s, d)); });
  const auto f = [&](const double* s, double*, bool*) {
    const Mat p = p_from_params(s, d);
    return p.norm() > 0 ? pqlf_objective(p, x_rel, xdot, options.weight) : 1e300;
  };
  const NloptOutcome out = nlopt_minimize(f, s0, settings);
  Mat p = p_from_params(out.x.data(), d);
  std::string stop = out.stop_reason;
  if (!(lambda_min(p) > 0)) {  // COBYLA ended outside the cone: the QLF (P = I), said in the stop reason
    p = Mat::Identity(d, d);
    stop += "; the solution was not positive definite: P = I";
  }
  if (result) {
    result->initial_objective = pqlf_objective(Mat::Identity(d, d), x_rel, xdot, options.weight);
    result->objective = pqlf_objective(p, x_rel, xdot, options.weight, &result->violating_fraction);
    result->evaluations = out.evaluations;
    result->stop_reason = stop;
  }
  return p;
}

}  // namespace andp
