// The joint P search of LPV-DS (O2): its parametrisation covers the SPD matrices with lambda_min = 1, it
// finds the metric of a non-normal field that P = I cannot certify, it is never worse than its starts, and
// bad input is refused with a clear message.
#include "andp/methods/lpvds/joint_lyapunov.hpp"

#include <random>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include "andp/methods/lpvds/lpv_regression.hpp"
#include "andp/test_helpers.hpp"
#include "non_normal_demos.hpp"

namespace andp {
namespace {

using lpvds_test::a_true;
using lpvds_test::demos;

double lambda_min(const Mat& p) { return Eigen::SelfAdjointEigenSolver<Mat>(p).eigenvalues().minCoeff(); }

double regression_mse(const Mat& xr, const Mat& gamma, const Mat& p) {
  LpvRegressionResult r;
  fit_lpv_systems(xr, demos().v, gamma, p, 1e-3, &r);
  return r.mse;
}

TEST(JointLyapunov, EveryParameterGivesAnSpdMatrixWithUnitSmallestEigenvalue) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int d : {1, 2, 3}) {
    for (int trial = 0; trial < 200; ++trial) {
      Vec theta(d * (d + 1) / 2 - 1);
      for (Eigen::Index i = 0; i < theta.size(); ++i) theta[i] = u(rng);
      const Mat p = joint_lyapunov_matrix(theta, d);
      EXPECT_LT((p - p.transpose()).norm(), 1e-12);
      EXPECT_NEAR(lambda_min(p), 1.0, 1e-9 * p.norm());
      // The map back recovers the parameters (the normalisation is a scale, which L_00 = 1 removes).
      EXPECT_LT((joint_lyapunov_params(p) - theta).norm(), 1e-8 * (1 + theta.norm())) << "d " << d;
    }
  }
}

TEST(JointLyapunov, FindsTheMetricOfANonNormalFieldFromTheIdentity) {
  // One system, A_true = [[-1, 4], [0, -1]]: with P = I the constraint A + A^T < 0 excludes A_true, so the
  // fit has a residual; the search from P = I must find a P that admits A_true, and reproduce the field.
  const Mat xr = demos().x.colwise() - demos().attractor;
  const Mat gamma = Mat::Ones(1, xr.cols());
  const double speed2 = demos().v.colwise().squaredNorm().mean();
  const double at_identity = regression_mse(xr, gamma, Mat::Identity(2, 2));
  ASSERT_GT(at_identity / speed2, 1e-2);
  JointLyapunovOptions options;
  JointLyapunovResult r;
  const Mat p = fit_joint_lyapunov(xr, demos().v, gamma, {Mat::Identity(2, 2)}, options, &r);
  EXPECT_NEAR(lambda_min(p), 1.0, 1e-9);
  EXPECT_LT(r.objective / speed2, 1e-6) << r.stop_reason;
  EXPECT_NEAR(r.objective, regression_mse(xr, gamma, p), 1e-12 * speed2);
  LpvRegressionResult rr;
  const std::vector<Mat> a = fit_lpv_systems(xr, demos().v, gamma, p, 1e-3, &rr);
  EXPECT_LT((a[0] - a_true()).norm(), 1e-2);
  EXPECT_LE(r.evaluations, options.max_evals);
}

TEST(JointLyapunov, IsNeverWorseThanAnyOfItsStarts) {
  // Two systems split by the sign of x~_1: every start's objective bounds the result.
  const Mat xr = demos().x.colwise() - demos().attractor;
  Mat gamma(2, xr.cols());
  for (Eigen::Index t = 0; t < xr.cols(); ++t) {
    gamma(0, t) = 1.0 / (1.0 + std::exp(-xr(0, t) / 5.0));
    gamma(1, t) = 1.0 - gamma(0, t);
  }
  const std::vector<Mat> starts = {Mat::Identity(2, 2), (Mat(2, 2) << 3.0, -1.0, -1.0, 1.0).finished()};
  JointLyapunovOptions options;
  options.max_evals = 30;
  JointLyapunovResult r;
  const Mat p = fit_joint_lyapunov(xr, demos().v, gamma, starts, options, &r);
  ASSERT_EQ(r.per_start.size(), 2u);
  for (const Mat& s : starts)
    EXPECT_LE(r.objective, regression_mse(xr, gamma, s / lambda_min(s)) * (1 + 1e-12));
  EXPECT_EQ(r.objective, r.per_start[r.best_start]);
  EXPECT_EQ(r.objective, regression_mse(xr, gamma, p));
}

TEST(JointLyapunov, BadInputIsRefusedWithAReason) {
  using test::expect_invalid;
  const Mat xr = demos().x.colwise() - demos().attractor;
  const Mat gamma = Mat::Ones(1, xr.cols());
  expect_invalid([&] { fit_joint_lyapunov(xr, demos().v, gamma, {}, {}, nullptr); }, "needs a start");
  const Mat indefinite = (Mat(2, 2) << 1.0, 0.0, 0.0, -1.0).finished();
  expect_invalid([&] { fit_joint_lyapunov(xr, demos().v, gamma, {indefinite}, {}, nullptr); },
                 "not symmetric positive definite");
  JointLyapunovOptions zero;
  zero.max_evals = 0;
  expect_invalid([&] { fit_joint_lyapunov(xr, demos().v, gamma, {Mat::Identity(2, 2)}, zero, nullptr); },
                 "joint_max_evals");
  expect_invalid([&] { joint_lyapunov_matrix(Vec::Zero(5), 2); }, "wrong size");
}

}  // namespace
}  // namespace andp
