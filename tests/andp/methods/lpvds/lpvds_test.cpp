// LPV-DS baseline: the Lyapunov constraint in the learned metric, V = x~^T P x~ decreasing far outside the
// data, converging rollouts, the P-QLF step, optimality of the convex system fit, the certificate,
// determinism, JSON round trip, input validation and an allocation-free policy.
#include "andp/methods/lpvds/lpvds.hpp"

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include "andp/allocation_counter.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/methods/lpvds/lpv_regression.hpp"
#include "andp/methods/lpvds/pqlf.hpp"
#include "non_normal_demos.hpp"

namespace andp {
namespace {

using lpvds_test::a_true;
using lpvds_test::demos;

struct Fitted {
  std::shared_ptr<const LpvdsModel> model;
  LpvdsResult result;
};
const Fitted& fitted() {
  static const Fitted f = [] {
    Fitted out;
    LpvdsConfig cfg;
    cfg.max_components = 6;
    cfg.replicates = 3;
    out.model = std::make_shared<LpvdsModel>(
        LpvdsModel::fit(demos().x, demos().v, demos().attractor, cfg, &out.result));
    return out;
  }();
  return f;
}

double extent() { return (demos().x.colwise() - demos().attractor).cwiseAbs().maxCoeff(); }

TEST(Lpvds, EverySystemSatisfiesTheLyapunovConstraintInTheLearnedMetric) {
  const Fitted& f = fitted();
  const Mat& p = f.model->lyapunov_matrix();
  EXPECT_NEAR(Eigen::SelfAdjointEigenSolver<Mat>(p).eigenvalues().minCoeff(), 1.0, 1e-9);  // the joint P
  for (const auto& c : f.model->mixture().components()) {
    const Mat q = c.a.transpose() * p + p * c.a;
    EXPECT_LE(Eigen::SelfAdjointEigenSolver<Mat>(q).eigenvalues().maxCoeff(),
              -LpvdsConfig().epsilon * (1 - 1e-9));
  }
  EXPECT_LE(f.result.max_lyapunov_eigenvalue, -LpvdsConfig().epsilon * (1 - 1e-9));
  EXPECT_GE(f.result.components, 1);
  EXPECT_EQ(f.result.bic.size(), 6u);
}

TEST(Lpvds, PqlfFindsAMetricTheDemosFollow) {
  // |x~| grows along the demos (the identity is violated), the learned P is followed nearly everywhere.
  const Mat xr = demos().x.colwise() - demos().attractor;
  double with_identity = 0, with_p = 0;
  pqlf_objective(Mat::Identity(2, 2), xr, demos().v, 1e-4, &with_identity);
  PqlfResult r;
  const Mat p = learn_pqlf(xr, demos().v, PqlfOptions(), &r);
  pqlf_objective(p, xr, demos().v, 1e-4, &with_p);
  EXPECT_NEAR(p.squaredNorm(), 2.0, 1e-9);  // |P|_F^2 = d
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Mat>(p).eigenvalues().minCoeff(), 0.1 - 1e-6);
  EXPECT_GT(with_identity, 0.1);  // measured 0.144
  EXPECT_LT(with_p, 0.02);
  EXPECT_LT(r.objective, r.initial_objective);
  EXPECT_LT(fitted().result.pqlf_objective, fitted().result.qlf_objective);
}

TEST(Lpvds, FitReproducesTheLinearField) {
  // The field is linear and admits a P: the fit's velocity error is small relative to the speeds.
  const Fitted& f = fitted();
  const double rel = f.result.final_mse / demos().v.colwise().squaredNorm().mean();
  EXPECT_LT(rel, 1e-2);
  EXPECT_LE(f.result.duality_gap, 1e-9);
}

TEST(Lpvds, LyapunovFunctionDecreasesFarOutsideTheData) {
  const Fitted& f = fitted();
  auto policy = f.model->make_policy();
  const Mat& p = f.model->lyapunov_matrix();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3 * extent(), 3 * extent());
  Vec xdot(2);
  for (int i = 0; i < 5000; ++i) {
    const Vec xt = (Vec(2) << u(rng), u(rng)).finished();
    policy->evaluate(demos().attractor + xt, xdot);
    ASSERT_LT(2.0 * xt.dot(p * xdot), 0.0) << "at x~ = " << xt.transpose();
  }
  policy->evaluate(demos().attractor, xdot);
  EXPECT_EQ(xdot.norm(), 0.0);
}

TEST(Lpvds, CertificatePassesWithTheLearnedMetric) {
  const Fitted& f = fitted();
  const MatrixCertificate m = certify_matrices(*f.model);
  EXPECT_TRUE(m.positive_definite);
  EXPECT_TRUE(m.premise);
  EXPECT_GT(m.metric_condition, 1.0);  // P != I
  StabilityCheckConfig cfg;
  cfg.starts = 200;
  const Certificate c = certify(f.model, demos().x, cfg);
  EXPECT_TRUE(c.passed) << c.reason;
}

