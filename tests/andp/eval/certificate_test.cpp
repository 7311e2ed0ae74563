#include "andp/eval/certificate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

#include "andp/allocation_counter.hpp"
#include "andp/core/mlp.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/eval/statistics.hpp"
#include "andp/methods/seds/seds.hpp"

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

// Parameters of system i of a 2-D model: A_i = L L^T + eps I + [[0, -skew], [skew, 0]] with
// L = diag(l0, l1) (softplus inverted here, so l0, l1 > 0 are the diagonal itself).
void set_system(AndpModel& model, Vec& p, int i, double l0, double l1, double skew) {
  const int per = model.matrices().params_per_matrix();  // 2-D: l00, l10, l11, s10
  p[i * per + 0] = softplus_inverse(l0);
  p[i * per + 1] = 0.0;
  p[i * per + 2] = softplus_inverse(l1);
  p[i * per + 3] = skew;
}

// A model with random network weights (scale `scale`) and hand-set systems; bias[i] is added to the
// network's output for system i (a large one makes that system dominate).
std::shared_ptr<AndpModel> hand_model(int state_dim, int num_systems, double eps, uint64_t seed,
                                      const std::function<void(AndpModel&, Vec&)>& systems,
                                      const std::vector<double>& bias = {}) {
  MlpConfig mc;
  mc.layers = {state_dim, 16, num_systems};
  AndpConfig ac;
  ac.state_dim = state_dim;
  ac.controlled_dim = 2;
  ac.num_systems = num_systems;
  ac.eps = eps;
  auto model = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(2));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Vec p(model->num_params());
  for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
  systems(*model, p);
  for (size_t i = 0; i < bias.size(); ++i) p[p.size() - num_systems + static_cast<int>(i)] += bias[i];
  model->set_params(p);
  return model;
}

Mat square_data(double half) {
  Mat data(2, 2);
  data << -half, half, -half, half;
  return data;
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
  EXPECT_LE(c.empirical.worst_v_increase, c.empirical.v_tolerance);
  EXPECT_GE(c.empirical.horizon, c.matrices.guaranteed_time);
  EXPECT_TRUE(c.empirical.dt_resolves);
  EXPECT_NEAR(c.empirical.dt * c.matrices.sigma, kStepResolution, 1e-12);
  EXPECT_TRUE(c.reason.empty()) << c.reason;
  EXPECT_NE(to_text(c).find("PASSED"), std::string::npos);
}

// A check that would prove nothing fails with the reason instead of passing.
TEST(Certificate, VacuousChecksFailWithTheReason) {
  // eps = 1e300: every number of the proof overflows (sigma^2 = inf, Euler bound 0, horizon ~1e-299 s).
  MlpConfig mc;
  mc.layers = {2, 8, 3};
  AndpConfig ac;
  ac.num_systems = 3;
  ac.eps = 1e300;
  auto huge = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(2));
  std::mt19937_64 rng(1);
  huge->initialize(2e300, 0.1, rng);
  StabilityCheckConfig cfg;
  cfg.starts = 20;
  const Certificate h = certify(huge, square_data(1), cfg);
  EXPECT_FALSE(h.passed) << to_text(h);
  EXPECT_NE(h.reason.find("outside double precision"), std::string::npos) << h.reason;

  // A start box shrunk onto the attractor, far below the data the network was normalised on.
  auto model = random_model(3, 1.0);
  auto& mlp = dynamic_cast<Mlp&>(model->mutable_network());
  mlp.set_input_normalization(Vec::Zero(2), Vec::Constant(2, 0.05));  // data std 20 per coordinate
  const Certificate ok = certify(model, square_data(20), cfg);
  EXPECT_TRUE(ok.passed) << to_text(ok);
  const Certificate tiny = certify(model, square_data(1e-9), cfg);
  EXPECT_FALSE(tiny.passed) << to_text(tiny);
  EXPECT_NE(tiny.reason.find("does not cover the data"), std::string::npos) << tiny.reason;

  // A box collapsed onto an attractor far from the origin: the radius is below the coordinates' resolution.
  AndpConfig far_cfg;
  far_cfg.num_systems = 3;
  auto far = std::make_shared<AndpModel>(far_cfg, std::make_unique<Mlp>(mc), Vec::Constant(2, 1e3));
  far->initialize(1.0, 0.1, rng);
  Mat box(2, 2);
  box << 1e3, 1e3 + 1e-7, 1e3, 1e3 + 1e-7;
  const Certificate collapsed = certify(far, box, cfg);
  EXPECT_FALSE(collapsed.passed) << to_text(collapsed);
  EXPECT_NE(collapsed.reason.find("collapsed onto the attractor"), std::string::npos) << collapsed.reason;

  // Settings that check nothing are refused up front.
  for (double scale : {0.0, -5.0, std::numeric_limits<double>::infinity()}) {
    StabilityCheckConfig bad = cfg;
    bad.box_scale = scale;
    EXPECT_THROW(certify(model, square_data(20), bad), std::invalid_argument) << scale;
  }
  StabilityCheckConfig none = cfg;
  none.starts = 0;
  EXPECT_THROW(certify(model, square_data(20), none), std::invalid_argument);
}

