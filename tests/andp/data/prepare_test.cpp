#include "andp/data/prepare.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

#include "andp/data/synthetic_shapes.hpp"

namespace {

using andp::DemoSet;
using andp::Mat;
using andp::Vec;
using andp::VelocityConfig;

// A 2-D demo that moves from (1, 2) to (-3, 4) and then creeps on, slower than the trimming threshold,
// to (-3, 4 + 1e-4): trimming drops the creep, so the recorded end and the last kept point differ.
DemoSet creeping_demo() {
  const int T = 200;
  DemoSet set;
  set.state_names = {"x", "y"};
  set.source = "test";
  andp::Demonstration d;
  d.id = 1;
  d.t = Vec::LinSpaced(T, 0.0, 1.99);
  d.x.resize(2, T);
  for (int j = 0; j < T; ++j) {
    const double s = std::min(j / 100.0, 1.0);
    d.x(0, j) = 1 - 4 * s;
    d.x(1, j) = 2 + 2 * s + (j > 100 ? 1e-6 * (j - 100) : 0.0);
  }
  set.demos.push_back(d);
  return set;
}

TEST(Prepare, AttractorIsTheRecordedEndTakenBeforeTrimming) {
  const DemoSet set = creeping_demo();
  const andp::PreparedData p = andp::prepare(set, 2, VelocityConfig{});
  EXPECT_EQ(p.attractor, set.demos[0].x.col(199));
  ASSERT_LT(p.demos.demos[0].samples(), 199);  // the creep was trimmed ...
  const Vec last = p.x.col(p.x.cols() - 1);
  EXPECT_GT((last - p.attractor).norm(), 5e-5);  // ... so the last kept point is short of the recorded end
  EXPECT_EQ(p.x.cols(), p.demos.demos[0].samples());
  EXPECT_EQ(p.xdot.col(p.xdot.cols() - 1), Vec::Zero(2));  // zero_final_velocity
}

TEST(Prepare, IsBitIdenticalToTheStepsByHand) {
  andp::ShapeConfig sc;
  sc.name = "angle";
  sc.samples = 300;
  DemoSet set = andp::make_synthetic_shape(sc);
  VelocityConfig vc;
  vc.smoothing_window = 3;
  const andp::PreparedData p = andp::prepare(set, 2, vc);
  const Vec attractor = andp::mean_final_point(set, 2);
  andp::estimate_velocities(set, 2, vc);
  const andp::TrainingData td = andp::stack(set, 2);
  EXPECT_EQ(p.attractor, attractor);
  EXPECT_EQ(p.x, td.x);
  EXPECT_EQ(p.xdot, td.xdot);
  EXPECT_EQ(p.demo_of_sample, td.demo_of_sample);
  ASSERT_EQ(p.demos.demos.size(), set.demos.size());
  for (size_t k = 0; k < set.demos.size(); ++k) EXPECT_EQ(p.demos.demos[k].xdot, set.demos[k].xdot);
}

TEST(Prepare, GivenAttractorAndRecordedVelocitiesAreKept) {
  DemoSet set = creeping_demo();
  set.demos[0].xdot = Mat::Constant(2, 200, 0.5);  // as a data set that records velocities
  const Vec a = (Vec(2) << 0.25, -0.5).finished();
  const andp::PreparedData p = andp::prepare(set, 2, std::nullopt, a);
  EXPECT_EQ(p.attractor, a);
  EXPECT_EQ(p.x, set.demos[0].x);  // nothing trimmed
  EXPECT_EQ(p.xdot, set.demos[0].xdot);
}

TEST(Prepare, RejectsAnAttractorOfTheWrongSizeAndMissingVelocities) {
  const DemoSet set = creeping_demo();
  EXPECT_THROW(andp::prepare(set, 2, VelocityConfig{}, Vec::Zero(3)), std::invalid_argument);
  EXPECT_THROW(andp::prepare(set, 2, std::nullopt), std::runtime_error);  // stack: no velocities
  EXPECT_THROW(andp::prepare(set, 3, VelocityConfig{}), std::invalid_argument);
}

}  // namespace

namespace {

DemoSet shapes(double scale) {
  andp::ShapeConfig c;
  c.name = "angle";
  c.demos = 4;
  c.samples = 100;
  DemoSet set = andp::make_synthetic_shape(c);
  for (auto& d : set.demos) d.x *= scale;
  return set;
}

TEST(Prepare, DemosThatDoNotShareAGoalAreNamed) {
  EXPECT_TRUE(andp::prepare(shapes(1), 2, VelocityConfig{}).warnings.empty());
  DemoSet set = shapes(1);
  auto& off = set.demos[2];
  const double extent = 100;  // the angle shape spans about 100 units
  for (int j = 0; j < off.samples(); ++j) off.x(0, j) += 0.5 * extent * j / (off.samples() - 1.0);
  const andp::PreparedData p = andp::prepare(set, 2, VelocityConfig{});
  // The stray demo, and the default attractor (the mean end point), which it pulls away from the others.
  ASSERT_EQ(p.warnings.size(), 2u);
  EXPECT_NE(p.warnings[0].find("demo " + std::to_string(off.id) + " ends"), std::string::npos)
      << p.warnings[0];
  EXPECT_NE(p.warnings[0].find("may not share one goal"), std::string::npos);
  EXPECT_NE(p.warnings[1].find("the attractor is"), std::string::npos) << p.warnings[1];
  // Given where the other demos end, only the stray demo is named.
  const Vec goal = set.demos[0].x.col(set.demos[0].samples() - 1);
  EXPECT_EQ(andp::prepare(set, 2, VelocityConfig{}, goal).warnings.size(), 1u);
}

TEST(Prepare, DataAtAScaleTheLearnersAreNotTestedOnIsRefusedWithTheReason) {
  EXPECT_NO_THROW(andp::prepare(shapes(1e-5), 2, VelocityConfig{}));
  EXPECT_NO_THROW(andp::prepare(shapes(1e5), 2, VelocityConfig{}));
  for (double scale : {1e-12, 1e12}) {
    try {
      andp::prepare(shapes(scale), 2, VelocityConfig{});
      ADD_FAILURE() << "scale " << scale << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("rescale the data"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
