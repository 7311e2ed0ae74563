// SEDS baseline: the stability constraints, global Lyapunov decrease far outside the data, convergence of
// rollouts, the training error, determinism, JSON round trip, input validation and the analytic gradient.
#include "andp/methods/seds/seds.hpp"

#include <cmath>
#include <functional>
#include <iostream>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <gtest/gtest.h>

#include "andp/allocation_counter.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/test_helpers.hpp"

namespace andp {
namespace {

// A curved, LASA-sized motion into x* = (1, -2): the states follow the spiral field
// f*(x~) = 2 (-x~ + w(x~) J x~), J the 90-degree rotation and w = 1.5 exp(-|x~|^2 / 800) (curvature that
// fades with distance). Four demos of 1000 samples, RK4 with dt = 0.004 s; velocities are f* at the samples.
struct Demos {
  Mat x, v;  // 2 x 4000
  Vec attractor;
};

Vec true_field(const Vec& xt) {
  const double w = 1.5 * std::exp(-xt.squaredNorm() / 800.0);
  Vec f(2);
  f << -xt[0] - w * xt[1], -xt[1] + w * xt[0];
  return 2.0 * f;
}

const Demos& demos() {
  static const Demos data = [] {
    Demos d;
    d.attractor = (Vec(2) << 1.0, -2.0).finished();
    const double starts[4][2] = {{-30, 25}, {-34, 19}, {-26, 29}, {-31, 31}};
    const int t_len = 1000;
    const double dt = 0.004;
    d.x.resize(2, 4 * t_len);
    d.v.resize(2, 4 * t_len);
    for (int demo = 0; demo < 4; ++demo) {
      Vec xt = (Vec(2) << starts[demo][0], starts[demo][1]).finished();
      for (int t = 0; t < t_len; ++t) {
        d.x.col(demo * t_len + t) = xt + d.attractor;
        d.v.col(demo * t_len + t) = true_field(xt);
        const Vec k1 = true_field(xt), k2 = true_field(xt + 0.5 * dt * k1),
                  k3 = true_field(xt + 0.5 * dt * k2), k4 = true_field(xt + dt * k3);
        xt += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
    }
    return d;
  }();
  return data;
}

// Every step-th sample (the fit uses x5: 800 samples, between the LASA protocols' x2 and x10, for speed).
Mat subsample(const Mat& m, int step) {
  Mat out(m.rows(), (m.cols() + step - 1) / step);
  for (Eigen::Index t = 0; t < out.cols(); ++t) out.col(t) = m.col(t * step);
  return out;
}

struct Fitted {
  Mat x, v;
  std::shared_ptr<const SedsModel> model;
  SedsResult result;
};

const Fitted& fitted() {
  static const Fitted f = [] {
    Fitted out;
    out.x = subsample(demos().x, 5);
    out.v = subsample(demos().v, 5);
    SedsConfig cfg;
    out.model =
        std::make_shared<SedsModel>(SedsModel::fit(out.x, out.v, demos().attractor, cfg, &out.result));
    return out;
  }();
  return f;
}

double data_extent() { return (demos().x.colwise() - demos().attractor).cwiseAbs().maxCoeff(); }

TEST(Seds, EveryComponentSatisfiesTheSedsConstraint) {
  const Fitted& f = fitted();
  ASSERT_EQ(f.model->num_components(), 6);
  EXPECT_TRUE(f.result.feasible);
  // The parameterisation is feasible by construction and the margin is mapped to the normalised units
  // exactly, so the round-off projection must not be needed there (it would hide a scaling bug).
  SedsConfig cfg;
  cfg.solver = "parameterised";
  SedsResult r;
  const SedsModel parameterised = SedsModel::fit(f.x, f.v, demos().attractor, cfg, &r);
  EXPECT_TRUE(r.feasible);
  EXPECT_EQ(r.projected_components, 0);
  EXPECT_LE(parameterised.max_symmetric_eigenvalues().maxCoeff(), -cfg.min_eigen_margin * (1 - 1e-9));
  const Vec lam = f.model->max_symmetric_eigenvalues();
  for (int k = 0; k < f.model->num_components(); ++k) {
    // Closed-form largest eigenvalue of the symmetric 2x2 S = A + A^T, independent of the accessor.
    const Mat s = f.model->components()[k].a + f.model->components()[k].a.transpose();
    const double closed =
        0.5 * (s(0, 0) + s(1, 1)) + std::sqrt(0.25 * std::pow(s(0, 0) - s(1, 1), 2) + s(0, 1) * s(0, 1));
    EXPECT_NEAR(lam[k], closed, 1e-9 * std::max(1.0, std::abs(closed)));
    EXPECT_LE(closed, -SedsConfig().min_eigen_margin * (1 - 1e-9)) << "component " << k;
  }
}

TEST(Seds, LyapunovFunctionDecreasesFarOutsideTheData) {
  const Fitted& f = fitted();
  SedsPolicy policy(f.model);
  const double half = 3.0 * data_extent();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-half, half);
  Vec x(2), xdot(2);
  double worst_ratio = -1e300;  // max of (dV/dt) / |x~|^2, must be <= -margin
  for (int i = 0; i < 5000; ++i) {
    const Vec xt = (Vec(2) << u(rng), u(rng)).finished();
    x = demos().attractor + xt;
    policy.evaluate(x, xdot);
    ASSERT_TRUE(xdot.allFinite());
    const double vdot = 2.0 * xt.dot(xdot);  // d/dt |x - x*|^2
    ASSERT_LT(vdot, 0.0) << "at x~ = " << xt.transpose();
    worst_ratio = std::max(worst_ratio, vdot / xt.squaredNorm());
  }
  // dV/dt = sum_k h_k x~^T (A_k + A_k^T) x~ <= -delta |x~|^2 with delta = min_eigen_margin.
  EXPECT_LE(worst_ratio, -SedsConfig().min_eigen_margin * (1 - 1e-6));
  // The attractor itself is an equilibrium.
  policy.evaluate(demos().attractor, xdot);
  EXPECT_EQ(xdot.norm(), 0.0);
}

TEST(Seds, RolloutsFromRandomStartsConvergeToTheAttractor) {
  const Fitted& f = fitted();
  SedsPolicy policy(f.model);
  const double half = 1.5 * data_extent();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-half, half);
  RolloutConfig rc;
  rc.dt = 0.01;
  rc.max_steps = 20000;
  rc.integrator = Integrator::kRk4;
  rc.stop_radius = 0.01 * data_extent();
  for (int i = 0; i < 20; ++i) {
    const Vec x0 = demos().attractor + (Vec(2) << u(rng), u(rng)).finished();
    const Rollout r = rollout(policy, x0, rc);
    EXPECT_TRUE(r.stopped_early) << "start " << x0.transpose() << " ended at "
                                 << r.x.rightCols(1).transpose();
    EXPECT_LE(metrics::max_distance_increase(r.x, demos().attractor), 0.0) << "start " << x0.transpose();
  }
}

TEST(Seds, FitReachesALowVelocityErrorOnTheTrainingData) {
  const Fitted& f = fitted();
  const Mat pred = f.model->predict(f.x);
  const double e = metrics::seds_error(f.v, pred);
  // The best single stable linear system (K = 1) cannot bend with the demos; SEDS with 6 components must
  // do much better. The data are noise-free and generated by a field in the SEDS constraint family's reach
  // (A(x) + A(x)^T = -4 I), so a good fit is near 0 (measured 0.001); 0.01 means ~1 % relative velocity
  // error.
  SedsConfig linear;
  linear.components = 1;
  const SedsModel lin = SedsModel::fit(f.x, f.v, demos().attractor, linear, nullptr);
  const double e_lin = metrics::seds_error(f.v, lin.predict(f.x));
  std::cout << "[seds] training seds_error " << e << " (K = 1: " << e_lin << "), mse " << f.result.final_mse
            << " (EM init " << f.result.initial_mse << "), " << f.result.evaluations << " evals, "
            << f.result.em_iterations << " EM iterations, " << f.result.seconds
            << " s, stop: " << f.result.stop_reason << "\n";
  EXPECT_LT(e, 0.01) << "linear " << e_lin;
  EXPECT_LT(e, 0.5 * e_lin);
  // The reported MSE is the model's, and the optimiser improved on the EM initialisation.
  EXPECT_NEAR(f.result.final_mse, (pred - f.v).colwise().squaredNorm().mean(), 1e-9 * f.result.final_mse);
  EXPECT_LT(f.result.final_mse, 0.5 * f.result.initial_mse);
  EXPECT_GT(f.result.evaluations, 0);
  EXPECT_LE(f.result.evaluations, SedsConfig().max_evals);
  EXPECT_FALSE(f.result.stop_reason.empty());
  EXPECT_GT(f.result.em_iterations, 0);
}

TEST(Seds, FittingIsDeterministicForASeed) {
  const Fitted& f = fitted();
  SedsConfig cfg;
  cfg.max_evals = 200;
  const SedsModel a = SedsModel::fit(f.x, f.v, demos().attractor, cfg, nullptr);
  const SedsModel b = SedsModel::fit(f.x, f.v, demos().attractor, cfg, nullptr);
  EXPECT_EQ(a.to_json().dump(), b.to_json().dump());
  cfg.seed = 2;
  const SedsModel c = SedsModel::fit(f.x, f.v, demos().attractor, cfg, nullptr);
  EXPECT_NE(a.to_json().dump(), c.to_json().dump());  // the seed reaches the k-means++ initialisation
}

TEST(Seds, JsonRoundTripGivesIdenticalOutputs) {
  const Fitted& f = fitted();
  const std::string text = f.model->to_json().dump();
  const auto loaded = std::make_shared<SedsModel>(SedsModel::from_json(nlohmann::json::parse(text)));
  SedsPolicy p1(f.model), p2(loaded);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-60, 60);
  Vec x(2), y1(2), y2(2);
  for (int i = 0; i < 200; ++i) {
    x << u(rng), u(rng);
    p1.evaluate(x, y1);
    p2.evaluate(x, y2);
    ASSERT_EQ(y1, y2) << "at " << x.transpose();
  }
  EXPECT_EQ(loaded->to_json().dump(), text);
}