TEST(Certificate, BatchedRolloutsMatchThePolicyRollouts) {
  // certify(model, ...) integrates in batches through AndpModel::forward; certify(model, policy, ...) one
  // start at a time through the policy: the same starts, steps and verdicts.
  auto model = random_model(6, 1.0);
  StabilityCheckConfig cfg;
  cfg.starts = 300;  // more than one batch of lanes
  AndpStatePolicy policy(model);
  const Certificate a = certify(model, square_data(1), cfg);
  const Certificate b = certify(*model, policy, square_data(1), cfg);
  EXPECT_TRUE(a.passed) << to_text(a);
  EXPECT_EQ(a.empirical.converged, b.empirical.converged);
  EXPECT_EQ(a.empirical.monotone, b.empirical.monotone);
  EXPECT_NEAR(a.empirical.worst_final_distance, b.empirical.worst_final_distance, 1e-9);
  EXPECT_NEAR(a.empirical.worst_v_increase, b.empirical.worst_v_increase, 1e-9);
}

TEST(Certificate, GuaranteedTimeMatchesAHandComputation) {
  // Every A_i = L L^T + eps I with L ~ 0 (softplus(-40)): A_i = eps I, so mu = eps = 0.5 and cond(R) = 1.
  auto model = hand_model(2, 3, 0.5, 3, [](AndpModel& m, Vec& p) {
    for (int i = 0; i < 3; ++i) set_system(m, p, i, 1e-17, 1e-17, 0.0);
  });
  Mat data(2, 2);
  data << -1, 1, -2, 2;  // box 3x: [-3, 3] x [-6, 6]
  // Attractor (0.5, 1): farthest corner (-3, -6), R0 = sqrt(3.5^2 + 7^2) = sqrt(61.25);
  // r = 0.01 |(2, 4)| = 0.01 sqrt(20); t = ln(R0 / r) / 0.5 = 2 ln(100 sqrt(61.25 / 20)) = 2 ln(175).
  Vec attractor(2);
  attractor << 0.5, 1;
  auto shifted = std::make_shared<AndpModel>(model->config(), model->network().clone(), attractor);
  shifted->set_params(model->params());
  StabilityCheckConfig cfg;
  cfg.starts = 100;
  const Certificate c = certify(shifted, data, cfg);
  EXPECT_NEAR(c.matrices.mu, 0.5, 1e-12);
  EXPECT_NEAR(c.matrices.metric_condition, 1.0, 1e-12);
  EXPECT_NEAR(c.matrices.farthest_start, std::sqrt(61.25), 1e-12);
  EXPECT_NEAR(c.matrices.radius, 0.01 * std::sqrt(20.0), 1e-12);
  EXPECT_NEAR(c.matrices.guaranteed_time, 2 * std::log(175.0), 1e-9);
  EXPECT_NEAR(guaranteed_time(0.5, 2.0, 10.0, 0.1), 2 * std::log(200.0), 1e-12);
  EXPECT_EQ(guaranteed_time(0.5, 1.0, 0.1, 0.2), 0.0);  // already inside
  EXPECT_TRUE(std::isinf(guaranteed_time(0.0, 1.0, 1.0, 0.1)));
  // The field is exactly xdot = -0.5 e here, so the farthest starts need almost all of that time.
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_NEAR(c.empirical.horizon, kHorizonFactor * c.matrices.guaranteed_time, c.empirical.dt);
}

