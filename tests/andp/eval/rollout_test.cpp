#include "andp/eval/rollout.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

namespace {

using andp::Integrator;
using andp::Mat;
using andp::Vec;

// xdot_c = -A (x_c - x*), with x_nc entries appended to the state but ignored by the field.
class LinearField : public andp::VelocityField {
 public:
  LinearField(Mat a, Vec target, int non_controlled = 0)
      : a_(std::move(a)), target_(std::move(target)), nc_(non_controlled) {}
  int state_dim() const override { return static_cast<int>(target_.size()) + nc_; }
  int controlled_dim() const override { return static_cast<int>(target_.size()); }
  void evaluate(const andp::ConstVecRef& x, andp::VecRef xdot_c) override {
    xdot_c.noalias() = -a_ * (x.head(target_.size()) - target_);
  }
  Vec attractor() const override { return target_; }
  // The exact solution x*(t) = x* + exp(-A t) (x0 - x*).
  Vec exact(const Vec& x0_c, double t) const { return target_ + (-a_ * t).exp() * (x0_c - target_); }

 private:
  Mat a_;
  Vec target_;
  int nc_;
};

// xdot_c = x_nc - x_c: converges to wherever x_nc says, so it shows whether every RK4 stage sees x_nc.
class FollowContextField : public andp::VelocityField {
 public:
  int state_dim() const override { return 4; }
  int controlled_dim() const override { return 2; }
  void evaluate(const andp::ConstVecRef& x, andp::VecRef xdot_c) override { xdot_c = x.tail(2) - x.head(2); }
};

// xdot = x^2 blows up in finite time.
class BlowUpField : public andp::VelocityField {
 public:
  int state_dim() const override { return 1; }
  int controlled_dim() const override { return 1; }
  void evaluate(const andp::ConstVecRef& x, andp::VecRef xdot_c) override { xdot_c(0) = x(0) * x(0); }
};

LinearField make_linear(int non_controlled = 0) {
  Mat a(2, 2);
  a << 1.0, 0.8, -0.3, 2.0;  // non-symmetric, A + A^T positive definite: a spiral-ish stable system
  Vec target(2);
  target << 0.5, -1.0;
  return LinearField(a, target, non_controlled);
}

double final_error(LinearField& field, const Vec& x0, double dt, double horizon, Integrator integ) {
  andp::RolloutConfig cfg;
  cfg.dt = dt;
  cfg.max_steps = static_cast<int>(std::lround(horizon / dt));
  cfg.integrator = integ;
  const auto r = andp::rollout(field, x0, cfg);
  EXPECT_EQ(r.x.cols(), cfg.max_steps + 1);
  EXPECT_NEAR(r.t(r.t.size() - 1), horizon, 1e-12);
  return (r.x.col(r.x.cols() - 1).head(2) - field.exact(x0.head(2), horizon)).norm();
}

TEST(Rollout, EulerIsFirstOrder) {
  auto field = make_linear();
  Vec x0(2);
  x0 << 3.0, 2.0;
  const double e1 = final_error(field, x0, 0.02, 1.0, Integrator::kEuler);
  const double e2 = final_error(field, x0, 0.01, 1.0, Integrator::kEuler);
  EXPECT_GT(e1, 1e-4);  // the error is real, not rounding
  EXPECT_NEAR(e1 / e2, 2.0, 0.15);
}

TEST(Rollout, Rk4IsFourthOrder) {
  auto field = make_linear();
  Vec x0(2);
  x0 << 3.0, 2.0;
  const double e1 = final_error(field, x0, 0.1, 1.0, Integrator::kRk4);
  const double e2 = final_error(field, x0, 0.05, 1.0, Integrator::kRk4);
  EXPECT_GT(e2, 1e-10);
  EXPECT_NEAR(e1 / e2, 16.0, 2.0);
  // And RK4 beats Euler by orders of magnitude at the same step.
  EXPECT_LT(e2 * 1e3, final_error(field, x0, 0.05, 1.0, Integrator::kEuler));
}

TEST(Rollout, FirstColumnIsStartAndTimeIsUniform) {
  auto field = make_linear();
  Vec x0(2);
  x0 << 1.0, 1.0;
  andp::RolloutConfig cfg;
  cfg.dt = 0.05;
  cfg.max_steps = 10;
  const auto r = andp::rollout(field, x0, cfg);
  ASSERT_EQ(r.t.size(), 11);
  EXPECT_EQ(r.x.col(0), x0);
  for (int k = 0; k <= 10; ++k) EXPECT_DOUBLE_EQ(r.t(k), 0.05 * k);
  EXPECT_FALSE(r.stopped_early);
}

TEST(Rollout, StopRadiusEndsRolloutNearAttractor) {
  auto field = make_linear();
  Vec x0(2);
  x0 << 3.0, 2.0;
  andp::RolloutConfig cfg;
  cfg.dt = 0.01;
  cfg.max_steps = 5000;
  cfg.stop_radius = 0.05;
  const auto r = andp::rollout(field, x0, cfg);
  EXPECT_TRUE(r.stopped_early);
  EXPECT_LT(r.x.cols(), 5001);
  const Vec last = r.x.col(r.x.cols() - 1);
  const Vec before = r.x.col(r.x.cols() - 2);
  EXPECT_LT((last - field.attractor()).norm(), 0.05);
  EXPECT_GE((before - field.attractor()).norm(), 0.05);  // stopped at the first step inside, not later
}

TEST(Rollout, StopRadiusNeedsAnAttractor) {
  BlowUpField field;  // no attractor
  andp::RolloutConfig cfg;
  cfg.stop_radius = 0.1;
  EXPECT_THAT([&] { andp::rollout(field, Vec::Constant(1, 0.1), cfg); },
              testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("attractor")));
}

