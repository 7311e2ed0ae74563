// Training end to end on synthetic 2-D shapes made here: the recipe must reach a stated accuracy, be
// repeatable for a seed, and the optimisers must do what they claim.
#include "andp/learn/learner.hpp"

#include <gtest/gtest.h>

#include "andp/data/synthetic_shapes.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/eval/metrics.hpp"

namespace andp {
namespace {

struct Data {
  DemoSet set;
  TrainingData td;
  Vec attractor;
};

Data make_data(const std::string& shape, int samples = 400) {
  ShapeConfig sc;
  sc.name = shape;
  sc.samples = samples;
  Data d;
  d.set = make_synthetic_shape(sc);
  d.attractor = mean_final_point(d.set, 2);
  estimate_velocities(d.set, 2, VelocityConfig{});
  d.td = stack(d.set, 2);
  return d;
}

TrainerConfig fast_trainer() {
  TrainerConfig tc;
  tc.epochs = 60;
  tc.lbfgs_max_evals = 150;
  tc.checkpoint_every = 0;
  return tc;
}

// The paper's model and loss: Euclidean V, velocity MSE only, no corrective copies (the defaults before the
// recipe was chosen on LASA), with the weight decay of that time.
LearnerConfig paper_learner() {
  LearnerConfig lc;
  lc.hidden = {32, 32};
  lc.eps_fraction = 0.1;
  lc.learned_metric = false;
  lc.direction_weight = 0.0;
  lc.input_radius = 0.0;
  lc.corrective_copies = 0;
  return lc;
}

TEST(Learner, AndpLearnsAnAngleShapeAndConvergesFromEveryDemoStart) {
  const Data d = make_data("angle");
  TrainerConfig tc = fast_trainer();
  tc.weight_decay = 1e-4;
  const auto learned =
      train_andp(d.td.x, d.td.xdot, d.attractor, paper_learner(), tc, nullptr, sample_times(d.set));
  // Dimensionless loss: 1 = errors as large as the velocities. Measured 3-6e-3 with this budget.
  EXPECT_LT(learned.result.validation_loss, 0.03);
  AndpStatePolicy policy(learned.model);
  const EvaluationReport r = evaluate_on_demos(policy, d.set, d.attractor, EvaluationConfig{});
  EXPECT_LT(r.seds_error, 0.4);  // measured ~0.2
  EXPECT_EQ(r.converged, static_cast<int>(d.set.demos.size()));
  // Rollouts stay close to the demos (tablet units, extent ~70).
  EXPECT_LT(r.dtw_per_point, 3.0);
}

TEST(Learner, DefaultRecipeFollowsTheAngleShapeMoreClosely) {
  // The suite's recipe trades velocity error at the demo states (measured SEDS error 0.53 here vs ~0.2 for
  // the paper's loss) for rollouts that stay on the demos (corrective copies, learned metric).
  const Data d = make_data("angle");
  const auto learned = train_andp(d.td.x, d.td.xdot, d.attractor, LearnerConfig{}, fast_trainer(), nullptr,
                                  sample_times(d.set));
  EXPECT_TRUE(learned.model->config().learned_metric);
  AndpStatePolicy policy(learned.model);
  const EvaluationReport r = evaluate_on_demos(policy, d.set, d.attractor, EvaluationConfig{});
  EXPECT_EQ(r.converged, static_cast<int>(d.set.demos.size()));
  EXPECT_LT(r.seds_error, 0.7);
  EXPECT_LT(r.dtw_per_point, 1.5) << "measured " << r.dtw_per_point;
}

TEST(Learner, TrainingIsRepeatableForASeedAndDiffersAcrossSeeds) {
  const Data d = make_data("line", 200);
  TrainerConfig tc = fast_trainer();
  tc.epochs = 10;
  tc.lbfgs_max_evals = 20;
  LearnerConfig lc;
  const auto a = train_andp(d.td.x, d.td.xdot, d.attractor, lc, tc, nullptr, sample_times(d.set));
  const auto b = train_andp(d.td.x, d.td.xdot, d.attractor, lc, tc, nullptr, sample_times(d.set));
  EXPECT_EQ(a.model->params(), b.model->params());
  lc.seed = 2;
  tc.seed = 2;
  const auto c = train_andp(d.td.x, d.td.xdot, d.attractor, lc, tc, nullptr, sample_times(d.set));
  EXPECT_NE(a.model->params(), c.model->params());
}

// TrainerConfig::precision reaches the networks: float32 trains other bits (so it is not float64 under
// another name), repeatably, to a loss as low as float64's on the same recipe.
TEST(Learner, Float32TrainsRepeatablyToTheFloat64Loss) {
  const Data d = make_data("line", 200);
  TrainerConfig tc = fast_trainer();
  tc.optimizer = "adam";
  tc.epochs = 60;
  LearnerConfig lc;
  const auto f64 = train_andp(d.td.x, d.td.xdot, d.attractor, lc, tc, nullptr, sample_times(d.set));
  tc.precision = Precision::kFloat32;
  const auto f32 = train_andp(d.td.x, d.td.xdot, d.attractor, lc, tc, nullptr, sample_times(d.set));
  const auto again = train_andp(d.td.x, d.td.xdot, d.attractor, lc, tc, nullptr, sample_times(d.set));
  EXPECT_EQ(f32.model->params(), again.model->params());
  EXPECT_NE(f32.model->params(), f64.model->params());
  EXPECT_LT(f32.result.train_loss, 1.05 * f64.result.train_loss + 1e-6)
      << "float64 " << f64.result.train_loss << ", float32 " << f32.result.train_loss;
  EXPECT_EQ(nlohmann::json(tc).at("precision"), "float32");
}

TEST(Learner, LbfgsPolishesBelowAdamAlone) {
  const Data d = make_data("sine", 300);
  TrainerConfig adam = fast_trainer();
  adam.optimizer = "adam";
  TrainerConfig both = fast_trainer();
  const auto a =
      train_andp(d.td.x, d.td.xdot, d.attractor, LearnerConfig{}, adam, nullptr, sample_times(d.set));
  const auto b =
      train_andp(d.td.x, d.td.xdot, d.attractor, LearnerConfig{}, both, nullptr, sample_times(d.set));
  EXPECT_LT(b.result.train_loss, a.result.train_loss);
}

TEST(Learner, EarlyStoppingStopsBeforeTheEpochBudget) {
  const Data d = make_data("line", 200);
  TrainerConfig tc;
  tc.optimizer = "adam";
  tc.epochs = 5000;
  tc.patience = 5;
  tc.learning_rate = 0.05;  // noisy: validation stops improving quickly
  tc.checkpoint_every = 0;
  const auto r =
      train_andp(d.td.x, d.td.xdot, d.attractor, LearnerConfig{}, tc, nullptr, sample_times(d.set));
  EXPECT_LT(r.result.epochs, 5000);
  EXPECT_NE(r.result.stop_reason.find("early stop"), std::string::npos);
  // The returned parameters are the best by validation loss.
  double best = *std::min_element(r.result.validation_curve.begin(), r.result.validation_curve.end());
  EXPECT_DOUBLE_EQ(r.result.validation_loss, best);
}

TEST(Learner, BehaviourCloningFitsTheDataButHasNoAttractor) {
  const Data d = make_data("angle");
  const auto learned = train_bc(d.td.x, d.td.xdot, d.attractor, LearnerConfig{}, fast_trainer(), nullptr);
  EXPECT_LT(learned.result.validation_loss, 0.05);
  BcPolicy policy(learned.model);
  // At the attractor an ANDP outputs exactly zero; the regressor in general does not.
  Vec x = d.attractor, v(2);
  policy.evaluate(x, v);
  EXPECT_GT(v.norm(), 0.0);
}

TEST(Learner, RejectsBadData) {
  Mat x = Mat::Random(2, 10), v = Mat::Random(2, 10);
  v(1, 3) = std::nan("");
  EXPECT_THROW(train_andp(x, v, Vec::Zero(2), LearnerConfig{}, fast_trainer(), nullptr),
               std::invalid_argument);
  EXPECT_THROW(train_andp(x, Mat::Random(2, 9), Vec::Zero(2), LearnerConfig{}, fast_trainer(), nullptr),
               std::invalid_argument);
  EXPECT_THROW(train_andp(x, Mat::Random(3, 10), Vec::Zero(3), LearnerConfig{}, fast_trainer(), nullptr),
               std::invalid_argument);
  TrainerConfig bad = fast_trainer();
  bad.optimizer = "sgd";
  LearnerConfig no_rollout;  // arrays without times: only the trainer config is wrong here
  no_rollout.rollout_weight = 0;
  EXPECT_THROW(train_andp(x, Mat::Random(2, 10), Vec::Zero(2), no_rollout, bad, nullptr),
               std::invalid_argument);
  // The default recipe's rollout loss needs every sample's time and demo.
  try {
    train_andp(x, Mat::Random(2, 10), Vec::Zero(2), LearnerConfig{}, fast_trainer(), nullptr);
    ADD_FAILURE() << "arrays without times trained with the rollout loss";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rollout_weight"), std::string::npos) << e.what();
  }
}

TEST(Objective, DimensionWeightsMakeTheLossDimensionless) {
  Mat v(2, 3);
  v << 1, 2, 3, 10, 20, 30;
  const Vec w = velocity_dimension_weights(v, "inverse_variance");
  EXPECT_NEAR(w[0] * v.row(0).squaredNorm() / 3, 1.0, 1e-12);
  EXPECT_NEAR(w[1] * v.row(1).squaredNorm() / 3, 1.0, 1e-12);
  const Vec u = velocity_dimension_weights(v, "uniform");
  EXPECT_DOUBLE_EQ(u[0], u[1]);
  EXPECT_THROW(velocity_dimension_weights(v, "bogus"), std::invalid_argument);
}

}  // namespace
}  // namespace andp

