#include "andp/methods/andp/andp_model.hpp"

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "andp/allocation_counter.hpp"
#include "andp/core/mlp.hpp"
#include "andp/test_helpers.hpp"

namespace andp {
namespace {

std::shared_ptr<AndpModel> make_model(int state_dim, int dc, int n, Activation act, uint64_t seed,
                                      double param_scale = 1.0, bool learned_metric = false) {
  MlpConfig mc;
  mc.layers = {state_dim, 16, 12, n};
  mc.activation = act;
  auto mlp = std::make_unique<Mlp>(mc);
  AndpConfig cfg;
  cfg.state_dim = state_dim;
  cfg.controlled_dim = dc;
  cfg.num_systems = n;
  cfg.eps = 0.05;
  cfg.learned_metric = learned_metric;
  auto model = std::make_shared<AndpModel>(cfg, std::move(mlp), Vec::LinSpaced(dc, 0.3, -0.2));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, param_scale);
  Vec p(model->num_params());
  for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
  model->set_params(p);
  return model;
}

TEST(StableMatrices, SymmetricPartIsPositiveDefiniteForAnyParameters) {
  std::mt19937_64 rng(7);
  for (int dim : {1, 2, 3, 6, 7}) {
    StableMatrices sm(dim, 5, 1e-3);
    Mat a(dim, dim * 5);
    for (int trial = 0; trial < 200; ++trial) {
      // Wild parameter magnitudes, as an optimiser might produce.
      std::normal_distribution<double> g(0.0, trial % 2 ? 1.0 : 30.0);
      Vec p(sm.num_params());
      for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
      sm.build(p.data(), a);
      for (int i = 0; i < 5; ++i) {
        const Mat ai = a.middleCols(i * dim, dim);
        const Mat sym = ai + ai.transpose();
        const double lmin = Eigen::SelfAdjointEigenSolver<Mat>(sym).eigenvalues().minCoeff();
        // 2 eps up to the rounding of a large L L^T.
        ASSERT_GE(lmin, 2e-3 - 1e-12 * sym.norm()) << "dim " << dim << " trial " << trial;
      }
    }
  }
}

TEST(StableMatrices, InitialisationGivesRateTimesIdentity) {
  StableMatrices sm(3, 2, 0.01);
  std::mt19937_64 rng(1);
  Vec p(sm.num_params());
  sm.init_params(p.data(), 2.0, 0.0, rng);
  Mat a(3, 6);
  sm.build(p.data(), a);
  EXPECT_NEAR((a.leftCols(3) - 2.0 * Mat::Identity(3, 3)).norm(), 0.0, 1e-12);
}

TEST(StableMatrices, GradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(3);
  StableMatrices sm(3, 4, 0.01);
  Vec p(sm.num_params());
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
  Mat weights(3, 12);
  for (int k = 0; k < weights.size(); ++k) weights.data()[k] = g(rng);
  auto f = [&](const Vec& q) {
    Mat a(3, 12);
    sm.build(q.data(), a);
    return (a.array() * weights.array()).sum();
  };
  Vec analytic = Vec::Zero(p.size());
  sm.backward(p.data(), weights, analytic.data());
  EXPECT_LT(test::relative_error(analytic, test::finite_difference_gradient(f, p)), 1e-7);
}

class MlpGradient : public ::testing::TestWithParam<Activation> {};

TEST_P(MlpGradient, ParameterAndInputGradientsMatchFiniteDifferences) {
  for (const double input_radius : {0.0, 0.8}) {  // without and with the radial input squash
    MlpConfig mc;
    mc.layers = {3, 7, 5, 4};
    mc.activation = GetParam();
    mc.input_radius = input_radius;
    Mlp mlp(mc);
    mlp.set_input_normalization(Vec::Constant(3, 0.1), Vec::Constant(3, 2.0));
    std::mt19937_64 rng(11);
    Vec p(mlp.num_params());
    mlp.init_params(p.data(), rng);
    for (int k = 0; k < p.size(); ++k)
      p[k] += 0.1 * std::normal_distribution<double>(0, 1)(rng);  // non-zero biases
    Mat in = Mat::Random(3, 6);
    Mat weights = Mat::Random(4, 6);
    auto ws = mlp.make_workspace(6);
    auto loss = [&](const Vec& q, const Mat& x) {
      Mat out(4, 6);
      mlp.forward(q.data(), x, *ws, out);
      return (out.array() * weights.array()).sum();
    };
    Mat out(4, 6);
    mlp.forward(p.data(), in, *ws, out);
    Vec grad = Vec::Zero(p.size());
    Mat grad_in(3, 6);
    MatRef grad_in_ref(grad_in);
    mlp.backward(p.data(), weights, *ws, grad.data(), &grad_in_ref);
    EXPECT_LT(test::relative_error(
                  grad, test::finite_difference_gradient([&](const Vec& q) { return loss(q, in); }, p)),
              1e-6);
    Vec in_flat = Eigen::Map<const Vec>(in.data(), in.size());
    auto f_in = [&](const Vec& v) { return loss(p, Eigen::Map<const Mat>(v.data(), 3, 6)); };
    Vec grad_in_flat = Eigen::Map<const Vec>(grad_in.data(), grad_in.size());
    EXPECT_LT(test::relative_error(grad_in_flat, test::finite_difference_gradient(f_in, in_flat)), 1e-6)
        << "input_radius " << input_radius;
  }
}

TEST(Mlp, InputSquashMapsFarInputsNextToTheSphereAndRoundTrips) {
  MlpConfig mc;
  mc.layers = {2, 6, 3};
  mc.input_radius = 2.0;
  Mlp mlp(mc);
  std::mt19937_64 rng(4);
  Vec p(mlp.num_params());
  mlp.init_params(p.data(), rng);
  auto ws = mlp.make_workspace(2);
  Mat far(2, 2), out(3, 2);
  far << 1e3, 1e6, 1e3, 1e6;  // the same direction, far and very far: both squash onto |z| ~ rho
  mlp.forward(p.data(), far, *ws, out);
  EXPECT_LT((out.col(0) - out.col(1)).norm(), 1e-9 * (1 + out.norm()));
  const Mlp back = Mlp::from_json(mlp.to_json());
  EXPECT_EQ(back.config().input_radius, 2.0);
  mc.input_radius = -1;
  EXPECT_THROW(Mlp{mc}, std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Activations, MlpGradient,
                         ::testing::Values(Activation::kRelu, Activation::kTanh, Activation::kElu,
                                           Activation::kSoftplus));

TEST(AndpModel, FullGradientMatchesFiniteDifferences) {
  for (const bool learned_metric : {false, true})
    for (int state_dim : {2, 3}) {
      const int dc = state_dim == 3 && learned_metric ? 3 : 2;
      auto model = make_model(state_dim, dc, 5, Activation::kTanh, 5, 0.5, learned_metric);
      const int n = 7;
      Mat x = Mat::Random(state_dim, n);
      Mat target = Mat::Random(dc, n);
      AndpWorkspace ws(*model, n);
      auto loss = [&](const Vec& q) {
        model->forward_train(q, x.topRows(dc), x, ws);
        return 0.5 * (ws.velocity.leftCols(n) - target).squaredNorm();
      };
      const Vec p = model->params();
      loss(p);
      Vec grad = Vec::Zero(p.size());
      Mat g = ws.velocity.leftCols(n) - target;
      model->backward_train(p, g, ws, grad.data());
      EXPECT_LT(test::relative_error(grad, test::finite_difference_gradient(loss, p)), 1e-6)
          << state_dim << " learned metric " << learned_metric;
    }
}

TEST(AndpModel, LearnedMetricLyapunovDerivativeIsNegativeEverywhere) {
  // With the learned metric V = |R (x_c - x*)|^2 decreases: dV/dt = 2 (R e)^T R xdot_c <= -2 eps V,
  // for random parameters (R far from the identity included) and random states.
  for (uint64_t seed = 0; seed < 10; ++seed) {
    auto model = make_model(3, 3, 6, Activation::kRelu, seed, 3.0, true);
    const Mat r = model->metric();
    ASSERT_GT(r.diagonal().minCoeff(), 0.0);
    ASSERT_TRUE(r.isLowerTriangular());
    AndpStatePolicy policy(model);
    std::mt19937_64 rng(seed + 7);
    std::normal_distribution<double> g(0.0, 10.0);
    Vec xdot(3);
    for (int trial = 0; trial < 200; ++trial) {
      Vec x(3);
      for (int k = 0; k < 3; ++k) x[k] = g(rng);
      policy.evaluate(x, xdot);
      const Vec y = r * (x - model->attractor());
      ASSERT_LT(y.dot(r * xdot), -model->config().eps * y.squaredNorm() * (1 - 1e-9));
    }
    // The effective systems R^-1 A_i R reproduce the policy when one system dominates.
    for (int i = 0; i < model->config().num_systems; ++i) {
      const Mat a = model->effective_system_matrix(i);
      ASSERT_LT((model->metric() * a - model->system_matrix(i) * model->metric()).norm(),
                1e-9 * (1 + a.norm()));
    }
  }
}

TEST(AndpModel, LearnedMetricStartsAtIdentity) {
  auto model = make_model(2, 2, 4, Activation::kRelu, 3, 1.0, true);
  std::mt19937_64 rng(1);
  model->initialize(2.0, 0.1, rng);
  EXPECT_LT((model->metric() - Mat::Identity(2, 2)).norm(), 1e-12);
}

TEST(AndpModel, WeightsArePositiveAndSumToOneEvenForExtremeLogits) {
  auto model = make_model(3, 2, 6, Activation::kRelu, 9, 20.0);  // huge weights -> huge logits
  AndpStatePolicy policy(model);
  Vec xdot(2);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 100.0);
  for (int trial = 0; trial < 500; ++trial) {
    Vec x(3);
    for (int k = 0; k < 3; ++k) x[k] = g(rng);
    policy.evaluate(x, xdot);
    const Vec w = policy.last_weights();
    ASSERT_TRUE(w.allFinite());
    ASSERT_TRUE((w.array() >= 0.0).all());
    ASSERT_NEAR(w.sum(), 1.0, 1e-12);
    ASSERT_TRUE(xdot.allFinite());
  }
}

TEST(AndpModel, LyapunovDerivativeIsNegativeEverywhere) {
  // dV/dt = 2 (x_c - x*)^T xdot_c < 0 for x_c != x*, for random parameters and states, with x_nc present.
  for (uint64_t seed = 0; seed < 10; ++seed) {
    auto model = make_model(4, 2, 8, Activation::kElu, seed, 3.0);
    AndpStatePolicy policy(model);
    std::mt19937_64 rng(seed + 100);
    std::normal_distribution<double> g(0.0, 10.0);
    Vec xdot(2);
    for (int trial = 0; trial < 200; ++trial) {
      Vec x(4);
      for (int k = 0; k < 4; ++k) x[k] = g(rng);
      policy.evaluate(x, xdot);
      const Vec e = x.head(2) - model->attractor();
      ASSERT_LT(e.dot(xdot), -model->config().eps * e.squaredNorm() * (1 - 1e-9));
    }
  }
}

TEST(AndpModel, SingleSampleEvaluationDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  for (const bool learned_metric : {false, true}) {
    auto model = make_model(2, 2, 8, Activation::kRelu, 1, 1.0, learned_metric);
    AndpStatePolicy policy(model);
    Vec x = Vec::Constant(2, 0.7), xdot(2);
    policy.evaluate(x, xdot);  // warm-up
    const auto allocs = test::count_allocations([&] {
      for (int k = 0; k < 100; ++k) {
        x[0] += 0.01;
        policy.evaluate(x, xdot);
      }
    });
    EXPECT_EQ(allocs, 0u) << "learned metric " << learned_metric;
  }
  // And the counter itself works: an Eigen allocation is seen.
  EXPECT_GT(test::count_allocations([] {
              Vec v(100);
              v.setZero();
            }),
            0u);
}

TEST(AndpModel, BatchedForwardEqualsSingleSample) {
  auto model = make_model(3, 2, 4, Activation::kTanh, 4);
  AndpWorkspace ws(*model, 10);
  Mat x = Mat::Random(3, 10) * 5;
  model->forward(x.topRows(2), x, ws);
  AndpStatePolicy policy(model);
  Vec xdot(2);
  for (int s = 0; s < 10; ++s) {
    policy.evaluate(x.col(s), xdot);
    EXPECT_LT((xdot - ws.velocity.col(s)).norm(), 1e-12);
  }
}

TEST(AndpModel, RejectsMismatchedConfiguration) {
  MlpConfig mc;
  mc.layers = {2, 8, 3};
  AndpConfig cfg;
  cfg.num_systems = 4;
  EXPECT_THROW(AndpModel(cfg, std::make_unique<Mlp>(mc), Vec::Zero(2)), std::invalid_argument);
  mc.layers = {2, 8, 4};
  EXPECT_THROW(AndpModel(cfg, std::make_unique<Mlp>(mc), Vec::Zero(3)), std::invalid_argument);
  auto model = make_model(2, 2, 8, Activation::kRelu, 1);
  Vec bad = model->params();
  bad[0] = std::nan("");
  EXPECT_THROW(model->set_params(bad), std::invalid_argument);
}

}  // namespace
}  // namespace andp