void expect_throw_with(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "no exception, expected one mentioning '" << needle << "'";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message: " << e.what();
  }
}

TEST(Seds, JsonErrorsNameTheField) {
  const nlohmann::json good = fitted().model->to_json();
  auto j = good;
  j["components"][1].erase("a");
  EXPECT_THROW(SedsModel::from_json(j), std::runtime_error);
  expect_throw_with([&] { SedsModel::from_json(j); }, "components[1].a");
  j = good;
  j["kind"] = "andp";
  expect_throw_with([&] { SedsModel::from_json(j); }, "model.kind");
  j = good;
  j["components"][0]["mean"] = {1.0};
  expect_throw_with([&] { SedsModel::from_json(j); }, "components[0].mean");
  j = good;
  j["components"][2]["covariance"][0][1] = "x";
  expect_throw_with([&] { SedsModel::from_json(j); }, "components[2].covariance[0][1]");
  j = good;
  j["components"][0]["a"] = {{1.0, 0.0}, {0.0, -1.0}};  // A + A^T indefinite: unstable
  EXPECT_THROW(SedsModel::from_json(j), std::runtime_error);
  expect_throw_with([&] { SedsModel::from_json(j); }, "component 0: lambda_max");
  j = good;
  j["components"][3]["covariance"] = {{1.0, 2.0}, {2.0, 1.0}};  // symmetric, not positive definite
  expect_throw_with([&] { SedsModel::from_json(j); }, "component 3: covariance is not positive definite");
}

