#include "andp/learn/objective.hpp"

#include <gtest/gtest.h>

#include "andp/methods/andp/andp_model.hpp"
#include "andp/core/mlp.hpp"
#include "andp/test_helpers.hpp"

namespace andp {
namespace {

struct Fixture {
  std::shared_ptr<AndpModel> model;
  Mat x, target;
};

Fixture make_fixture(bool learned_metric) {
  MlpConfig mc;
  mc.layers = {2, 8, 4};
  mc.activation = Activation::kTanh;
  AndpConfig cfg;
  cfg.num_systems = 4;
  cfg.eps = 0.05;
  cfg.learned_metric = learned_metric;
  Fixture f;
  f.model = std::make_shared<AndpModel>(cfg, std::make_unique<Mlp>(mc), Vec::Zero(2));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.7);
  Vec p(f.model->num_params());
  for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
  f.model->set_params(p);
  f.x = Mat::Random(2, 23) * 3;
  f.target = Mat::Random(2, 23);
  f.target.col(5).setZero();  // a motionless sample: no direction, no NaN
  return f;
}

TEST(RegressionObjective, GradientWithDirectionTermMatchesFiniteDifferences) {
  for (const bool learned_metric : {false, true})
    for (const double c : {0.0, 0.5}) {
      Fixture f = make_fixture(learned_metric);
      AndpObjective objective(*f.model, f.x, f.x, f.target, Vec::Constant(2, 1.3));
      objective.set_direction_weight(c);
      std::vector<int> samples(23);
      for (int k = 0; k < 23; ++k) samples[k] = k;
      const Vec p = f.model->params();
      Vec grad;
      objective.evaluate(p, samples, &grad);
      const auto loss = [&](const Vec& q) { return objective.evaluate(q, samples, nullptr); };
      EXPECT_LT(test::relative_error(grad, test::finite_difference_gradient(loss, p)), 1e-6)
          << "direction weight " << c << " learned metric " << learned_metric;
    }
}

TEST(RegressionObjective, DirectionTermIsZeroForAPerfectFitAndTwoForReversedVelocities) {
  Fixture f = make_fixture(false);
  AndpWorkspace ws(*f.model, 23);
  f.model->forward(f.x, f.x, ws);
  const Mat exact = ws.velocity.leftCols(23);
  std::vector<int> samples(23);
  for (int k = 0; k < 23; ++k) samples[k] = k;
  AndpObjective perfect(*f.model, f.x, f.x, exact, Vec::Ones(2));
  perfect.set_direction_weight(1.0);
  EXPECT_NEAR(perfect.evaluate(f.model->params(), samples, nullptr), 0.0, 1e-12);
  // Reversed targets: squared error 4 |f|^2 and 1 - cos = 2 on every sample.
  const Mat reversed = -exact;
  AndpObjective mse_only(*f.model, f.x, f.x, reversed, Vec::Ones(2));
  AndpObjective with_direction(*f.model, f.x, f.x, reversed, Vec::Ones(2));
  with_direction.set_direction_weight(1.0);
  EXPECT_NEAR(with_direction.evaluate(f.model->params(), samples, nullptr) -
                  mse_only.evaluate(f.model->params(), samples, nullptr),
              2.0, 1e-9);
  EXPECT_THROW(with_direction.set_direction_weight(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace andp
