#include "andp/methods/lpvds/lpv_regression.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace andp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The scaled problem in M = [M_1 ... M_K] (d x K d, M_k = P A_k): f(M) = 1 - 2 tr(Q M H^T) + tr(Q M G M^T Q)
// (Q = P^-1, G = Phi Phi^T / c0, H = Xdot Phi^T / c0, c0 = sum_t |xdot_t|^2) plus the barrier
// -sum_k log det S_k, S_k = -sym(M_k) - (epsilon / 2) I.
struct BarrierProblem {
  int d, K;
  Mat q, q2, g, h;
  double half_eps;

  double objective(const Mat& m) const {
    return 1.0 - 2.0 * (q * m * h.transpose()).trace() + (q * m * g * m.transpose() * q).trace();
  }
  // -sum log det S_k, +inf outside the feasible set; the factors' inverses into s_inv when given.
  double barrier(const Mat& m, std::vector<Mat>* s_inv) const {
    double b = 0;
    for (int k = 0; k < K; ++k) {
      const Mat mk = m.middleCols(k * d, d);
      const Mat s = -0.5 * (mk + mk.transpose()) - half_eps * Mat::Identity(d, d);
      Eigen::LLT<Mat> llt(s);
      if (llt.info() != Eigen::Success) return kInf;
      const Vec diag = Mat(llt.matrixL()).diagonal();
      if (!(diag.minCoeff() > 0)) return kInf;
      b -= 2.0 * diag.array().log().sum();
      if (s_inv) (*s_inv)[k] = llt.solve(Mat::Identity(d, d));
    }
    return b;
  }
  // Gradient (n) and Hessian (n x n) of t f + barrier at m, n = K d^2, vec column-major of the d x K d M.
  void derivatives(const Mat& m, double t, const std::vector<Mat>& s_inv, Vec* grad, Mat* hess) const {
    const int n = K * d * d;
    const Mat gf = 2.0 * (q2 * m * g - q * h);
    *grad = t * Eigen::Map<const Vec>(gf.data(), n);
    hess->resize(n, n);
    for (int a = 0; a < K * d; ++a)  // 2 t (G kron Q^2)
      for (int b = 0; b < K * d; ++b) hess->block(a * d, b * d, d, d) = (2.0 * t * g(a, b)) * q2;
    for (int k = 0; k < K; ++k) {
      const Mat& si = s_inv[k];
      grad->segment(k * d * d, d * d) += Eigen::Map<const Vec>(si.data(), d * d);
      for (int j = 0; j < d; ++j)
        for (int i = 0; i < d; ++i) {  // the barrier's Hessian applied to E_ij: S^-1 sym(E_ij) S^-1
          const Mat col = 0.5 * (si.col(i) * si.row(j) + si.col(j) * si.row(i));
          hess->block(k * d * d, k * d * d + j * d + i, d * d, 1) += Eigen::Map<const Vec>(col.data(), d * d);
        }
    }
  }
};

// Minimises t f + barrier from a strictly feasible m (Newton with backtracking); returns the steps taken.
int centre(const BarrierProblem& pb, double t, Mat* m) {
  std::vector<Mat> s_inv(pb.K);
  double phi = t * pb.objective(*m) + pb.barrier(*m, &s_inv);
  Vec grad;
  Mat hess;
  int steps = 0;
  for (; steps < 200; ++steps) {
    pb.derivatives(*m, t, s_inv, &grad, &hess);
    hess.diagonal().array() += 1e-14 * hess.diagonal().cwiseAbs().maxCoeff();
    const Vec step = -hess.ldlt().solve(grad);
    const double decrement = -grad.dot(step);
    if (!(decrement > 2e-12)) break;
    const Mat dm = Eigen::Map<const Mat>(step.data(), pb.d, pb.K * pb.d);
    double s = 1.0, next = kInf;
    Mat trial;
    for (; s > 1e-14; s *= 0.5) {
      trial = *m + s * dm;
      const double b = pb.barrier(trial, nullptr);
      if (!std::isfinite(b)) continue;
      next = t * pb.objective(trial) + b;
      if (next <= phi - 0.25 * s * decrement) break;
    }
    if (!(s > 1e-14)) break;  // no progress possible at this precision
    *m = trial;
    phi = t * pb.objective(*m) + pb.barrier(*m, &s_inv);
  }
  return steps;
}

}  // namespace

std::vector<Mat> fit_lpv_systems(const Mat& x_rel, const Mat& xdot, const Mat& gamma, const Mat& p,
                                 double epsilon, LpvRegressionResult* result) {
  const int d = static_cast<int>(x_rel.rows());
  const int K = static_cast<int>(gamma.rows());
  const Eigen::Index N = x_rel.cols();
  if (d < 1 || K < 1 || xdot.rows() != d || xdot.cols() != N || gamma.cols() != N || p.rows() != d ||
      p.cols() != d)
    throw std::invalid_argument(
        "lpvds fit: the regression's x, xdot, responsibilities and P disagree in size");
  if (!(epsilon > 0) || !std::isfinite(epsilon))
    throw std::invalid_argument("lpvds fit: epsilon must be finite and > 0");
  Mat phi(K * d, N);
  for (int k = 0; k < K; ++k) phi.middleRows(k * d, d) = x_rel * gamma.row(k).transpose().asDiagonal();
  const double c0 = std::max(xdot.squaredNorm(), std::numeric_limits<double>::min());
  BarrierProblem pb{
      d, K, p.inverse(), Mat(), phi * phi.transpose() / c0, xdot * phi.transpose() / c0, 0.5 * epsilon};
  pb.q = 0.5 * (pb.q + pb.q.transpose());
  pb.q2 = pb.q * pb.q;
  // Start at A_k = -I - epsilon P^-1 (M_k = -P - epsilon I): strictly feasible for any SPD P.
  Mat m(d, K * d);
  for (int k = 0; k < K; ++k) m.middleCols(k * d, d) = -p - epsilon * Mat::Identity(d, d);
  const double barrier_dims = K * d;  // the duality gap of a central point is barrier_dims / t
  int steps = 0;
  double t = 1.0;
  for (;; t *= 20) {
    steps += centre(pb, t, &m);
    if (barrier_dims / t <= 1e-9) break;
  }
  std::vector<Mat> a(K);
  double worst = -kInf;
  for (int k = 0; k < K; ++k) {
    a[k] = pb.q * m.middleCols(k * d, d);
    const Mat c = a[k].transpose() * p + p * a[k];
    worst = std::max(worst,
                     Eigen::SelfAdjointEigenSolver<Mat>(0.5 * (c + c.transpose())).eigenvalues().maxCoeff());
  }
  if (!(worst <= -epsilon * (1 - 1e-9)))
    throw std::runtime_error(
        "lpvds fit: the solved systems violate A_k^T P + P A_k <= -epsilon I (max eigenvalue " +
        std::to_string(worst) + ")");
  if (result) {
    Mat pred = Mat::Zero(d, N);
    for (int k = 0; k < K; ++k) pred += a[k] * x_rel * gamma.row(k).transpose().asDiagonal();
    result->mse = (pred - xdot).colwise().squaredNorm().mean();
    result->duality_gap = barrier_dims / t;
    result->newton_steps = steps;
    result->max_constraint = worst;
  }
  return a;
}

}  // namespace andp