TEST(Rollout, NonControlledPartHeldFixedAndSeenByEveryStage) {
  for (auto integ : {Integrator::kEuler, Integrator::kRk4}) {
    FollowContextField field;
    Vec x0(4);
    x0 << 0.0, 0.0, 2.0, -3.0;
    andp::RolloutConfig cfg;
    cfg.integrator = integ;
    cfg.dt = 0.01;
    cfg.max_steps = 1500;  // 15 time constants
    const auto r = andp::rollout(field, x0, cfg);
    for (int k = 0; k < r.x.cols(); ++k) {
      ASSERT_EQ(r.x(2, k), 2.0);
      ASSERT_EQ(r.x(3, k), -3.0);
    }
    EXPECT_NEAR(r.x(0, r.x.cols() - 1), 2.0, 1e-5);
    EXPECT_NEAR(r.x(1, r.x.cols() - 1), -3.0, 1e-5);
  }
  // With x_nc entries the linear field still follows its analytic solution on x_c.
  auto field = make_linear(2);
  Vec x0(4);
  x0 << 3.0, 2.0, 7.0, 8.0;
  andp::RolloutConfig cfg;
  cfg.integrator = Integrator::kRk4;
  cfg.max_steps = 100;
  const auto r = andp::rollout(field, x0, cfg);
  EXPECT_LT((r.x.col(100).head(2) - field.exact(x0.head(2), 1.0)).norm(), 1e-8);
  EXPECT_EQ(r.x.col(100).tail(2), x0.tail(2));
}

TEST(Rollout, BadInputThrowsNamingTheField) {
  auto field = make_linear(1);
  andp::RolloutConfig cfg;
  const auto throws_with = [&](const Vec& x0, const andp::RolloutConfig& c, const std::string& what) {
    EXPECT_THAT([&] { andp::rollout(field, x0, c); },
                testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr(what)))
        << what;
  };
  throws_with(Vec::Zero(2), cfg, "x0 has 2 entries");
  throws_with(Vec::Zero(4), cfg, "x0 has 4 entries");
  Vec bad = Vec::Zero(3);
  bad(2) = std::nan("");
  throws_with(bad, cfg, "x0(2)");
  bad(2) = INFINITY;
  throws_with(bad, cfg, "x0(2)");
  auto c = cfg;
  c.dt = 0.0;
  throws_with(Vec::Zero(3), c, "dt");
  c.dt = -0.01;
  throws_with(Vec::Zero(3), c, "dt");
  c.dt = std::nan("");
  throws_with(Vec::Zero(3), c, "dt");
  c = cfg;
  c.max_steps = 0;
  throws_with(Vec::Zero(3), c, "max_steps");
  c = cfg;
  c.stop_radius = -1.0;
  throws_with(Vec::Zero(3), c, "stop_radius");
}

TEST(Rollout, NonFiniteStateThrowsWithStepNumber) {
  BlowUpField field;
  andp::RolloutConfig cfg;
  cfg.dt = 1.0;
  cfg.max_steps = 100;
  // Euler x <- x + x^2 from 1: 2, 6, 42, 1806, ... overflows to inf at step 11.
  EXPECT_THAT([&] { andp::rollout(field, Vec::Constant(1, 1.0), cfg); },
              testing::ThrowsMessage<std::runtime_error>(testing::HasSubstr("non-finite at step 11")));
}

TEST(IntegrateStep, MatchesRolloutAndRejectsUnsizedWorkspace) {
  auto field = make_linear(1);
  Vec x0(3);
  x0 << 3.0, 2.0, 5.0;
  andp::RolloutConfig cfg;
  cfg.integrator = Integrator::kRk4;
  cfg.max_steps = 20;
  const auto r = andp::rollout(field, x0, cfg);
  andp::RolloutWorkspace ws(field);
  Vec x = x0;
  for (int k = 0; k < 20; ++k) andp::integrate_step(field, Integrator::kRk4, cfg.dt, x, ws);
  EXPECT_EQ(x, r.x.col(20));

  andp::RolloutWorkspace empty;
  EXPECT_THROW(andp::integrate_step(field, Integrator::kEuler, 0.01, x, empty), std::invalid_argument);
  Vec short_x = Vec::Zero(2);
  EXPECT_THROW(andp::integrate_step(field, Integrator::kEuler, 0.01, short_x, ws), std::invalid_argument);
}

}  // namespace