TEST(Seds, BadInputsThrowClearMessages) {
  const Fitted& f = fitted();
  const Vec& xs = demos().attractor;
  SedsConfig cfg;
  expect_throw_with([&] { SedsModel::fit(f.x, f.v.topRows(1), xs, cfg, nullptr); },
                    "x has 2 rows, xdot has 1");
  expect_throw_with([&] { SedsModel::fit(f.x, f.v.leftCols(10), xs, cfg, nullptr); },
                    "x has 800 samples (columns), xdot has 10");
  expect_throw_with([&] { SedsModel::fit(f.x, f.v, Vec::Zero(3), cfg, nullptr); }, "attractor has 3 entries");
  Mat bad = f.x;
  bad(1, 7) = std::nan("");
  expect_throw_with([&] { SedsModel::fit(bad, f.v, xs, cfg, nullptr); }, "x(1, 7) is not finite");
  bad = f.v;
  bad(0, 3) = INFINITY;
  expect_throw_with([&] { SedsModel::fit(f.x, bad, xs, cfg, nullptr); }, "xdot(0, 3) is not finite");
  expect_throw_with([&] { SedsModel::fit(f.x.leftCols(20), f.v.leftCols(20), xs, cfg, nullptr); },
                    "20 samples are too few for 6 components");
  // Enough samples but only 3 distinct ones.
  Mat rep(2, 60), repv(2, 60);
  for (int t = 0; t < 60; ++t) {
    rep.col(t) = f.x.col(t % 3);
    repv.col(t) = f.v.col(t % 3);
  }
  expect_throw_with([&] { SedsModel::fit(rep, repv, xs, cfg, nullptr); }, "fewer distinct samples");
  SedsConfig bad_cfg;
  bad_cfg.objective = "likelihood";
  expect_throw_with([&] { SedsModel::fit(f.x, f.v, xs, bad_cfg, nullptr); },
                    "'likelihood' is not implemented");
  bad_cfg = SedsConfig();
  bad_cfg.components = -1;  // 0 is valid: K chosen by BIC
  expect_throw_with([&] { SedsModel::fit(f.x, f.v, xs, bad_cfg, nullptr); }, "config.components = -1");
  bad_cfg = SedsConfig();
  bad_cfg.min_eigen_margin = 0;
  expect_throw_with([&] { SedsModel::fit(f.x, f.v, xs, bad_cfg, nullptr); }, "min_eigen_margin");
  bad_cfg = SedsConfig();
  bad_cfg.solver = "sqp";
  expect_throw_with([&] { SedsModel::fit(f.x, f.v, xs, bad_cfg, nullptr); }, "config.solver 'sqp' must be");
  SedsPolicy policy(f.model);
  Vec x3 = Vec::Zero(3), y(2);
  expect_throw_with([&] { policy.evaluate(x3, y); }, "expected 2");
}

