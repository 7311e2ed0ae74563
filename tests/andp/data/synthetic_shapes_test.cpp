#include "andp/data/synthetic_shapes.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "andp/data/demo_csv.hpp"

namespace {

using andp::DemoSet;
using andp::ShapeConfig;

ShapeConfig config(const std::string& name, uint64_t seed = 1) {
  ShapeConfig cfg;
  cfg.name = name;
  cfg.seed = seed;
  return cfg;
}

TEST(SyntheticShapes, NamesAndUnknownNameListsThem) {
  const auto names = andp::synthetic_shape_names();
  for (const char* n : {"line", "angle", "sine", "s_shape", "c_shape", "spiral"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  try {
    andp::make_synthetic_shape(config("wiggle"));
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown synthetic shape 'wiggle'; known shapes: line, angle, sine, s_shape, c_shape, spiral");
  }
  EXPECT_THROW(andp::synthetic_shape_is_monotone("wiggle"), std::invalid_argument);
}

TEST(SyntheticShapes, RejectsBadConfig) {
  ShapeConfig c = config("line");
  c.demos = 0;
  EXPECT_THROW(andp::make_synthetic_shape(c), std::invalid_argument);
  c = config("line");
  c.samples = 2;
  EXPECT_THROW(andp::make_synthetic_shape(c), std::invalid_argument);
  c = config("line");
  c.duration = 0.0;
  EXPECT_THROW(andp::make_synthetic_shape(c), std::invalid_argument);
  c = config("line");
  c.variation = 0.5;
  EXPECT_THROW(andp::make_synthetic_shape(c), std::invalid_argument);
}

TEST(SyntheticShapes, DeterministicForASeedAndDifferentAcrossSeeds) {
  for (const auto& name : andp::synthetic_shape_names()) {
    const DemoSet a = andp::make_synthetic_shape(config(name, 7));
    const DemoSet b = andp::make_synthetic_shape(config(name, 7));
    const DemoSet c = andp::make_synthetic_shape(config(name, 8));
    ASSERT_EQ(a.demos.size(), 4u);
    for (size_t k = 0; k < a.demos.size(); ++k) {
      EXPECT_EQ(a.demos[k].t, b.demos[k].t) << name;
      EXPECT_EQ(a.demos[k].x, b.demos[k].x) << name;
      EXPECT_EQ(a.demos[k].xdot, b.demos[k].xdot) << name;
      EXPECT_GT((a.demos[k].x.col(0) - c.demos[k].x.col(0)).norm(), 0.1) << name << " demo " << k;
    }
    // Demos of one set differ from each other (start, scale, timing), like human demos.
    EXPECT_GT((a.demos[0].x.col(0) - a.demos[1].x.col(0)).norm(), 0.1) << name;
    EXPECT_NE(a.demos[0].t[999], a.demos[1].t[999]) << name;
  }
}

TEST(SyntheticShapes, EndAtTheOriginAtRestStayInRangeAndAreSmooth) {
  for (const auto& name : andp::synthetic_shape_names()) {
    double extent = 0.0;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      const DemoSet set = andp::make_synthetic_shape(config(name, seed));
      ASSERT_NO_THROW(andp::validate_demo_set(set)) << name;
      EXPECT_EQ(set.state_names, (std::vector<std::string>{"x", "y"}));
      for (const auto& d : set.demos) {
        const int T = d.samples();
        ASSERT_EQ(T, 1000);
        ASSERT_EQ(d.x.rows(), 2);
        ASSERT_EQ(d.xdot.rows(), 2);
        EXPECT_EQ(d.x(0, T - 1), 0.0) << name;
        EXPECT_EQ(d.x(1, T - 1), 0.0) << name;
        EXPECT_EQ(d.xdot.col(T - 1).norm(), 0.0) << name;
        EXPECT_EQ(d.t[0], 0.0);
        EXPECT_GT(d.t[T - 1], 0.8 * 4.0);
        EXPECT_LT(d.t[T - 1], 1.2 * 4.0);
        EXPECT_LE(d.x.cwiseAbs().maxCoeff(), 60.0) << name << " seed " << seed;
        extent = std::max(extent, d.x.cwiseAbs().maxCoeff());
        // Accelerate then decelerate: at rest at both ends, fastest in the middle part.
        const Eigen::VectorXd speed = d.xdot.colwise().norm().transpose();
        int peak = 0;
        const double vmax = speed.maxCoeff(&peak);
        EXPECT_GT(peak, 0.15 * T) << name;
        EXPECT_LT(peak, 0.85 * T) << name;
        EXPECT_LT(speed[0], 1e-9 * vmax) << name;
        EXPECT_LT(speed[5], 0.01 * vmax) << name;
        EXPECT_LT(speed[T - 6], 0.01 * vmax) << name;
        // The sampled positions really come to rest (not just the stored velocity).
        const double last_step = (d.x.col(T - 1) - d.x.col(T - 2)).norm() / (d.t[T - 1] - d.t[T - 2]);
        EXPECT_LT(last_step, 1e-4 * vmax) << name;
      }
    }
    EXPECT_GT(extent, 35.0) << name;  // LASA-like units
  }
}

TEST(SyntheticShapes, AnalyticVelocityMatchesFiniteDifferences) {
  for (const auto& name : andp::synthetic_shape_names()) {
    DemoSet set = andp::make_synthetic_shape(config(name, 3));
    const DemoSet analytic = set;
    andp::VelocityConfig cfg;
    cfg.trim_motionless = false;
    cfg.zero_final_velocity = false;
    andp::estimate_velocities(set, 2, cfg);
    for (size_t k = 0; k < set.demos.size(); ++k) {
      const auto& est = set.demos[k].xdot;
      const auto& exact = analytic.demos[k].xdot;
      const double peak = exact.colwise().norm().maxCoeff();
      EXPECT_LT((est - exact).cwiseAbs().maxCoeff(), 2e-3 * peak) << name << " demo " << k;
    }
  }
}

TEST(SyntheticShapes, MonotoneFlagMatchesTheBasePath) {
  for (const auto& name : andp::synthetic_shape_names()) {
    ShapeConfig cfg = config(name);
    cfg.variation = 0.0;
    cfg.demos = 2;
    const DemoSet set = andp::make_synthetic_shape(cfg);
    EXPECT_EQ(set.demos[0].x, set.demos[1].x) << name;  // no variation: identical demos
    const auto dist = set.demos[0].x.colwise().norm();
    // Rounding noise aside (the c_shape starts tangentially to a circle round the origin).
    bool decreasing = true;
    for (int j = 1; j < dist.size(); ++j) decreasing = decreasing && dist[j] <= dist[j - 1] + 1e-9 * dist[0];
    EXPECT_EQ(decreasing, andp::synthetic_shape_is_monotone(name)) << name;
  }
}

TEST(SyntheticShapes, CsvRoundTripIsExact) {
  const DemoSet set = andp::make_synthetic_shape(config("spiral", 5));
  const auto dir = std::filesystem::temp_directory_path() / ("andp_shapes_test_" + std::to_string(getpid()));
  const std::string path = (dir / "spiral.csv").string();
  andp::save_demo_csv(path, set);
  const DemoSet back = andp::load_demo_csv(path);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(back.demos.size(), set.demos.size());
  for (size_t k = 0; k < set.demos.size(); ++k) {
    EXPECT_EQ(back.demos[k].id, set.demos[k].id);
    EXPECT_EQ(back.demos[k].t, set.demos[k].t);
    EXPECT_EQ(back.demos[k].x, set.demos[k].x);
  }
}

TEST(SyntheticShapes, DefaultPipelineTrimsOnlyTheSlowEnds) {
  for (const auto& name : andp::synthetic_shape_names()) {
    DemoSet set = andp::make_synthetic_shape(config(name, 5));
    EXPECT_EQ(andp::mean_final_point(set, 2).norm(), 0.0) << name;
    andp::estimate_velocities(set, 2, andp::VelocityConfig());
    for (const auto& d : set.demos) {
      // The ends below 1 % of peak speed go; the motion stays; the last kept point is still close to the
      // goal (within 1 % of the extent: the spiral, slow near its centre, is the worst at ~0.25).
      EXPECT_LT(d.samples(), 1000) << name;
      EXPECT_GT(d.samples(), 850) << name;
      EXPECT_LT(d.x.col(d.samples() - 1).norm(), 0.5) << name;
      EXPECT_EQ(d.xdot.col(d.samples() - 1).norm(), 0.0) << name;
    }
    EXPECT_LT(andp::mean_final_point(set, 2).norm(), 0.5) << name;
    const auto data = andp::stack(set, 2);
    EXPECT_EQ(data.x.cols(), set.total_samples());
  }
}

}  // namespace