TEST(Lpvds, SystemFitIsTheConstrainedOptimum) {
  // K = 1, P = I: the unconstrained least-squares solution (A_true) violates A + A^T <= -eps I, so the
  // solution lies on the constraint; no feasible perturbation of it may do better.
  const Mat xr = demos().x.colwise() - demos().attractor;
  const Mat gamma = Mat::Ones(1, xr.cols());
  const Mat p = Mat::Identity(2, 2);
  LpvRegressionResult r;
  const std::vector<Mat> a = fit_lpv_systems(xr, demos().v, gamma, p, 1e-3, &r);
  ASSERT_EQ(a.size(), 1u);
  auto mse = [&](const Mat& m) { return (m * xr - demos().v).colwise().squaredNorm().mean(); };
  EXPECT_NEAR(mse(a[0]), r.mse, 1e-9 * r.mse);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  int tried = 0;
  for (int i = 0; i < 2000 && tried < 300; ++i) {
    Mat d(2, 2);
    d << n01(rng), n01(rng), n01(rng), n01(rng);
    const Mat trial = a[0] + 1e-3 * d;
    const Mat s = trial + trial.transpose();
    if (Eigen::SelfAdjointEigenSolver<Mat>(s).eigenvalues().maxCoeff() > -1e-3) continue;
    ++tried;
    EXPECT_GE(mse(trial), r.mse * (1 - 1e-9));
  }
  EXPECT_GT(tried, 50);
  // With the data's own feasible structure (P solving A^T P + P A = -I), the optimum is A_true itself.
  const Mat q = (Mat(2, 2) << 0.5, 1.0, 1.0, 4.5).finished();  // A^T Q + Q A = -I for A_true
  ASSERT_LT(((a_true().transpose() * q + q * a_true()) + Mat::Identity(2, 2)).norm(), 1e-12);
  const std::vector<Mat> exact = fit_lpv_systems(xr, demos().v, gamma, q, 1e-3, &r);
  EXPECT_LT((exact[0] - a_true()).norm(), 1e-6);
}

TEST(Lpvds, FittingIsDeterministicAndTheJsonRoundTripIsExact) {
  const Fitted& f = fitted();
  LpvdsConfig cfg;
  cfg.max_components = 6;
  cfg.replicates = 3;
  const LpvdsModel again = LpvdsModel::fit(demos().x, demos().v, demos().attractor, cfg, nullptr);
  EXPECT_EQ(again.to_json().dump(), f.model->to_json().dump());
  const LpvdsModel back = LpvdsModel::from_json(nlohmann::json::parse(f.model->to_json().dump()));
  EXPECT_EQ(back.mixture().predict(demos().x), f.model->mixture().predict(demos().x));
  EXPECT_EQ(back.lyapunov_matrix(), f.model->lyapunov_matrix());
}

TEST(Lpvds, BadInputsAndFilesGiveClearErrors) {
  auto expect_error = [](const auto& fn, const std::string& part) {
    try {
      fn();
      ADD_FAILURE() << "expected an error containing '" << part << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  LpvdsConfig bad;
  bad.epsilon = 0;
  expect_error([&] { LpvdsModel::fit(demos().x, demos().v, demos().attractor, bad, nullptr); },
               "config.epsilon");
  bad = LpvdsConfig();
  bad.lyapunov = "sdp";
  expect_error([&] { LpvdsModel::fit(demos().x, demos().v, demos().attractor, bad, nullptr); },
               "config.lyapunov must be \"joint\"");
  expect_error([&] { LpvdsModel::fit(demos().x, demos().v.leftCols(3), demos().attractor, {}, nullptr); },
               "xdot");
  nlohmann::json j = fitted().model->to_json();
  j.erase("p");
  expect_error([&] { LpvdsModel::from_json(j); }, "missing field model.p");
  j = fitted().model->to_json();
  j["p"] = {{1.0, 0.0}, {0.0, -1.0}};
  expect_error([&] { LpvdsModel::from_json(j); }, "P is not positive definite");
  j = fitted().model->to_json();
  j["components"][0]["a"] = {{1.0, 0.0}, {0.0, 1.0}};
  expect_error([&] { LpvdsModel::from_json(j); }, "component 0");
}

TEST(Lpvds, PolicyDoesNotAllocate) {
  auto policy = fitted().model->make_policy();
  Vec x = demos().x.col(0), y(2);
  policy->evaluate(x, y);
  EXPECT_EQ(y, fitted().model->mixture().predict(demos().x.leftCols(1)).col(0));
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  const std::size_t allocs = test::count_allocations([&] {
    for (int i = 0; i < 100; ++i) policy->evaluate(x, y);
  });
  EXPECT_EQ(allocs, 0u);
}

}  // namespace
}  // namespace andp