// The objective's analytic gradient at p against central finite differences; returns the latter.
Vec expect_gradient_matches(seds_detail::MseObjective& obj, const Vec& p) {
  Vec grad(p.size());
  obj.evaluate(p.data(), grad.data());
  const Vec fd =
      test::finite_difference_gradient([&](const Vec& q) { return obj.evaluate(q.data(), nullptr); }, p);
  EXPECT_LT(test::relative_error(grad, fd), 1e-6)
      << "analytic " << grad.transpose() << "\nfd " << fd.transpose();
  return fd;
}

// A small normalised-scale set for the objective's checks (every 8th fitted sample), and random parameters.
struct SmallSet {
  Mat x, v;
};
const SmallSet& small_set() {
  static const SmallSet s{(subsample(fitted().x, 8).colwise() - demos().attractor) / 20.0,
                          subsample(fitted().v, 8) / 40.0};
  return s;
}
Vec random_params(Eigen::Index n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> dist(0.0, 0.5);
  Vec p(n);
  for (Eigen::Index i = 0; i < n; ++i) p[i] = dist(rng);
  return p;
}

TEST(Seds, AnalyticGradientMatchesFiniteDifferences) {
  seds_detail::MseObjective obj(small_set().x, small_set().v, 3, 1e-3);
  const Vec p = random_params(obj.num_params(), 5);
  const Vec fd = expect_gradient_matches(obj, p);
  // Every parameter block moves the objective (a zero block would hide a missing gradient term).
  for (int i = 0; i < p.size(); ++i) EXPECT_NE(fd[i], 0.0) << "parameter " << i;
  // The parameterisation satisfies the constraint for ANY parameter vector.
  for (int k = 0; k < 3; ++k) {
    const Mat a = obj.a_matrix(p.data(), k);
    EXPECT_LE(Eigen::SelfAdjointEigenSolver<Mat>(a + a.transpose()).eigenvalues().maxCoeff(),
              -1e-3 * (1 - 1e-9));
  }
}