TEST(Certificate, StiffModelPasses) {
  // System 0 rotates fast and contracts slowly (skew 40, symmetric part eps): sigma / mu > 100. RK4 at
  // dt = 0.25 / sigma resolves the rotation; a step far above 1 / sigma would not.
  auto model = hand_model(2, 3, 0.1, 7, [](AndpModel& m, Vec& p) {
    set_system(m, p, 0, 1e-17, 1e-17, 40.0);
    set_system(m, p, 1, 2.0, 1.0, -3.0);
    set_system(m, p, 2, 0.5, 3.0, 1.0);
  });
  StabilityCheckConfig cfg;
  cfg.starts = 50;
  const Certificate c = certify(model, square_data(1), cfg);
  ASSERT_GT(c.matrices.sigma / c.matrices.mu, 100);
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_EQ(c.empirical.monotone, 50);
  EXPECT_EQ(c.empirical.converged, 50);
  // A user step far above 1 / sigma is reported as such, and a failure then names the integrator.
  cfg.dt = 4 / c.matrices.sigma;
  const Certificate coarse = certify(model, square_data(1), cfg);
  EXPECT_FALSE(coarse.empirical.dt_resolves);
  EXPECT_NE(to_text(coarse).find("ABOVE the resolution bound"), std::string::npos) << to_text(coarse);
  if (!coarse.passed) {
    EXPECT_NE(coarse.reason.find("integrator"), std::string::npos) << coarse.reason;
  }
}

TEST(Certificate, SlowModelPassesThanksToTheHorizon) {
  // A 3-state model (d_c = 2) whose slow system (rate mu = eps = 0.01 1/s) dominates while the others are
  // fast: a horizon set from the systems' mean rate ends before the slow starts arrive.
  const auto fast = [](AndpModel& m, Vec& p) {
    set_system(m, p, 0, 1e-17, 1e-17, 0.2);
    for (int i = 1; i < 4; ++i) set_system(m, p, i, 1.5, 1.2, 0.5 * i);
  };
  auto model = hand_model(3, 4, 0.01, 5, fast, {4.0, 0, 0, 0});
  Mat data(3, 2);
  data << -1, 1, -1, 1, -1, 1;
  StabilityCheckConfig cfg;
  cfg.starts = 40;
  const Certificate c = certify(model, data, cfg);
  EXPECT_NEAR(c.matrices.mu, 0.01, 1e-9);
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_GE(c.empirical.horizon, c.matrices.guaranteed_time);
  // The old default horizon, 20 / (mean lambda_min / 2), leaves starts outside the radius: not a defect,
  // and the report says the horizon is the cause.
  double mean_rate = 0;
  for (double l : c.matrices.lambda_min_sym) mean_rate += 0.5 * l / 4;
  StabilityCheckConfig short_cfg = cfg;
  short_cfg.horizon = 20 / mean_rate;
  ASSERT_LT(short_cfg.horizon, c.matrices.guaranteed_time);
  const Certificate s = certify(model, data, short_cfg);
  EXPECT_FALSE(s.passed);
  EXPECT_LT(s.empirical.converged, s.empirical.starts);
  EXPECT_EQ(s.empirical.monotone, s.empirical.starts);
  EXPECT_NE(s.reason.find("below the guaranteed time"), std::string::npos) << s.reason;
}