namespace andp {
namespace {

TEST(Learner, CorrectiveSamplesPullBackOntoTheDemoAtTheDataRate) {
  Mat x(3, 4), xdot(2, 4);
  x << 1, 2, 3, 4, 2, 1, 0, 1, 7, 7, 7, 7;  // third row: x_nc, never displaced
  xdot << -1, -1, -1, -1, -2, -1, 0, -1;
  const Vec attractor = Vec::Zero(2);
  const CorrectiveSamples none = add_corrective_samples(x, xdot, attractor, 0, 0.1, 1.0, 1);
  EXPECT_EQ(none.x, x);
  EXPECT_EQ(none.xdot, xdot);
  const CorrectiveSamples c = add_corrective_samples(x, xdot, attractor, 2, 0.1, 1.5, 1);
  ASSERT_EQ(c.x.cols(), 12);
  EXPECT_EQ(c.x.leftCols(4), x);
  const double rate = estimate_convergence_rate(x.topRows(2), xdot, attractor);
  for (int k = 4; k < 12; ++k) {
    const Vec shift = c.x.col(k).head(2) - x.col(k % 4).head(2);
    EXPECT_GT(shift.norm(), 0.0);
    EXPECT_LT(shift.norm(), 1.0);  // 0.1 std (~0.5-1) per dimension
    EXPECT_EQ(c.x(2, k), 7);
    EXPECT_LT((c.xdot.col(k) - (xdot.col(k % 4) - 1.5 * rate * shift)).norm(), 1e-12);
  }
  EXPECT_THROW(add_corrective_samples(x, xdot, attractor, -1, 0.1, 1.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace andp