TEST(Seds, BoundedRatesHoldForAnyParametersAndTheGradientMatches) {
  // max_rate bounds |A_k|_2 below it for every parameter vector, large ones included, and the squashing's
  // chain rule matches finite differences.
  const double max_rate = 5.0;
  seds_detail::MseObjective obj(small_set().x, small_set().v, 3, 1e-3, max_rate);
  std::mt19937_64 rng(7);
  for (const double scale : {0.5, 30.0}) {
    std::normal_distribution<double> n(0.0, scale);
    Vec p(obj.num_params());
    for (int i = 0; i < p.size(); ++i) p[i] = n(rng);
    for (int k = 0; k < 3; ++k) {
      const Mat a = obj.a_matrix(p.data(), k);
      EXPECT_LT(Eigen::JacobiSVD<Mat>(a).singularValues()(0), max_rate) << "scale " << scale;
      EXPECT_LE(Eigen::SelfAdjointEigenSolver<Mat>(a + a.transpose()).eigenvalues().maxCoeff(),
                -1e-3 * (1 - 1e-9));
    }
    if (scale > 1) continue;
    expect_gradient_matches(obj, p);
  }
  // The inverse of the squashing gives back B and C inside the bound.
  Mat b(2, 2), c = Mat::Zero(2, 2);
  b << 0.7, 0, -0.4, 0.9;
  c(1, 0) = 0.8;
  Vec p = Vec::Zero(obj.num_params());
  const Mat u = obj.raw_b(b), w = obj.raw_c(c);
  const int per = obj.per_component();
  p[per - 4] = u(0, 0);  // component 0's B block (3 entries) then its C entry
  p[per - 3] = u(1, 0);
  p[per - 2] = u(1, 1);
  p[per - 1] = w(1, 0);
  const Mat a = obj.a_matrix(p.data(), 0);
  Mat expect = -b * b.transpose() - 0.5e-3 * Mat::Identity(2, 2);
  expect += c - c.transpose();
  EXPECT_LT((a - expect).norm(), 1e-12) << a << "\n" << expect;
}

TEST(Seds, DirectParametersAndTheirConstraintHaveMatchingGradients) {
  // The constrained solver's parameters are A_k's entries: the objective's gradient and the constraint's
  // (lambda_max(A_k + A_k^T) + delta, 2 v v^T) both against finite differences, at a random point.
  seds_detail::MseObjective obj(small_set().x, small_set().v, 3, 1e-3, 0.0, /*direct=*/true);
  const Vec p = random_params(obj.num_params(), 11);
  const Vec fd = expect_gradient_matches(obj, p);
  for (int i = 0; i < p.size(); ++i) EXPECT_NE(fd[i], 0.0) << "parameter " << i;
  for (int k = 0; k < 3; ++k) {
    const Mat a = obj.a_matrix(p.data(), k);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) EXPECT_EQ(a(i, j), p[obj.a_offset(k) + 2 * i + j]);  // row-major
    Vec grad(p.size());
    const double c = seds_detail::symmetric_part_constraint(obj, p.data(), k, grad.data());
    EXPECT_NEAR(c, seds_detail::max_symmetric_eigenvalue(a) + 1e-3, 1e-12);
    const Vec cfd = test::finite_difference_gradient(
        [&](const Vec& q) { return seds_detail::symmetric_part_constraint(obj, q.data(), k, nullptr); }, p);
    EXPECT_LT(test::relative_error(grad, cfd), 1e-6) << "component " << k;
  }
}

TEST(Seds, ConstrainedSolverReturnsAFeasibleModelThatImprovesOnItsStart) {
  // The published solver's form: A_k free, the eigenvalue constraints handed to SQP. The returned model
  // satisfies the margin (after the projection that closes the solver's tolerance), fits better than the
  // shared starting point, and, with a rate bound, keeps every |A_k| below it.
  const Fitted& f = fitted();
  SedsConfig cfg;
  cfg.solver = "constrained";
  cfg.max_evals = 300;
  SedsResult r;
  const SedsModel m = SedsModel::fit(f.x, f.v, demos().attractor, cfg, &r);
  EXPECT_TRUE(r.feasible) << r.stop_reason;
  EXPECT_LE(m.max_symmetric_eigenvalues().maxCoeff(), -cfg.min_eigen_margin * (1 - 1e-9));
  EXPECT_LT(r.final_mse, 0.5 * r.initial_mse) << r.stop_reason;
  EXPECT_NEAR(r.initial_mse, f.result.initial_mse, 1e-9 * f.result.initial_mse);  // the same start
  EXPECT_NE(r.stop_reason.find("slsqp"), std::string::npos) << r.stop_reason;
  cfg.max_rate_factor = 3;
  const SedsModel bounded = SedsModel::fit(f.x, f.v, demos().attractor, cfg, &r);
  const double rate = std::sqrt(f.v.colwise().squaredNorm().mean()) /
                      std::sqrt((f.x.colwise() - demos().attractor).colwise().squaredNorm().mean());
  for (const auto& c : bounded.components())
    EXPECT_LE(Eigen::JacobiSVD<Mat>(c.a).singularValues()(0), 3 * rate * (1 + 1e-6));
}