TEST(Certificate, TinyMuEndsWithinTheStepBudgetAsNotChecked) {
  // eps = 1e-7 and a dominating system at that rate: the guaranteed time is ~1e8 s, which at the resolving
  // step would take ~1e9 steps per rollout. The check stops at its budget (here max_steps, the per-rollout
  // budget that kCheckStepsPerRollout and kCheckStepBudget set by default) and says NOT CHECKED, not FAILED:
  // no V increase was seen, the starts just had not arrived.
  const auto slow = [](AndpModel& m, Vec& p) {
    set_system(m, p, 0, 1e-17, 1e-17, 0.2);
    for (int i = 1; i < 4; ++i) set_system(m, p, i, 1.5, 1.2, 0.5 * i);
  };
  auto model = hand_model(3, 4, 1e-7, 5, slow, {30.0, 0, 0, 0});
  Mat data(3, 2);
  data << -1, 1, -1, 1, -1, 1;
  StabilityCheckConfig cfg;
  cfg.starts = 40;
  cfg.max_steps = 2000;
  const auto t0 = std::chrono::steady_clock::now();
  const Certificate c = certify(model, data, cfg);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(c.matrices.guaranteed_time, 1e7);
  EXPECT_FALSE(c.passed);
  EXPECT_TRUE(c.over_budget) << to_text(c);
  EXPECT_LE(c.empirical.horizon / c.empirical.dt, cfg.max_steps + 1e-6);
  EXPECT_NE(c.reason.find("above the budget"), std::string::npos) << c.reason;
  EXPECT_NE(to_text(c).find("stability certificate: NOT CHECKED"), std::string::npos);
  EXPECT_LT(seconds, 60);
  // A budget that suffices (max_steps above what the horizon needs) is no cap: the usual verdict.
  auto fine = hand_model(3, 4, 0.01, 5, slow, {4.0, 0, 0, 0});
  StabilityCheckConfig small = cfg;
  small.starts = 40;
  small.max_steps = 10'000'000;
  const Certificate f = certify(fine, data, small);
  EXPECT_TRUE(f.passed) << to_text(f);
  EXPECT_FALSE(f.over_budget);
}

TEST(Certificate, SedsModelIsCertifiedFromItsSystems) {
  // Two components with known A_k: the proof's rates are -lambda_max(A_k + A_k^T), its norms |A_k|.
  SedsModel::Component c0, c1;
  c0.prior = 0.4;
  c0.mean = (Vec(2) << -3, 1).finished();
  c0.covariance = 4 * Mat::Identity(2, 2);
  c0.a = (Mat(2, 2) << -1.0, 2.0, -2.0, -1.0).finished();  // A + A^T = -2 I, |A| = sqrt(5)
  c1.prior = 0.6;
  c1.mean = (Vec(2) << 2, 2).finished();
  c1.covariance = Mat::Identity(2, 2);
  c1.a = (Mat(2, 2) << -0.5, 0.0, 0.0, -3.0).finished();  // lambda_max(A + A^T) = -1, |A| = 3
  const auto model = std::make_shared<const SedsModel>((Vec(2) << 1, -1).finished(),
                                                       std::vector<SedsModel::Component>{c0, c1});
  const MatrixCertificate m = certify_matrices(*model);
  ASSERT_EQ(m.lambda_min_sym.size(), 2u);
  EXPECT_NEAR(m.lambda_min_sym[0], 2.0, 1e-12);
  EXPECT_NEAR(m.lambda_min_sym[1], 1.0, 1e-12);
  EXPECT_NEAR(m.mu, 0.5, 1e-12);
  EXPECT_NEAR(m.sigma, 3.0, 1e-12);
  EXPECT_TRUE(m.premise);
  EXPECT_NEAR(m.euler_step_bound, 2 * 0.5 / 9.0, 1e-12);
  Mat data(2, 2);
  data << -5, 5, -4, 4;
  StabilityCheckConfig cfg;
  cfg.starts = 100;
  const Certificate c = certify(model, data, cfg);
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_EQ(c.empirical.converged, 100);
  EXPECT_GE(c.empirical.horizon, c.matrices.guaranteed_time);
}

