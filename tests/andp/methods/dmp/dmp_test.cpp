// DMP baseline: the regression reproduces a demonstration it was fitted to, the weights are the locally
// weighted regression's closed form, every rollout converges to the goal, the lifted system is the
// paper's equations, JSON round trip bit for bit, the registry entry, input validation and an
// allocation-free policy.
#include "andp/methods/dmp/dmp.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "andp/allocation_counter.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/io/method_registry.hpp"

namespace andp {
namespace {

// A planar curve from y0 to the goal (0, 0) in T seconds with zero velocity at both ends, sampled at dt:
// y(t) = (1 - p(t)) y0 + bump(t) (c, -c), p the minimum-jerk profile, bump = sin^2(pi t / T).
struct Curve {
  Mat x, v;
  Vec t;
};
Curve curve(const Vec& y0, double c, double T, double dt) {
  const int n = static_cast<int>(std::round(T / dt)) + 1;
  Curve out{Mat(2, n), Mat(2, n), Vec(n)};
  for (int k = 0; k < n; ++k) {
    const double t = k * dt, u = t / T;
    const double p = 10 * std::pow(u, 3) - 15 * std::pow(u, 4) + 6 * std::pow(u, 5);
    const double dp = (30 * u * u - 60 * u * u * u + 30 * std::pow(u, 4)) / T;
    const double b = std::pow(std::sin(M_PI * u), 2), db = M_PI / T * std::sin(2 * M_PI * u);
    out.t(k) = t;
    out.x.col(k) = (1 - p) * y0 + b * Vec::Constant(2, c).cwiseProduct(Vec((Vec(2) << 1, -1).finished()));
    out.v.col(k) = -dp * y0 + db * Vec::Constant(2, c).cwiseProduct(Vec((Vec(2) << 1, -1).finished()));
  }
  return out;
}

DmpModel fit_one(const Curve& c, const DmpConfig& cfg, DmpResult* r = nullptr) {
  return DmpModel::fit(c.x, c.v, c.t, std::vector<int>(c.t.size(), 0), Vec::Zero(2), cfg, r);
}

Mat positions(const Rollout& r) { return r.x.topRows(2); }

TEST(Dmp, ReproducesTheDemonstrationItWasFittedTo) {
  const Curve c = curve((Vec(2) << -30, 20).finished(), 12.0, 3.0, 0.005);
  DmpConfig cfg;
  cfg.basis = 50;
  DmpResult res;
  const auto model = std::make_shared<DmpModel>(fit_one(c, cfg, &res));
  EXPECT_GT(res.forcing_r2, 0.99);
  EXPECT_NEAR(res.tau, 3.0, 1e-12);
  auto policy = model->make_policy();
  RolloutConfig rc;
  rc.dt = 0.005;
  rc.max_steps = static_cast<int>(c.t.size()) - 1;
  rc.integrator = Integrator::kRk4;
  const Mat path = positions(rollout(*policy, c.x.col(0), rc));
  // Sample for sample in time: the extent is about 40, the error well below 1 % of it.
  EXPECT_LT((path - c.x).colwise().norm().maxCoeff(), 0.3);
}

TEST(Dmp, WeightsAreTheLocallyWeightedRegression) {
  const Curve c = curve((Vec(2) << 10, -5).finished(), 3.0, 2.0, 0.01);
  for (const bool scaled : {true, false}) {
    DmpConfig cfg;
    cfg.basis = 8;
    cfg.scale_by_amplitude = scaled;
    const DmpModel m = fit_one(c, cfg);
    const DmpModel::Params& p = m.params();
    // Closed form by brute force: w_ij = sum psi_i xi f / sum psi_i xi^2 with the targets from the same
    // derivative (central differences of v); tau = 2 s, g = 0.
    const int n = static_cast<int>(c.t.size());
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < cfg.basis; ++i) {
        double num = 0, den = 0;
        for (int k = 0; k < n; ++k) {
          const int a = std::max(k - 1, 0), b = std::min(k + 1, n - 1);
          const double acc = (c.v(j, b) - c.v(j, a)) / (c.t(b) - c.t(a));
          const double s = std::exp(-cfg.alpha_s * c.t(k) / 2.0);
          const double f = 4.0 * acc - cfg.alpha_z * (cfg.beta_z * (0 - c.x(j, k)) - 2.0 * c.v(j, k));
          const double xi = s * (scaled ? 0 - c.x(j, 0) : 1.0);
          const double psi = std::exp(-p.widths(i) * std::pow(s - p.centers(i), 2));
          num += psi * xi * f;
          den += psi * xi * xi;
        }
        EXPECT_NEAR(p.weights(j, i), num / den, 1e-9 * std::abs(num / den) + 1e-9)
            << "scaled " << scaled << " j " << j << " i " << i;
      }
  }
}

TEST(Dmp, TheLiftedSystemIsThePapersEquations) {
  const Curve c = curve((Vec(2) << 10, -5).finished(), 3.0, 2.0, 0.01);
  DmpConfig cfg;
  cfg.scale_by_amplitude = true;
  const auto model = std::make_shared<DmpModel>(fit_one(c, cfg));
  DmpSystem sys(model);
  ASSERT_EQ(sys.state_dim(), 7);
  ASSERT_EQ(sys.controlled_dim(), 5);
  ASSERT_EQ(sys.demo_dim(), 2);
  Vec state(7);
  sys.lift((Vec(2) << 3, 4).finished(), state);
  EXPECT_EQ(state, (Vec(7) << 3, 4, 0, 0, 1, 3, 4).finished());
  state << 1.5, -2, 0.7, 0.3, 0.4, 3, 4;
  Vec out(5), f(2);
  sys.evaluate(state, out);
  sys.forcing(0.4, state.tail(2), f);
  const DmpModel::Params& p = model->params();
  for (int j = 0; j < 2; ++j) {
    EXPECT_DOUBLE_EQ(out(j), state(2 + j) / p.tau);
    EXPECT_NEAR(out(2 + j), (p.alpha_z * (p.beta_z * (0 - state(j)) - state(2 + j)) + f(j)) / p.tau, 1e-12);
  }
  EXPECT_DOUBLE_EQ(out(4), -p.alpha_s * 0.4 / p.tau);
  // f = (sum psi w / sum psi) s (g - y0), by hand.
  Vec psi = (-(p.widths.array() * (0.4 - p.centers.array()).square())).exp();
  const Vec expect = (p.weights * psi / psi.sum()) * 0.4;
  EXPECT_NEAR(f(0), expect(0) * (0 - 3), 1e-9 * std::abs(f(0)) + 1e-12);
  EXPECT_NEAR(f(1), expect(1) * (0 - 4), 1e-9 * std::abs(f(1)) + 1e-12);
}

TEST(Dmp, EveryRolloutConvergesToTheGoal) {
  const Curve c = curve((Vec(2) << -30, 20).finished(), 12.0, 3.0, 0.005);
  const auto model = std::make_shared<DmpModel>(fit_one(c, DmpConfig{}));
  auto policy = model->make_policy();
  RolloutConfig rc;
  rc.dt = 0.01;
  rc.max_steps = 3000;  // 10 x tau
  for (const Vec& x0 : {Vec((Vec(2) << -30, 20).finished()), Vec((Vec(2) << 90, -60).finished()),
                        Vec((Vec(2) << 0.5, 0.5).finished()), Vec((Vec(2) << 0, 0).finished())}) {
    const Mat path = positions(rollout(*policy, x0, rc));
    EXPECT_LT(path.col(path.cols() - 1).norm(), 1e-3) << x0.transpose();
  }
}

TEST(Dmp, FitsSeveralDemosWithOneSetOfWeights) {
  // Two demos of the same shape, scaled by their start (the amplitude scaling's invariance): one DMP
  // reproduces both.
  const Curve a = curve((Vec(2) << -30, 20).finished(), 12.0, 3.0, 0.005);
  const Curve b = curve((Vec(2) << -15, 10).finished(), 6.0, 3.0, 0.005);
  const int n = static_cast<int>(a.t.size());
  Mat x(2, 2 * n), v(2, 2 * n);
  Vec t(2 * n);
  x << a.x, b.x;
  v << a.v, b.v;
  t << a.t, b.t;
  std::vector<int> demo(2 * n, 0);
  std::fill(demo.begin() + n, demo.end(), 1);
  DmpConfig cfg;
  cfg.basis = 50;
  cfg.scale_by_amplitude = true;
  DmpResult res;
  const auto model = std::make_shared<DmpModel>(DmpModel::fit(x, v, t, demo, Vec::Zero(2), cfg, &res));
  EXPECT_EQ(res.demos, 2);
  EXPECT_GT(res.forcing_r2, 0.99);
  auto policy = model->make_policy();
  RolloutConfig rc;
  rc.dt = 0.005;
  rc.max_steps = n - 1;
  rc.integrator = Integrator::kRk4;
  EXPECT_LT((positions(rollout(*policy, b.x.col(0), rc)) - b.x).colwise().norm().maxCoeff(), 0.15);
}

TEST(Dmp, JsonRoundTripIsBitForBit) {
  const Curve c = curve((Vec(2) << 10, -5).finished(), 3.0, 2.0, 0.01);
  const auto model = std::make_shared<DmpModel>(fit_one(c, DmpConfig{}));
  const auto back =
      std::make_shared<DmpModel>(DmpModel::from_json(nlohmann::json::parse(model->to_json().dump())));
  EXPECT_EQ(back->params().weights, model->params().weights);
  EXPECT_EQ(back->params().tau, model->params().tau);
  auto p1 = model->make_policy(), p2 = back->make_policy();
  Vec s(7), o1(5), o2(5);
  s << 1, 2, 3, 4, 0.3, 5, 6;
  p1->evaluate(s, o1);
  p2->evaluate(s, o2);
  EXPECT_EQ(o1, o2);
  nlohmann::json file;
  model->write_fields(file);
  EXPECT_EQ(DmpModel::from_fields(file, 2, 2)->params().weights, model->params().weights);
  EXPECT_THROW(DmpModel::from_fields(file, 3, 3), std::runtime_error);
}

TEST(Dmp, BadFilesAndDataAreRefusedWithTheField) {
  const Curve c = curve((Vec(2) << 10, -5).finished(), 3.0, 2.0, 0.01);
  nlohmann::json j = fit_one(c, DmpConfig{}).to_json();
  j["weights"][1][3] = "x";
  try {
    DmpModel::from_json(j);
    FAIL() << "accepted a string weight";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("weights[1][3]"), std::string::npos) << e.what();
  }
  j = fit_one(c, DmpConfig{}).to_json();
  j["tau"] = -1.0;
  EXPECT_THROW(DmpModel::from_json(j), std::runtime_error);
  const std::vector<int> one(c.t.size(), 0);
  Vec t = c.t;
  t(5) = t(4);
  EXPECT_THROW(DmpModel::fit(c.x, c.v, t, one, Vec::Zero(2), DmpConfig{}, nullptr), std::invalid_argument);
  EXPECT_THROW(DmpModel::fit(c.x, c.v, Vec(), one, Vec::Zero(2), DmpConfig{}, nullptr),
               std::invalid_argument);
  DmpConfig bad;
  bad.basis = 1;
  EXPECT_THROW(DmpModel::fit(c.x, c.v, c.t, one, Vec::Zero(2), bad, nullptr), std::invalid_argument);
}