TEST(Seds, ProjectionRestoresFeasibilityAndKeepsTheRotation) {
  Mat a(2, 2);
  a << 0.5, -3.0, 2.0, -0.2;  // A + A^T = [[1, -1], [-1, -0.4]]: indefinite
  const Mat skew = a - a.transpose();
  Mat p = a;
  EXPECT_TRUE(seds_detail::project_to_feasible(1e-3, &p));
  const double lam = Eigen::SelfAdjointEigenSolver<Mat>(p + p.transpose()).eigenvalues().maxCoeff();
  EXPECT_LE(lam, -1e-3);
  EXPECT_GT(lam, -1e-3 - 1e-9);  // the smallest shift, not an arbitrary one
  EXPECT_EQ(p - p.transpose(), skew);
  Mat q = -Mat::Identity(2, 2);
  EXPECT_FALSE(seds_detail::project_to_feasible(1e-3, &q));
  EXPECT_EQ(q, -Mat::Identity(2, 2));
}

TEST(Seds, PolicyMatchesPredictAndDoesNotAllocate) {
  const Fitted& f = fitted();
  SedsPolicy policy(f.model);
  EXPECT_EQ(policy.state_dim(), 2);
  EXPECT_EQ(policy.controlled_dim(), 2);
  EXPECT_EQ(policy.attractor(), demos().attractor);
  const Mat pred = f.model->predict(f.x.leftCols(50));
  Vec y(2);
  for (int t = 0; t < 50; ++t) {
    policy.evaluate(f.x.col(t), y);
    EXPECT_EQ(y, pred.col(t));
  }
  // The prediction is a convex combination of the A_k x~ (responsibilities sum to 1): check one by hand.
  const Vec x0 = f.x.col(0);
  const Vec xt = x0 - demos().attractor;
  Vec logw(f.model->num_components());
  for (int k = 0; k < f.model->num_components(); ++k) {
    const auto& c = f.model->components()[k];
    const Vec r = xt - c.mean;
    logw[k] = std::log(c.prior) - 0.5 * r.dot(c.covariance.ldlt().solve(r)) -
              0.5 * std::log(c.covariance.determinant());
  }
  const Vec w = (logw.array() - logw.maxCoeff()).exp();
  Vec expect = Vec::Zero(2);
  for (int k = 0; k < f.model->num_components(); ++k)
    expect += w[k] / w.sum() * f.model->components()[k].a * xt;
  EXPECT_LT((pred.col(0) - expect).norm(), 1e-9 * expect.norm());
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();  // the checks above ran
  Vec x = x0;
  const std::size_t allocs = test::count_allocations([&] {
    for (int i = 0; i < 100; ++i) policy.evaluate(x, y);
  });
  EXPECT_EQ(allocs, 0u);
}

}  // namespace
}  // namespace andp

namespace andp {
namespace {

TEST(Seds, ComponentsChosenByBicWhenZero) {
  const Fitted& f = fitted();
  SedsConfig cfg;
  cfg.components = 0;  // BIC over K = 1..6 on the joint [x; xdot], as the LPV-DS code's SEDS evaluation
  cfg.max_components = 6;
  cfg.replicates = 2;
  cfg.max_evals = 200;
  SedsResult r;
  const SedsModel m = SedsModel::fit(f.x, f.v, demos().attractor, cfg, &r);
  ASSERT_EQ(r.bic.size(), 6u);
  EXPECT_EQ(r.components, m.num_components());
  EXPECT_GE(r.components, 2);  // one linear system cannot follow the curved demos
  EXPECT_TRUE(r.feasible);
  EXPECT_LT(r.bic[static_cast<size_t>(r.components) - 1], r.bic[0]);
  cfg.replicates = 0;
  EXPECT_THROW(SedsModel::fit(f.x, f.v, demos().attractor, cfg, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace andp
