#include "andp/learn/rollout_loss.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "andp/core/mlp.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/test_helpers.hpp"

namespace andp {
namespace {

// A smooth (tanh) ANDP on a 3-D state whose first 2 entries are controlled, with random parameters.
std::shared_ptr<AndpModel> random_model(bool learned_metric, double input_radius, uint64_t seed) {
  MlpConfig mc;
  mc.layers = {3, 8, 4};
  mc.activation = Activation::kTanh;
  mc.input_radius = input_radius;
  AndpConfig cfg;
  cfg.state_dim = 3;
  cfg.num_systems = 4;
  cfg.eps = 0.05;
  cfg.learned_metric = learned_metric;
  auto model = std::make_shared<AndpModel>(cfg, std::make_unique<Mlp>(mc), Vec::Zero(2));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.7);
  Vec p(model->num_params());
  for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
  model->set_params(p);
  return model;
}

// Two demos of 9 and 7 samples on a spiral-ish path, with uneven time steps, and x_nc a constant per demo.
struct Demos {
  Mat x;  // 3 x 16
  Mat xdot;
  Vec t;
  std::vector<int> demo;
  Mat xc() const { return x.topRows(2); }
};

Demos make_demos() {
  Demos d{Mat(3, 16), Mat(2, 16), Vec(16), std::vector<int>(16)};
  for (int s = 0; s < 16; ++s) {
    const int demo = s < 9 ? 0 : 1, k = demo == 0 ? s : s - 9;
    const double u = 0.3 * k;
    d.x.col(s) << 2.0 * std::cos(u + demo) * std::exp(-0.2 * k), 1.5 * std::sin(u) + 0.1 * demo, 0.4 + demo;
    d.xdot.col(s) << -0.5 * d.x(0, s), -0.5 * d.x(1, s);
    d.t[s] = 0.07 * k + 0.01 * (k % 3) * (k > 0);
    d.demo[s] = demo;
  }
  return d;
}

std::vector<int> all_samples(int n) {
  std::vector<int> s(n);
  for (int k = 0; k < n; ++k) s[k] = k;
  return s;
}

TEST(RolloutLoss, AndpInputGradientMatchesFiniteDifferences) {
  // dL/dxc and dL/dnet_in of L = <g, f(xc, net_in)>, the pieces the adjoint of the rollout is made of.
  for (const bool learned : {false, true}) {
    auto model = random_model(learned, 1.5, 11);
    const Demos d = make_demos();
    const Mat g = Mat::Random(2, 16);
    auto ws = model->make_train_workspace(16, Precision::kFloat64);
    Mat pred(2, 16), gxc(2, 16), gin(3, 16);
    const Vec p = model->params();
    Vec grad = Vec::Zero(p.size());
    model->forward_train(p, d.xc(), d.x, *ws, pred);
    model->backward_train_inputs(p, g, *ws, grad.data(), gxc, gin);
    // Perturb x_c in both places it enters (the systems and the network input), as a rollout does.
    const auto loss = [&](const Vec& flat) {
      Mat x = d.x;
      x.topRows(2) = Eigen::Map<const Mat>(flat.data(), 2, 16);
      Mat out(2, 16);
      model->forward_train(p, x.topRows(2), x, *ws, out);
      return (g.array() * out.array()).sum();
    };
    const Mat xc = d.xc();
    const Vec flat = Eigen::Map<const Vec>(xc.data(), xc.size());
    const Mat total = gxc + gin.topRows(2);
    const Vec analytic = Eigen::Map<const Vec>(total.data(), total.size());
    EXPECT_LT(test::relative_error(analytic, test::finite_difference_gradient(loss, flat)), 1e-6)
        << "learned metric " << learned;
  }
}

TEST(RolloutLoss, GradientThroughTheRolloutMatchesFiniteDifferences) {
  const Demos d = make_demos();
  const Mat xc = d.xc();
  for (const bool learned : {false, true})
    for (const int stride : {1, 2}) {
      auto model = random_model(learned, 1.5, 5);
      RegressionObjective base(*model, xc, d.x, d.xdot, Vec::Ones(2));
      RolloutLossConfig cfg;
      cfg.steps = 3;
      cfg.stride = stride;
      cfg.weight = 0.7;
      cfg.chunk = 4;  // several chunks
      RolloutLossObjective objective(base, *model, {xc, d.x, 0, d.t, d.demo}, Vec::Constant(2, 1.7), cfg);
      const std::vector<int> samples = all_samples(16);
      const Vec p = model->params();
      Vec grad;
      objective.evaluate(p, samples, &grad);
      const auto loss = [&](const Vec& q) { return objective.evaluate(q, samples, nullptr); };
      EXPECT_LT(test::relative_error(grad, test::finite_difference_gradient(loss, p)), 1e-6)
          << "learned metric " << learned << " stride " << stride;
      Vec rollout_grad = Vec::Zero(p.size());
      const double rollout = objective.rollout_loss(p, samples, &rollout_grad);
      EXPECT_GT(rollout, 0.0);
      EXPECT_GT(rollout_grad.norm(), 0.0);
    }
}

TEST(RolloutLoss, ValueIsTheMeanSquaredErrorOfAHandRolledEulerRollout) {
  const Demos d = make_demos();
  const Mat xc = d.xc();
  auto model = random_model(true, 0.0, 7);
  RegressionObjective base(*model, xc, d.x, d.xdot, Vec::Ones(2));
  AndpStatePolicy policy(model);
  for (const int stride : {1, 3}) {
    RolloutLossConfig cfg;
    cfg.steps = 4;
    cfg.stride = stride;
    cfg.weight = 1.0;
    RolloutLossObjective objective(base, *model, {xc, d.x, 0, d.t, d.demo}, Vec::Ones(2), cfg);
    // Every sample but a demo's last starts a window of up to 4 steps, cut at the demo's last sample (the
    // last step then shorter than the stride): 8 + 6 windows.
    EXPECT_EQ(objective.num_windows(), 14);
    double expected = 0;
    int steps = 0;
    for (int s = 0; s < 16; ++s) {
      const int last = d.demo[s] == 0 ? 8 : 15;
      Vec x = d.x.col(s);
      Vec v(2);
      for (int k = 0; k < 4 && s + k * stride < last; ++k, ++steps) {
        const int from = s + k * stride, to = std::min(s + (k + 1) * stride, last);
        policy.evaluate(x, v);
        x.head(2) += (d.t[to] - d.t[from]) * v;
        expected += (x.head(2) - xc.col(to)).squaredNorm();
      }
    }
    expected /= steps;
    EXPECT_NEAR(objective.rollout_loss(model->params(), all_samples(16), nullptr), expected, 1e-12)
        << "stride " << stride;
    // Samples that start no window (a demo's last sample, corrective copies) add nothing.
    EXPECT_EQ(objective.rollout_loss(model->params(), {8, 15, 16, 40}, nullptr), 0.0);
  }
}

TEST(RolloutLoss, RefusesBadInput) {
  const Demos d = make_demos();
  const Mat xc = d.xc();
  auto model = random_model(false, 0.0, 1);
  RegressionObjective base(*model, xc, d.x, d.xdot, Vec::Ones(2));
  RolloutLossConfig cfg;
  cfg.weight = 1.0;
  const Vec still_t = Vec::Zero(16);  // no time passes between any two samples
  EXPECT_THROW(RolloutLossObjective(base, *model, {xc, d.x, 0, still_t, d.demo}, Vec::Ones(2), cfg),
               std::invalid_argument);
  cfg.steps = 0;
  EXPECT_THROW(RolloutLossObjective(base, *model, {xc, d.x, 0, d.t, d.demo}, Vec::Ones(2), cfg),
               std::invalid_argument);
  cfg.steps = 2;
  EXPECT_THROW(RolloutLossObjective(base, *model, {xc, d.x, 2, d.t, d.demo}, Vec::Ones(2), cfg),
               std::invalid_argument);  // x_c would not fit in the network input
  const Vec short_t = d.t.head(10);
  EXPECT_THROW(RolloutLossObjective(base, *model, {xc, d.x, 0, short_t, d.demo}, Vec::Ones(2), cfg),
               std::invalid_argument);
  // A model without input gradients (behaviour cloning) is refused.
  MlpConfig mc;
  mc.layers = {3, 4, 2};
  BcModel bc(3, 2, std::make_unique<Mlp>(mc), Vec::Ones(2), Vec::Zero(2));
  RegressionObjective bc_base(bc, xc, d.x, d.xdot, Vec::Ones(2));
  EXPECT_THROW(RolloutLossObjective(bc_base, bc, {xc, d.x, 0, d.t, d.demo}, Vec::Ones(2), cfg),
               std::invalid_argument);
}

TEST(RolloutLoss, TrainAndpNeedsTimesForTheRolloutTermAndLowersIt) {
  const Demos d = make_demos();
  LearnerConfig lc;
  lc.hidden = {8};
  lc.num_systems = 3;
  lc.corrective_copies = 1;
  lc.rollout_weight = 1.0;
  lc.rollout_steps = 3;
  lc.rollout_stride = 1;
  TrainerConfig tc;
  tc.optimizer = "lbfgs";
  tc.lbfgs_max_evals = 60;
  tc.validation_fraction = 0;
  EXPECT_THROW(train_andp(d.x, d.xdot, Vec::Zero(2), lc, tc, nullptr), std::invalid_argument);
  const SampleTimes times{d.t, d.demo};
  const auto with = train_andp(d.x, d.xdot, Vec::Zero(2), lc, tc, nullptr, times);
  lc.rollout_weight = 0;
  const auto without = train_andp(d.x, d.xdot, Vec::Zero(2), lc, tc, nullptr, times);
  // The same initialisation; the fit that sees the rollout term ends with a lower rollout error.
  const Mat xc = d.xc();
  RegressionObjective base(*with.model, xc, d.x, d.xdot, Vec::Ones(2));
  RolloutLossConfig cfg;
  cfg.steps = 3;
  cfg.weight = 1.0;
  RolloutLossObjective probe(base, *with.model, {xc, d.x, 0, d.t, d.demo}, Vec::Ones(2), cfg);
  const std::vector<int> samples = all_samples(16);
  EXPECT_LT(probe.rollout_loss(with.model->params(), samples, nullptr),
            probe.rollout_loss(without.model->params(), samples, nullptr));
}

}  // namespace
}  // namespace andp