TEST(Dmp, TheRegistryTrainsItFromTimedDataOnly) {
  const Curve c = curve((Vec(2) << 10, -5).finished(), 3.0, 2.0, 0.01);
  const Method& m = find_method("dmp");
  MethodData data{c.x, c.v, Vec::Zero(2), Mat(), Vec(), {}};
  EXPECT_THROW(m.train(data, MethodConfig{}, nullptr), std::invalid_argument);  // no times
  data.t = c.t;
  data.demo_of_sample.assign(c.t.size(), 0);
  const MethodFit fit = m.train(data, MethodConfig{}, nullptr);
  EXPECT_EQ(fit.model->kind(), "dmp");
  EXPECT_EQ(fit.summary.at("demos"), 1);
  EXPECT_NE(dynamic_cast<LiftedField*>(fit.model->make_policy().get()), nullptr);
}

TEST(Dmp, PolicyEvaluationDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  const Curve c = curve((Vec(2) << 10, -5).finished(), 3.0, 2.0, 0.01);
  const auto model = std::make_shared<DmpModel>(fit_one(c, DmpConfig{}));
  auto policy = model->make_policy();
  Vec s(7), out(5);
  s << 1, 2, 3, 4, 0.3, 5, 6;
  policy->evaluate(s, out);
  const std::size_t allocs = test::count_allocations([&] {
    for (int i = 0; i < 100; ++i) policy->evaluate(s, out);
  });
  EXPECT_EQ(allocs, 0u);
}

}  // namespace
}  // namespace andp
