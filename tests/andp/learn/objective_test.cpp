#include "andp/learn/objective.hpp"

#include <gtest/gtest.h>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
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
      RegressionObjective objective(*f.model, f.x, f.x, f.target, Vec::Constant(2, 1.3));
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
  RegressionObjective perfect(*f.model, f.x, f.x, exact, Vec::Ones(2));
  perfect.set_direction_weight(1.0);
  EXPECT_NEAR(perfect.evaluate(f.model->params(), samples, nullptr), 0.0, 1e-12);
  // Reversed targets: squared error 4 |f|^2 and 1 - cos = 2 on every sample.
  const Mat reversed = -exact;
  RegressionObjective mse_only(*f.model, f.x, f.x, reversed, Vec::Ones(2));
  RegressionObjective with_direction(*f.model, f.x, f.x, reversed, Vec::Ones(2));
  with_direction.set_direction_weight(1.0);
  EXPECT_NEAR(with_direction.evaluate(f.model->params(), samples, nullptr) -
                  mse_only.evaluate(f.model->params(), samples, nullptr),
              2.0, 1e-9);
  EXPECT_THROW(with_direction.set_direction_weight(-1.0), std::invalid_argument);
}

// The same objective over the behaviour-cloning model, with a state MLP and with an image CNN, in chunks
// smaller than the sample set so that the gathering across chunks is exercised too.
TEST(RegressionObjective, BcGradientsMatchFiniteDifferencesForStateAndImageNetworks) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 0.5);
  MlpConfig mc;
  mc.layers = {3, 6, 2};
  mc.activation = Activation::kTanh;
  CnnConfig cc = small_cnn_config(2, 2);
  const int m = 9;
  for (const bool image : {false, true}) {
    std::shared_ptr<BcModel> model =
        image
            ? std::make_shared<BcModel>(2, 2, std::make_unique<Cnn>(cc), Vec::Constant(2, 1.7), Vec::Zero(2))
            : std::make_shared<BcModel>(3, 2, std::make_unique<Mlp>(mc), Vec::Constant(2, 1.7), Vec::Zero(2));
    Vec p(model->num_params());
    for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
    model->set_params(p);
    const Mat xc = Mat::Random(2, m);
    const Mat net_in =
        image ? Mat(Mat::Random(cc.height * cc.width + 2, m).cwiseAbs()) : Mat(Mat::Random(3, m));
    const Mat target = Mat::Random(2, m);
    RegressionObjective objective(*model, xc, net_in, target, Vec::Constant(2, 0.8), 4);
    objective.set_direction_weight(0.5);
    std::vector<int> samples(m);
    for (int k = 0; k < m; ++k) samples[k] = k;
    Vec grad;
    objective.evaluate(p, samples, &grad);
    const auto loss = [&](const Vec& q) { return objective.evaluate(q, samples, nullptr); };
    EXPECT_LT(test::relative_error(grad, test::finite_difference_gradient(loss, p)), 1e-6)
        << "image " << image;
    EXPECT_EQ(objective.decay_mask().size(), model->num_params());
  }
}

}  // namespace
}  // namespace andp
