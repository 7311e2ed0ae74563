#include "andp/data/demonstrations.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "andp/data/demo_test_sets.hpp"

namespace {

using andp::Demonstration;
using andp::DemoSet;
using andp::Mat;
using andp::Vec;
using andp::VelocityConfig;
using andp::test::single_demo;

VelocityConfig raw_config() {
  VelocityConfig cfg;
  cfg.trim_motionless = false;
  cfg.zero_final_velocity = false;
  return cfg;
}

// ---------------------------------------------------------------------------------------------------------
// Velocities

TEST(Velocities, QuadraticOnNonUniformStepsIsExactAndPairedWithItsOwnSample) {
  Vec t(6);
  t << 0.0, 0.1, 0.4, 0.5, 1.0, 1.05;
  Mat x(2, 6);
  for (int j = 0; j < 6; ++j) x.col(j) << 3.0 * t[j] * t[j] - t[j] + 2.0, -0.5 * t[j] * t[j];
  DemoSet set = single_demo(t, x);
  andp::estimate_velocities(set, 2, raw_config());
  const Mat& v = set.demos[0].xdot;
  ASSERT_EQ(v.rows(), 2);
  ASSERT_EQ(v.cols(), 6);
  for (int j = 0; j < 6; ++j) {
    // The derivative at t_j itself, not at a neighbour or a midpoint, so velocity j pairs with state j.
    EXPECT_NEAR(v(0, j), 6.0 * t[j] - 1.0, 1e-10) << j;
    EXPECT_NEAR(v(1, j), -t[j], 1e-10) << j;
  }
  EXPECT_EQ(set.demos[0].x, x);  // states untouched
}

double sine_max_error(int T, bool non_uniform) {
  Vec t(T);
  Mat x(2, T);
  Mat exact(2, T);
  for (int j = 0; j < T; ++j) {
    const double s = 2.0 * j / (T - 1);
    t[j] = non_uniform ? s + 0.4 * s * s : s;  // step grows threefold along the demo
    x.col(j) << std::sin(3.0 * t[j]), std::cos(2.0 * t[j]);
    exact.col(j) << 3.0 * std::cos(3.0 * t[j]), -2.0 * std::sin(2.0 * t[j]);
  }
  DemoSet set = single_demo(t, x);
  andp::estimate_velocities(set, 2, raw_config());
  return (set.demos[0].xdot - exact).cwiseAbs().maxCoeff();
}

TEST(Velocities, SineErrorIsSecondOrderInTheStepIncludingEndsAndNonUniformSteps) {
  for (bool non_uniform : {false, true}) {
    const double e1 = sine_max_error(101, non_uniform);
    const double e2 = sine_max_error(201, non_uniform);
    const double e3 = sine_max_error(401, non_uniform);
    EXPECT_LT(e3, 2e-3) << non_uniform;
    EXPECT_GT(e1 / e2, 3.5) << non_uniform;  // halving the step divides the error by ~4
    EXPECT_LT(e1 / e2, 4.5) << non_uniform;
    EXPECT_GT(e2 / e3, 3.5) << non_uniform;
  }
}

TEST(Velocities, TwoSampleDemoUsesTheSlopeAndFinalVelocityIsZeroed) {
  Vec t(2);
  t << 1.0, 1.5;
  Mat x(1, 2);
  x << 2.0, 3.0;
  DemoSet set = single_demo(t, x);
  andp::estimate_velocities(set, 1, raw_config());
  EXPECT_DOUBLE_EQ(set.demos[0].xdot(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(set.demos[0].xdot(0, 1), 2.0);
  VelocityConfig cfg;  // defaults: trim + zero final
  andp::estimate_velocities(set, 1, cfg);
  EXPECT_EQ(set.demos[0].samples(), 2);
  EXPECT_DOUBLE_EQ(set.demos[0].xdot(0, 0), 2.0);
  EXPECT_EQ(set.demos[0].xdot(0, 1), 0.0);
}

TEST(Velocities, SmoothingKeepsLinesExactReducesNoiseAndLeavesStatesAlone) {
  const int T = 200;
  Vec t = Vec::LinSpaced(T, 0.0, 2.0);
  Mat line(1, T);
  line.row(0) = (4.0 * t.array() - 1.0).matrix().transpose();
  DemoSet set = single_demo(t, line);
  VelocityConfig cfg = raw_config();
  cfg.smoothing_window = 7;
  andp::estimate_velocities(set, 1, cfg);
  EXPECT_LT((set.demos[0].xdot.array() - 4.0).abs().maxCoeff(), 1e-9);
  EXPECT_EQ(set.demos[0].x, line);

  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-3);
  Mat noisy(1, T);
  for (int j = 0; j < T; ++j) noisy(0, j) = std::sin(t[j]) + noise(rng);
  auto rms_error = [&](int window) {
    DemoSet s = single_demo(t, noisy);
    VelocityConfig c = raw_config();
    c.smoothing_window = window;
    andp::estimate_velocities(s, 1, c);
    double e = 0.0;
    for (int j = 10; j < T - 10; ++j) e += std::pow(s.demos[0].xdot(0, j) - std::cos(t[j]), 2);
    return std::sqrt(e / (T - 20));
  };
  EXPECT_LT(rms_error(9), 0.5 * rms_error(1));
}

TEST(Velocities, TrimmingDropsStationaryHeadAndTailAndKeepsTheMotion) {
  // 0..29 at rest at a, 29..129 moving linearly a -> b, 129..199 at rest at b (with sub-threshold jitter).
  const int T = 200;
  const Vec t = Vec::LinSpaced(T, 0.0, 1.99);
  Eigen::Vector3d a(1, 2, 5), b(-3, 4, 5);
  Mat x(3, T);
  for (int j = 0; j < T; ++j) {
    const double s = std::clamp((j - 29) / 100.0, 0.0, 1.0);
    x.col(j) = a + s * (b - a);
    if (j > 140) x(0, j) += 1e-5 * ((j % 2) ? 1 : -1);
  }
  DemoSet set = single_demo(t, x);
  set.has_image_column = true;
  for (int j = 0; j < T; ++j) set.demos[0].images.push_back("f" + std::to_string(j) + ".png");
  set.demos[0].extra_images.push_back(set.demos[0].images);
  set.extra_image_names = {"image_side"};
  VelocityConfig cfg;
  andp::estimate_velocities(set, 2, cfg);
  const Demonstration& d = set.demos[0];
  // Sample 29 and 129 move at half speed (central differences); one boundary sample kept each side.
  ASSERT_EQ(d.samples(), 103);
  EXPECT_EQ(d.t[0], t[28]);
  EXPECT_EQ(d.t[102], t[130]);
  EXPECT_EQ(d.x, x.middleCols(28, 103));
  EXPECT_EQ(d.images.front(), "f28.png");
  EXPECT_EQ(d.images.back(), "f130.png");
  EXPECT_EQ(d.extra_images[0], d.images);
  EXPECT_EQ(d.xdot.rows(), 2);
  EXPECT_EQ(d.xdot.cols(), 103);
  EXPECT_LT((d.x.col(0) - a).norm(), 1e-12);          // still starts where the motion starts
  EXPECT_LT((d.x.col(102) - b).norm(), 1e-12);        // and ends where it stops
  const double speed = (b - a).head(2).norm() / 1.0;  // 100 steps of 0.01 s
  for (int j = 2; j < 101; ++j) EXPECT_NEAR(d.xdot.col(j).norm(), speed, 1e-9) << j;
  EXPECT_EQ(d.xdot.col(102).norm(), 0.0);

  // Without trimming everything stays.
  DemoSet keep = single_demo(t, x);
  cfg.trim_motionless = false;
  andp::estimate_velocities(keep, 2, cfg);
  EXPECT_EQ(keep.demos[0].samples(), T);
}

TEST(Velocities, DemoThatNeverMovesCannotBeTrimmed) {
  DemoSet set = single_demo(Vec::LinSpaced(10, 0.0, 1.0), Mat::Constant(2, 10, 3.0));
  try {
    andp::estimate_velocities(set, 2, VelocityConfig());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "test: demo 7: never moves (peak speed 0); cannot trim motionless samples");
  }
  VelocityConfig cfg;
  cfg.trim_motionless = false;
  andp::estimate_velocities(set, 2, cfg);
  EXPECT_EQ(set.demos[0].xdot, Mat::Zero(2, 10));
}

TEST(Velocities, ASingleMovingStepKeepsAtLeastTwoSamples) {
  Mat x = Mat::Zero(1, 50);
  x.rightCols(1).setConstant(1.0);  // jumps at the very last step
  DemoSet set = single_demo(Vec::LinSpaced(50, 0.0, 4.9), x);
  andp::estimate_velocities(set, 1, VelocityConfig());
  EXPECT_GE(set.demos[0].samples(), 2);
  EXPECT_EQ(set.demos[0].x(0, set.demos[0].samples() - 1), 1.0);
}

TEST(Velocities, RejectsBadControlledDimAndConfig) {
  DemoSet set = single_demo(Vec::LinSpaced(5, 0.0, 1.0), Mat::Random(3, 5));
  for (int dc : {0, 4, -1}) {
    try {
      andp::estimate_velocities(set, dc, VelocityConfig());
      ADD_FAILURE() << dc;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "estimate_velocities: controlled_dim " + std::to_string(dc) +
                                           " is outside 1..3 (the state dimension of test)");
    }
    EXPECT_THROW(andp::stack(set, dc), std::invalid_argument);
    EXPECT_THROW(andp::mean_final_point(set, dc), std::invalid_argument);
  }
  VelocityConfig even;
  even.smoothing_window = 4;
  EXPECT_THROW(andp::estimate_velocities(set, 2, even), std::invalid_argument);
  VelocityConfig frac;
  frac.trim_speed_fraction = 1.0;
  EXPECT_THROW(andp::estimate_velocities(set, 2, frac), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------
// Stacking and the attractor

DemoSet three_demos() {
  DemoSet set;
  set.state_names = {"x", "y", "phase"};
  set.source = "three";
  for (int k = 0; k < 3; ++k) {
    Demonstration d;
    d.id = 10 * (k + 1);
    const int T = 5 + 3 * k;
    d.t = Vec::LinSpaced(T, 0.0, 0.1 * (T - 1));
    d.x.resize(3, T);
    for (int j = 0; j < T; ++j) d.x.col(j) << (k + 1) * d.t[j] * d.t[j], std::sin(d.t[j] + k), 100.0 * k + j;
    set.demos.push_back(d);
  }
  return set;
}

TEST(Stack, RefusesMissingVelocities) {
  DemoSet set = three_demos();
  try {
    andp::stack(set, 2);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("three: demo 10 has xdot 0 x 0, expected 2 x 5"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("estimate_velocities"), std::string::npos);
  }
  andp::estimate_velocities(set, 2, raw_config());
  EXPECT_THROW(andp::stack(set, 3), std::runtime_error);  // estimated for another controlled_dim
  EXPECT_THROW(andp::stack(set, 2, {0, 3}), std::invalid_argument);
}

TEST(Stack, ShapesAndPairingOfStateAndVelocity) {
  DemoSet set = three_demos();
  andp::estimate_velocities(set, 2, raw_config());
  const andp::TrainingData data = andp::stack(set, 2);
  const int M = 5 + 8 + 11;
  ASSERT_EQ(data.x.rows(), 3);
  ASSERT_EQ(data.x.cols(), M);
  ASSERT_EQ(data.xdot.rows(), 2);
  ASSERT_EQ(data.xdot.cols(), M);
  ASSERT_EQ(data.demo_of_sample.size(), static_cast<size_t>(M));
  int m = 0;
  for (int k = 0; k < 3; ++k) {
    const Demonstration& d = set.demos[k];
    for (int j = 0; j < d.samples(); ++j, ++m) {
      EXPECT_EQ(data.demo_of_sample[m], k);
      EXPECT_EQ(data.x.col(m), d.x.col(j));
      EXPECT_EQ(data.xdot.col(m), d.xdot.col(j));
      // x = (k+1) t^2 is quadratic: its velocity at the same instant is 2 (k+1) t.
      EXPECT_NEAR(data.xdot(0, m), 2.0 * (k + 1) * d.t[j], 1e-9);
      EXPECT_EQ(data.x(2, m), 100.0 * k + j);  // the uncontrolled row says which sample it is
    }
  }
  const andp::TrainingData sub = andp::stack(set, 2, {2, 0});
  ASSERT_EQ(sub.x.cols(), 16);
  EXPECT_EQ(sub.demo_of_sample.front(), 2);
  EXPECT_EQ(sub.demo_of_sample.back(), 0);
  EXPECT_EQ(sub.x.leftCols(11), set.demos[2].x);
  EXPECT_EQ(sub.xdot.rightCols(5), set.demos[0].xdot);
}

TEST(Stack, MeanFinalPointOfTheControlledPart) {
  DemoSet set = three_demos();
  const Vec g = andp::mean_final_point(set, 2);
  ASSERT_EQ(g.size(), 2);
  Vec expected = Vec::Zero(2);
  for (const auto& d : set.demos) expected += d.x.col(d.samples() - 1).head(2) / 3.0;
  EXPECT_LT((g - expected).norm(), 1e-14);
  EXPECT_NEAR(g[0], (1 * 0.16 + 2 * 0.49 + 3 * 1.0) / 3.0, 1e-12);
  DemoSet empty;
  empty.state_names = {"x"};
  EXPECT_THROW(andp::mean_final_point(empty, 1), std::runtime_error);
}

}  // namespace