TEST(Certificate, LearnedMetricModelPassesWithVInTheMetric) {
  // Random parameters, learned R: V = |R e|^2 decreases, |e| need not.
  std::shared_ptr<AndpModel> model;
  for (uint64_t seed = 0; seed < 50 && !model; ++seed) {
    MlpConfig mc;
    mc.layers = {2, 16, 4};
    AndpConfig ac;
    ac.num_systems = 4;
    ac.eps = 0.1;
    ac.learned_metric = true;
    auto m = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(2));
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    Vec p(m->num_params());
    for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
    m->set_params(p);
    if (certify_matrices(*m).metric_condition > 3) model = m;
  }
  ASSERT_TRUE(model);
  StabilityCheckConfig cfg;
  cfg.starts = 100;
  const Certificate c = certify(model, square_data(1), cfg);
  EXPECT_GT(c.matrices.metric_condition, 3);
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_TRUE(c.empirical.metric_used);
  EXPECT_TRUE(c.matrices.metric.isApprox(model->metric()));
  EXPECT_EQ(to_json(c)["matrices"]["metric"].size(), 2u);
  // The guarantee carries cond(R): t = ln(cond(R) R0 / r) / mu.
  EXPECT_NEAR(
      c.matrices.guaranteed_time,
      std::log(c.matrices.metric_condition * c.matrices.farthest_start / c.matrices.radius) / c.matrices.mu,
      1e-9);
  // Measured in the Euclidean norm instead, the same rollouts are not monotone: the check measures |R e|^2.
  AndpStatePolicy policy(model);
  StabilityCheckConfig plain = cfg;
  plain.starts = 50;
  plain.dt = c.empirical.dt;
  plain.horizon = c.empirical.horizon;
  const StabilityCheck euclid = check_stability(policy, square_data(1), model->attractor(), plain);
  EXPECT_LT(euclid.monotone, euclid.starts);
  const StabilityCheck in_metric =
      check_stability(policy, square_data(1), model->attractor(), plain, model->metric());
  EXPECT_EQ(in_metric.monotone, in_metric.starts);
}

TEST(Certificate, BrokenPolicyFailsWithAVIncrease) {
  // The model's field flipped in a band: the matrix part still holds (it is the model's), the rollouts of
  // the policy must catch the defect.
  struct Flipped final : VelocityField {
    explicit Flipped(std::shared_ptr<const AndpModel> m) : inner(std::move(m)) {}
    int state_dim() const override { return inner.state_dim(); }
    int controlled_dim() const override { return inner.controlled_dim(); }
    void evaluate(const ConstVecRef& x, VecRef v) override {
      inner.evaluate(x, v);
      if (x[0] > 1.0 && x[0] < 2.0) v = -v;
    }
    AndpStatePolicy inner;
  };
  auto model = random_model(4, 1.0);
  Flipped broken(model);
  StabilityCheckConfig cfg;
  cfg.starts = 40;
  const Certificate good = certify(*model, broken.inner, square_data(1), cfg);
  EXPECT_TRUE(good.passed) << to_text(good);
  const Certificate c = certify(*model, broken, square_data(1), cfg);
  EXPECT_TRUE(c.matrices.premise);
  EXPECT_FALSE(c.passed);
  EXPECT_LT(c.empirical.monotone, c.empirical.starts);
  EXPECT_GT(c.empirical.worst_v_increase, c.empirical.v_tolerance);
  EXPECT_NE(c.reason.find("V increase"), std::string::npos) << c.reason;
  EXPECT_NE(to_text(c).find("FAILED"), std::string::npos);
}

TEST(Rollout, ControlLoopStepDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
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
