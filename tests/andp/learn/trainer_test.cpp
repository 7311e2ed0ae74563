// The trainer's optimisers on a small least-squares problem whose answer is known: one AdamW step matches
// the formula, each chain ("adam", "lbfgs", "adam+lbfgs") does what its name says, and the same seed gives
// the same result bit for bit.
#include "andp/learn/trainer.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "andp/learn/adam.hpp"

namespace andp {
namespace {

// L = (1/M) sum_s (a_s . p - b_s)^2 with b generated from p* = (1, -2, 0.5): the minimum is p*.
class LeastSquares final : public Objective {
 public:
  LeastSquares() : a_(3, 200), b_(200) {
    const Vec truth = (Vec(3) << 1.0, -2.0, 0.5).finished();
    for (int s = 0; s < 200; ++s) {
      a_.col(s) << std::sin(0.3 * s), std::cos(0.7 * s), 1.0;
      b_[s] = a_.col(s).dot(truth);
    }
  }
  int num_params() const override { return 3; }
  int num_samples() const override { return 200; }
  double evaluate(const Vec& p, const std::vector<int>& samples, Vec* grad) override {
    double loss = 0;
    if (grad) *grad = Vec::Zero(3);
    for (int s : samples) {
      const double r = a_.col(s).dot(p) - b_[s];
      loss += r * r;
      if (grad) *grad += 2 * r * a_.col(s);
    }
    const double m = static_cast<double>(samples.size());
    if (grad) *grad /= m;
    ++evaluations;
    return loss / m;
  }
  Vec decay_mask() const override { return Vec::Ones(3); }
  int evaluations = 0;

 private:
  Mat a_;
  Vec b_;
};

TrainerConfig quiet(const std::string& optimizer) {
  TrainerConfig c;
  c.optimizer = optimizer;
  c.weight_decay = 0;
  c.epochs = 200;
  c.learning_rate = 0.05;
  c.patience = 0;
  c.checkpoint_every = 0;
  return c;
}

TEST(AdamW, OneStepMatchesTheFormula) {
  AdamSettings s{0.1, 0.01, 0.9, 0.999, 1e-8};
  AdamW adam(2, s);
  Vec p = (Vec(2) << 1.0, -1.0).finished();
  const Vec g = (Vec(2) << 0.5, -2.0).finished(), mask = (Vec(2) << 1.0, 0.0).finished();
  adam.step(g, mask, &p);
  // Bias-corrected first step: m^ = g, v^ = g^2, so the update is lr (sign(g) + wd mask p) up to eps.
  EXPECT_NEAR(p[0], 1.0 - 0.1 * (0.5 / (0.5 + 1e-8) + 0.01 * 1.0), 1e-15);
  EXPECT_NEAR(p[1], -1.0 - 0.1 * (-2.0 / (2.0 + 1e-8)), 1e-15);
  EXPECT_EQ(adam.steps(), 1);
}

TEST(Trainer, EveryChainReachesTheKnownMinimum) {
  const Vec truth = (Vec(3) << 1.0, -2.0, 0.5).finished();
  for (const char* name : {"adam", "lbfgs", "adam+lbfgs"}) {
    LeastSquares obj;
    const TrainResult r = train(obj, Vec::Zero(3), quiet(name), nullptr);
    EXPECT_LT((r.params - truth).norm(), std::string(name) == "adam" ? 2e-2 : 1e-6) << name;
    EXPECT_EQ(r.epochs > 0, std::string(name) != "lbfgs") << name;
    EXPECT_EQ(r.evaluations > 0, std::string(name) != "adam") << name;
    EXPECT_EQ(r.stop_reason.rfind("lbfgs", 0) == 0, std::string(name) != "adam")
        << name << ": " << r.stop_reason;
  }
}

TEST(Trainer, LbfgsAfterAdamStartsFromAdamsBest) {
  LeastSquares a_obj, both_obj;
  TrainerConfig adam = quiet("adam"), both = quiet("adam+lbfgs");
  adam.epochs = both.epochs = 20;
  const TrainResult a = train(a_obj, Vec::Zero(3), adam, nullptr);
  const TrainResult b = train(both_obj, Vec::Zero(3), both, nullptr);
  // The Adam part is the same run: same draws, same curve, then L-BFGS adds its log points.
  ASSERT_GE(b.train_curve.size(), a.train_curve.size());
  for (size_t k = 0; k < a.train_curve.size(); ++k) EXPECT_EQ(a.train_curve[k], b.train_curve[k]);
  EXPECT_EQ(a.epochs, b.epochs);
  EXPECT_LT(b.train_loss, 1e-3 * a.train_loss);
}

TEST(Trainer, SameSeedIsBitIdenticalAndTheValidationSplitIsHeldOut) {
  LeastSquares o1, o2, o3;
  TrainerConfig c = quiet("adam+lbfgs");
  c.epochs = 30;
  const TrainResult r1 = train(o1, Vec::Zero(3), c, nullptr), r2 = train(o2, Vec::Zero(3), c, nullptr);
  EXPECT_EQ(r1.params, r2.params);
  EXPECT_EQ(r1.train_curve, r2.train_curve);
  EXPECT_EQ(r1.validation_curve, r2.validation_curve);
  c.seed = 2;
  const TrainResult r3 = train(o3, Vec::Zero(3), c, nullptr);
  EXPECT_NE(r1.train_curve, r3.train_curve);
  // With a split, validation differs from training; it is the loss at the returned parameters.
  EXPECT_NE(r1.validation_curve.front(), r1.train_curve.front());
}

TEST(Trainer, RejectsAnUnknownOptimizerByName) {
  LeastSquares obj;
  TrainerConfig c = quiet("lbfgs+adam");
  try {
    train(obj, Vec::Zero(3), c, nullptr);
    FAIL() << "an unknown optimizer must be rejected";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lbfgs+adam"), std::string::npos);
  }
  EXPECT_EQ(obj.evaluations, 0);
}

}  // namespace
}  // namespace andp

namespace andp {
namespace {

// No out-of-range setting reaches the loop: a validation fraction of 1.5 used to overflow a buffer.
TEST(Trainer, RefusesSettingsOutOfTheirRangeNamingTheField) {
  const auto error_of = [](auto&& edit) {
    TrainerConfig c;
    edit(c);
    try {
      check_config(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of([](TrainerConfig&) {}), "no error");
  EXPECT_NE(error_of([](TrainerConfig& c) { c.validation_fraction = 1.5; }).find("validation_fraction"),
            std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.validation_fraction = -0.1; }).find("validation_fraction"),
            std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.patience = -1; }).find("patience"), std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.lbfgs_max_evals = 0; }).find("lbfgs_max_evals"),
            std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.weight_decay = -1; }).find("weight_decay"), std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.max_seconds = -2; }).find("max_seconds"), std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.learning_rate = std::nan(""); }).find("learning_rate"),
            std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.batch_size = 0; }).find("batch_size"), std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.batch_parts = 0; }).find("batch_parts"), std::string::npos);
  EXPECT_NE(error_of([](TrainerConfig& c) { c.batch_parts = kMaxBatchParts + 1; }).find("batch_parts"),
            std::string::npos);
}

}  // namespace
}  // namespace andp
