#include "andp/certificate.hpp"

#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "andp/mlp.hpp"
#include "andp/rollout.hpp"

namespace andp {
namespace {

std::shared_ptr<AndpModel> random_model(uint64_t seed, double scale) {
  MlpConfig mc;
  mc.layers = {2, 16, 6};
  AndpConfig ac;
  ac.num_systems = 6;
  ac.eps = 0.05;
  auto model = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(2));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, scale);
  Vec p(model->num_params());
  for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
  model->set_params(p);
  return model;
}

TEST(Certificate, MatrixPartMatchesTheConstruction) {
  for (uint64_t seed = 0; seed < 5; ++seed) {
    auto model = random_model(seed, 2.0);
    const MatrixCertificate c = certify_matrices(*model);
    ASSERT_TRUE(c.positive_definite);
    for (double l : c.lambda_min_sym) EXPECT_GE(l, 2 * model->config().eps * (1 - 1e-9));
    EXPECT_NEAR(c.euler_step_bound, 2 * c.mu / (c.sigma * c.sigma), 1e-15);
  }
}

TEST(Certificate, EulerInsideTheBoundNeverIncreasesTheDistance) {
  // The analytic claim: for h < 2 mu / sigma^2 every Euler step contracts |x - x*|, whatever the weights.
  for (uint64_t seed = 0; seed < 5; ++seed) {
    auto model = random_model(seed, 1.5);
    const MatrixCertificate c = certify_matrices(*model);
    AndpStatePolicy policy(model);
    RolloutWorkspace ws(policy);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-50, 50);
    for (int start = 0; start < 50; ++start) {
      Vec x(2);
      x << u(rng), u(rng);
      for (int k = 0; k < 200; ++k) {
        const double before = x.norm();
        integrate_step(policy, Integrator::kEuler, 0.99 * c.euler_step_bound, x, ws);
        ASSERT_LT(x.norm(), before) << "seed " << seed << " start " << start << " step " << k;
      }
    }
  }
}

TEST(Certificate, RandomStartsFarOutsideTheDataConverge) {
  auto model = random_model(11, 1.0);
  Mat data(2, 2);
  data << -1, 1, -1, 1;
  StabilityCheckConfig cfg;
  cfg.starts = 200;
  cfg.box_scale = 30;  // starts up to 30x the data's extent away
  const Certificate c = certify(model, data, cfg);
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_EQ(c.empirical.converged, 200);
  EXPECT_EQ(c.empirical.monotone, 200);
  EXPECT_LE(c.empirical.worst_v_increase, 1e-12);
  EXPECT_NE(to_text(c).find("PASSED"), std::string::npos);
}

TEST(Certificate, EmpiricalCheckCatchesAnUnstableField) {
  // A field that pushes away from the attractor: the check must report it, not pass it.
  struct Repeller final : VelocityField {
    int state_dim() const override { return 2; }
    int controlled_dim() const override { return 2; }
    void evaluate(const ConstVecRef& x, VecRef v) override { v = 0.5 * x; }
  } repeller;
  Mat data = Mat::Random(2, 10);
  StabilityCheckConfig cfg;
  cfg.starts = 20;
  cfg.horizon = 5;
  const StabilityCheck e = check_stability(repeller, data, Vec::Zero(2), cfg);
  EXPECT_EQ(e.converged, 0);
  EXPECT_EQ(e.monotone, 0);
  EXPECT_GT(e.worst_v_increase, 0);
}

TEST(Rollout, ControlLoopStepDoesNotAllocate) {
  auto model = random_model(2, 1.0);
  AndpStatePolicy policy(model);
  RolloutWorkspace ws(policy);
  Vec x = Vec::Constant(2, 3.0);
  integrate_step(policy, Integrator::kRk4, 0.01, x, ws);
  const auto allocs = test::count_allocations([&] {
    for (int k = 0; k < 100; ++k) {
      integrate_step(policy, Integrator::kEuler, 0.01, x, ws);
      integrate_step(policy, Integrator::kRk4, 0.01, x, ws);
    }
  });
  EXPECT_EQ(allocs, 0u);
}

}  // namespace
}  // namespace andp
