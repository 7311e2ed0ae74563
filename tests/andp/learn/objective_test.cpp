#include "andp/learn/objective.hpp"

#include <sched.h>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/learn/worker_pool.hpp"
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

// Serial, and split into 3 parts of chunks of 8 (RegressionObjective's batch_parts).
TEST(RegressionObjective, GradientWithDirectionTermMatchesFiniteDifferences) {
  for (const bool learned_metric : {false, true})
    for (const double c : {0.0, 0.5})
      for (const auto& [chunk, parts] : std::vector<std::pair<int, int>>{{kObjectiveChunk, 1}, {8, 3}}) {
        Fixture f = make_fixture(learned_metric);
        RegressionObjective objective(*f.model, f.x, f.x, f.target, Vec::Constant(2, 1.3), chunk, parts);
        objective.set_terms({c, 0.8 * c});  // the relative term with the direction term
        std::vector<int> samples(23);
        for (int k = 0; k < 23; ++k) samples[k] = k;
        const Vec p = f.model->params();
        Vec grad;
        objective.evaluate(p, samples, &grad);
        const auto loss = [&](const Vec& q) { return objective.evaluate(q, samples, nullptr); };
        EXPECT_LT(test::relative_error(grad, test::finite_difference_gradient(loss, p)), 1e-6)
            << "direction weight " << c << " learned metric " << learned_metric << " parts " << parts;
      }
}

TEST(RegressionObjective, RelativeTermIsTheSquaredErrorOverTheTargetSpeed) {
  Fixture f = make_fixture(false);
  AndpWorkspace ws(*f.model, 23);
  f.model->forward(f.x, f.x, ws);
  const Mat pred = ws.velocity.leftCols(23);
  std::vector<int> samples(23);
  for (int k = 0; k < 23; ++k) samples[k] = k;
  RegressionObjective plain(*f.model, f.x, f.x, f.target, Vec::Ones(2));
  RegressionObjective relative(*f.model, f.x, f.x, f.target, Vec::Ones(2));
  relative.set_terms({0.0, 2.0});
  const double floor_sq = std::pow(kRelativeSpeedFloor, 2) * f.target.colwise().squaredNorm().mean();
  double expected = 0;
  for (int k = 0; k < 23; ++k)
    expected += 2.0 * (pred.col(k) - f.target.col(k)).squaredNorm() /
                (f.target.col(k).squaredNorm() + floor_sq) / 23.0;
  const Vec p = f.model->params();
  EXPECT_NEAR(relative.evaluate(p, samples, nullptr) - plain.evaluate(p, samples, nullptr), expected,
              1e-12 * expected);
  EXPECT_THROW(relative.set_terms({0.0, -1.0}), std::invalid_argument);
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

namespace andp {
namespace {

// Loss and gradient of f's objective over all its samples, split into `parts`, for chunk size `chunk`.
std::pair<double, Vec> split_evaluation(const Fixture& f, int chunk, int parts, double direction_weight) {
  RegressionObjective objective(*f.model, f.x, f.x, f.target, Vec::Constant(2, 1.3), chunk, parts);
  objective.set_direction_weight(direction_weight);
  EXPECT_EQ(objective.parts(), parts);
  std::vector<int> samples(f.x.cols());
  for (int k = 0; k < f.x.cols(); ++k) samples[k] = (k * 7) % static_cast<int>(f.x.cols());  // a permutation
  Vec grad;
  const double loss = objective.evaluate(f.model->params(), samples, &grad);
  EXPECT_EQ(objective.evaluate(f.model->params(), samples, nullptr), loss);  // the gradient is optional
  return {loss, grad};
}

// Splitting a batch into parts changes only the order of the sums: the same loss and gradient to rounding,
// for chunks that divide into parts unevenly, parts larger than a chunk's tail and parts left empty.
TEST(RegressionObjectiveParts, SplitBatchesGiveTheSerialLossAndGradient) {
  const Fixture f = make_fixture(true);
  for (const double c : {0.0, 0.5}) {
    const auto [loss, grad] = split_evaluation(f, kObjectiveChunk, 1, c);
    for (const auto& [chunk, parts] : std::vector<std::pair<int, int>>{{512, 2}, {512, 3}, {10, 4}, {5, 5}}) {
      const auto [split_loss, split_grad] = split_evaluation(f, chunk, parts, c);
      EXPECT_NEAR(split_loss, loss, 1e-13 * std::abs(loss)) << chunk << " " << parts;
      EXPECT_LT(test::relative_error(split_grad, grad), 1e-13) << chunk << " " << parts;
    }
  }
}

// The bits depend on the number of parts, not on how many cores run them: an objective confined to one core
// (no worker thread: every part runs in the caller, in order) gives the bits of one with a core per part.
TEST(RegressionObjectiveParts, BitsDoNotDependOnTheNumberOfCores) {
  const Fixture f = make_fixture(true);
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof(saved), &saved), 0);
  const auto many = split_evaluation(f, 10, 3, 0.5);
  cpu_set_t one;
  CPU_ZERO(&one);
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &saved)) {
      CPU_SET(cpu, &one);
      break;
    }
  ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
  EXPECT_EQ(WorkerPool::threads_for(3), 1);
  const auto single = split_evaluation(f, 10, 3, 0.5);
  ASSERT_EQ(sched_setaffinity(0, sizeof(saved), &saved), 0);
  if (CPU_COUNT(&saved) < 2) GTEST_LOG_(INFO) << "one core here: both evaluations ran serially";
  EXPECT_EQ(many.first, single.first);
  ASSERT_EQ(many.second.size(), single.second.size());
  for (Eigen::Index k = 0; k < many.second.size(); ++k) ASSERT_EQ(many.second[k], single.second[k]) << k;
}

TEST(RegressionObjectiveParts, PartsOutOfRangeAreRefused) {
  const Fixture f = make_fixture(false);
  EXPECT_THROW(RegressionObjective(*f.model, f.x, f.x, f.target, Vec::Ones(2), 8, 0), std::invalid_argument);
  EXPECT_THROW(RegressionObjective(*f.model, f.x, f.x, f.target, Vec::Ones(2), 8, 9), std::invalid_argument);
}

TEST(WorkerPool, RunsEveryPartOnceAndRethrowsAPartsException) {
  for (const int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), std::max(1, threads));
    for (int round = 0; round < 50; ++round) {
      const int parts = 1 + round % 7;
      std::vector<std::atomic<int>> calls(parts);
      auto count = [&](int p) { calls[p].fetch_add(1); };
      pool.run(parts, count);
      for (int p = 0; p < parts; ++p) ASSERT_EQ(calls[p].load(), 1) << threads << " " << round << " " << p;
    }
    std::atomic<int> ran{0};
    auto fail_on_two = [&](int p) {
      ran.fetch_add(1);
      if (p == 2) throw std::runtime_error("part 2 failed");
    };
    EXPECT_THROW(
        {
          try {
            pool.run(5, fail_on_two);
          } catch (const std::runtime_error& e) {
            EXPECT_STREQ(e.what(), "part 2 failed");
            throw;
          }
        },
        std::runtime_error);
    EXPECT_EQ(ran.load(), 5);  // the other parts still ran: no part is left half-done
    auto nothing = [](int) {};
    pool.run(3, nothing);  // usable after a failure
  }
}

}  // namespace
}  // namespace andp
