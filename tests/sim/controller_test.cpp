// Task-space control on the simulated Panda: tracking, push recovery, determinism, limits.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "sim/panda_sim.hpp"
#include "sim/perturbation.hpp"
#include "sim/pouring.hpp"
#include "sim/scene.hpp"
#include "sim_test_support.hpp"

namespace andp::sim {
namespace {

using test::model_path;

struct CircleResult {
  double rms_to_circle = 0;          // m, achieved TCP vs the analytic circle
  double rms_to_reference = 0;       // m, achieved TCP vs the controller's integrated reference
  double max_orientation_error = 0;  // rad
};

// A 0.1 m radius horizontal circle at 0.16 m/s from the start pose (centre 0.1 m toward the robot), one
// full turn (~3.9 s) plus 1 s. (A vertical circle of that size reaches the top of the workspace.)
CircleResult track_circle(const PandaSimConfig& config) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene, config);
  const double r = 0.1, speed = 0.16, w = speed / r, dt = config.control_dt;
  const Eigen::Vector3d p0 = sim.tcp_position();
  const Eigen::Matrix3d R0 = sim.tcp_rotation();
  const int steps = static_cast<int>((2 * kPi / w + 1.0) / dt);
  double sum_c = 0, sum_r = 0, max_rot = 0;
  for (int k = 0; k < steps; ++k) {
    sim.observe();
    const double t = sim.time();
    const Eigen::Vector3d desired = p0 + r * Eigen::Vector3d(std::cos(w * t) - 1, std::sin(w * t), 0);
    const Eigen::Vector3d p = sim.tcp_position();
    sum_c += (p - desired).squaredNorm();
    sum_r += (p - sim.controller().reference_position()).squaredNorm();
    max_rot = std::max(max_rot, Eigen::AngleAxisd(sim.tcp_rotation() * R0.transpose()).angle());
    // The velocity averaged over the coming hold interval (midpoint), so the held command integrates to
    // the circle.
    const double tm = t + dt / 2;
    sim.control_step_linear(Eigen::Vector3d(-r * w * std::sin(w * tm), r * w * std::cos(w * tm), 0));
  }
  return {std::sqrt(sum_c / steps), std::sqrt(sum_r / steps), max_rot};
}

TEST(TaskSpaceController, TracksCircleAt16cmPerSecond) {
  const CircleResult res = track_circle(PandaSimConfig{});
  std::printf(
      "circle 0.16 m/s, 100 Hz control: RMS to circle %.3f mm, to reference %.3f mm, max rot %.4f deg\n",
      1e3 * res.rms_to_circle, 1e3 * res.rms_to_reference, res.max_orientation_error * 180 / kPi);
  EXPECT_LT(res.rms_to_circle, 2e-3);
  EXPECT_LT(res.rms_to_reference, 2e-3);
  EXPECT_LT(res.max_orientation_error, 0.5 * kPi / 180);
}

TEST(TaskSpaceController, FullTwistModeTracksCircleAndRotation) {
  Scene scene(model_path("panda.xml"));
  PandaSimConfig cfg;
  cfg.controller.mode = TaskMode::kTwist;
  PandaSim sim(scene, cfg);
  const Eigen::Matrix3d R0 = sim.tcp_rotation();
  const Eigen::Vector3d p0 = sim.tcp_position();
  // 0.3 rad/s about world z for 1 s, with 0.05 m/s along x.
  Vector6d twist;
  twist << 0.05, 0, 0, 0, 0, 0.3;
  for (int k = 0; k < 100; ++k) sim.control_step(twist);
  twist.setZero();
  for (int k = 0; k < 50; ++k) sim.control_step(twist);
  sim.observe();
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R0;
  EXPECT_LT(Eigen::AngleAxisd(sim.tcp_rotation() * expected.transpose()).angle(), 2e-3);
  EXPECT_LT((sim.tcp_position() - (p0 + Eigen::Vector3d(0.05, 0, 0))).norm(), 2e-3);
}

TEST(TaskSpaceController, PushDisplacesAndControllerRecovers) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  PerturbationConfig pc;
  pc.pushes = {
      Push{0.5, 0.7, Eigen::Vector3d(-50, -100, -80), Eigen::Vector3d::Zero()}};  // the paper's first
  Perturbation perturbation(pc);
  sim.set_perturbation(&perturbation);
  const Eigen::Vector3d p0 = sim.tcp_position();
  double max_disp = 0, disp_after = 0;
  while (sim.time() < 0.7 + 2.0 - 1e-9) {
    sim.control_step_linear(Eigen::Vector3d::Zero());
    sim.observe();
    max_disp = std::max(max_disp, (sim.tcp_position() - p0).norm());
  }
  disp_after = (sim.tcp_position() - p0).norm();
  std::printf("push [-50,-100,-80] N for 0.2 s: max displacement %.1f mm, 2 s after %.3f mm\n",
              1e3 * max_disp, 1e3 * disp_after);
  EXPECT_GT(max_disp, 0.01);
  EXPECT_LT(disp_after, 2e-3);
}

TEST(TaskSpaceController, RunsAreBitIdentical) {
  auto run = [] {
    Scene scene(model_path("panda.xml"));
    PandaSim sim(scene);
    PerturbationConfig pc;
    pc.pushes = paper_pushes(0.0);
    Perturbation perturbation(pc);
    sim.set_perturbation(&perturbation);
    std::vector<double> trace;
    for (int k = 0; k < 300; ++k) {
      sim.control_step_linear(Eigen::Vector3d(0.05 * std::sin(0.01 * k), 0.03, -0.02));
      for (int i = 0; i < sim.model()->nq; ++i) trace.push_back(sim.data()->qpos[i]);
      for (int i = 0; i < sim.model()->nv; ++i) trace.push_back(sim.data()->qvel[i]);
    }
    return trace;
  };
  const std::vector<double> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(TaskSpaceController, ResetRestoresTheSameRun) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  auto run = [&] {
    sim.reset();
    for (int k = 0; k < 100; ++k) sim.control_step_linear(Eigen::Vector3d(0.1, -0.05, 0.02));
    return sim.joint_positions();
  };
  const Vector7d a = run(), b = run();
  EXPECT_EQ(a, b);
}

TEST(TaskSpaceController, RespectsJointVelocityLimits) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  // A huge command is clamped: no joint faster than its limit (plus servo transient margin).
  for (int k = 0; k < 50; ++k) {
    sim.control_step_linear(Eigen::Vector3d(5.0, 5.0, 5.0));
    const Vector7d& qd = sim.controller().last_joint_velocity();
    for (int i = 0; i < kPandaDof; ++i) EXPECT_LE(std::abs(qd[i]), kVelocityLimits[i] + 1e-12);
  }
}

// A twist beyond the Cartesian limits is slowed down as a whole: the reference moves along the commanded
// direction, linear and angular parts in the commanded ratio (here the angular part is 4x too fast).
TEST(TaskSpaceController, ScalesATooFastTwistAsAWhole) {
  Scene scene(model_path("panda.xml"));
  PandaSimConfig config;
  config.controller.mode = TaskMode::kTwist;
  PandaSim sim(scene, config);
  const double w_max = config.controller.max_angular_speed, dt = config.control_dt;
  Vector6d twist;
  twist << 0.05, 0.0, 0.0, 0.0, 0.0, 4 * w_max;
  const Eigen::Vector3d p0 = sim.controller().reference_position();
  const Eigen::Matrix3d R0 = sim.controller().reference_orientation();
  sim.control_step(twist);
  const Eigen::Vector3d dp = sim.controller().reference_position() - p0;
  const Eigen::AngleAxisd turn(sim.controller().reference_orientation() * R0.transpose());
  EXPECT_NEAR(turn.angle(), w_max * dt, 1e-9);  // the angular part at its limit
  EXPECT_NEAR(turn.axis().z(), 1.0, 1e-9);
  EXPECT_NEAR(dp.x(), 0.05 / 4 * dt, 1e-12);  // the linear part slowed by the same factor
  EXPECT_NEAR(dp.tail<2>().norm(), 0.0, 1e-12);
}

// Drive far out of the workspace for 3 s (position mode), and spin the hand far faster than it can turn
// (twist mode): the joints brake before their limits and stop inside them, and so do the servo targets.
// Measured before the braking bound: joints 0.028 rad (position drive: 0.004 rad) past the hard limit.
TEST(TaskSpaceController, StaysInsideJointLimits) {
  Scene scene(model_path("panda.xml"));
  for (const TaskMode mode : {TaskMode::kPosition, TaskMode::kTwist}) {
    PandaSimConfig config;
    config.controller.mode = mode;
    PandaSim sim(scene, config);
    Vector6d twist;
    if (mode == TaskMode::kPosition)
      twist << 0.5, 0, 0.5, 0, 0, 0;
    else
      twist << 0, 0, 0, 0, 0, 6.0;  // about the vertical: joint 7 runs into its limit at full speed
    const double margin = config.controller.joint_limit_margin;
    for (int k = 0; k < 300; ++k) {
      sim.control_step(twist);
      const Vector7d q = sim.joint_positions();
      for (int i = 0; i < kPandaDof; ++i) {
        const int j = sim.indices().joint[i];
        const double lo = sim.model()->jnt_range[2 * j], hi = sim.model()->jnt_range[2 * j + 1];
        ASSERT_GE(q[i], lo - 1e-3) << "joint " << i + 1 << " step " << k << " mode " << enum_name(mode);
        ASSERT_LE(q[i], hi + 1e-3) << "joint " << i + 1 << " step " << k << " mode " << enum_name(mode);
        ASSERT_GE(sim.joint_reference()[i], lo + margin - 1e-12) << "joint " << i + 1;
        ASSERT_LE(sim.joint_reference()[i], hi - margin + 1e-12) << "joint " << i + 1;
      }
    }
  }
}

TEST(TaskSpaceController, NanCommandHoldsPosition) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const Eigen::Vector3d p0 = sim.tcp_position();
  for (int k = 0; k < 50; ++k) sim.control_step_linear(Eigen::Vector3d(std::nan(""), 0, 0));
  sim.observe();
  EXPECT_TRUE(sim.tcp_position().allFinite());
  EXPECT_LT((sim.tcp_position() - p0).norm(), 1e-3);
}

TEST(TaskSpaceController, GravityCompensationHoldsStill) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const Eigen::Vector3d p0 = sim.tcp_position();
  for (int k = 0; k < 100; ++k) sim.control_step_linear(Eigen::Vector3d::Zero());
  sim.observe();
  EXPECT_LT((sim.tcp_position() - p0).norm(), 1e-5);
}

TEST(TaskSpaceController, TurnsBackToAGivenOrientationReference) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const Eigen::Matrix3d R_nominal = sim.tcp_rotation();  // the start pose's hand orientation
  JointArray q = kStartPose;
  const double jitter[7] = {0.05, -0.04, 0.06, 0.03, -0.05, 0.04, -0.06};
  for (int j = 0; j < 7; ++j) q[j] += jitter[j];
  sim.reset(q);
  sim.observe();
  const double before = Eigen::AngleAxisd(sim.tcp_rotation() * R_nominal.transpose()).angle();
  sim.set_orientation_reference(R_nominal);
  const Eigen::Vector3d p0 = sim.tcp_position();
  for (int k = 0; k < 200; ++k) {
    sim.observe();
    sim.control_step_linear(Eigen::Vector3d::Zero());
  }
  sim.observe();
  const double after = Eigen::AngleAxisd(sim.tcp_rotation() * R_nominal.transpose()).angle();
  EXPECT_GT(before, 0.05);  // the jitter turned the hand by several degrees
  EXPECT_LT(after, 1e-3);
  EXPECT_LT((sim.tcp_position() - p0).norm(), 2e-3);  // the position is held meanwhile
  EXPECT_THROW(sim.set_orientation_reference(2.0 * R_nominal), std::invalid_argument);
  EXPECT_THROW(sim.set_orientation_reference(-R_nominal), std::invalid_argument);
}

TEST(TaskSpaceController, AStaleLeadIsReleased) {
  // Reach out past the workspace: the arm stops near a singularity and the reference runs ahead of it; the
  // lead may stay for lead_release_time, then the reference is put back within max_position_error.
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const auto& cfg = sim.controller().config();
  double lead_at_1s = 0, lead_at_end = 0;
  const int steps = static_cast<int>((1.0 + cfg.lead_release_time + 1.0) / sim.config().control_dt);
  for (int k = 0; k < steps; ++k) {
    sim.observe();
    const double lead = (sim.controller().reference_position() - sim.tcp_position()).norm();
    if (k == static_cast<int>(1.0 / sim.config().control_dt)) lead_at_1s = lead;
    lead_at_end = lead;
    sim.control_step_linear(Eigen::Vector3d(0.25, 0.0, 0.1));
  }
  EXPECT_GT(lead_at_1s, cfg.max_position_error);          // frozen ahead while the lead is fresh
  EXPECT_LE(lead_at_end, cfg.max_position_error + 1e-6);  // released after lead_release_time
}

TEST(TaskSpaceController, AReferenceHeldAtTheWorkspaceBoundaryTurnsTowardTheFeasiblePartOfTheCommand) {
  // Reach out past the workspace until the arm stands at its boundary with the reference held ahead, then
  // command the same outward motion plus a sideways part the arm can follow. A held reference whose lead sits
  // just inside max_position_error used to stay frozen: its sideways offset cancelled the sideways command
  // and the arm stood still. On the leash it turns toward the command and the arm moves sideways.
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const double dt = sim.config().control_dt;
  const Eigen::Vector3d outward(0.25, 0.0, 0.1), sideways(0.0, 0.05, 0.0);
  for (int k = 0; k < static_cast<int>(3.0 / dt); ++k) {
    sim.observe();
    sim.control_step_linear(outward);
  }
  sim.observe();
  const double y0 = sim.tcp_position().y();
  const int steps = static_cast<int>(6.0 / dt);
  double y_half = 0;
  for (int k = 0; k < steps; ++k) {
    sim.observe();
    if (k == steps / 2) y_half = sim.tcp_position().y();
    sim.control_step_linear(outward + sideways);
  }
  sim.observe();
  const double y_end = sim.tcp_position().y();
  // The sideways path curves down the boundary, so the arm slows; it still moves. Measured over the last 3 s:
  // 34 mm on the leash; 2 mm with the frozen lead (it stood still after 2.5 s).
  EXPECT_GT(y_half - y0, 0.05);
  EXPECT_GT(y_end - y_half, 0.02);
  EXPECT_LE((sim.controller().reference_position() - sim.tcp_position()).norm(),
            sim.controller().config().max_position_error + 1e-6);
}

// Whether any arm geom touches geom `box` (the arm: bodies below joint 1's body).
bool arm_touches(const mjModel* m, const mjData* d, int box, int first_arm_body) {
  auto on_arm = [&](int g) {
    int b = m->geom_bodyid[g];
    while (b > 0 && b != first_arm_body) b = m->body_parentid[b];
    return b == first_arm_body;
  };
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if ((con.geom1 == box && on_arm(con.geom2)) || (con.geom2 == box && on_arm(con.geom1))) return true;
  }
  return false;
}

TEST(TaskSpaceController, AKeepOutBoxHoldsTheArmAboveTheTableAndLetsItSlideAlong) {
  // Press the hand down onto the pouring table, then down and sideways. Without the keep-out box the hand
  // lands on the table; with it the arm's geoms stop a clearance above and the sideways part still moves.
  for (const bool keep_out : {false, true}) {
    PouringSceneConfig sc;
    sc.num_particles = 1;
    PouringScene ps(sc);
    PandaSimConfig cfg = pouring_sim_config();
    if (!keep_out) cfg.controller.keep_out.clear();
    PandaSim sim(ps.scene(), cfg);
    const mjModel* m = ps.scene().model();
    const int table = ps.scene().geom_id("table");
    const int first_arm_body = m->jnt_bodyid[PandaIndices::find(ps.scene()).joint[0]];
    sim.reset(kStartPose);
    const double dt = sim.config().control_dt;
    // First to a point over the table, clear of the bowl (y 0.075-0.245 m).
    const Eigen::Vector3d over_table(0.45, -0.08, 0.4);
    for (int k = 0; k < static_cast<int>(2.0 / dt); ++k) {
      sim.observe();
      sim.control_step_linear(2.0 * (over_table - sim.tcp_position()));
    }
    Vector6d down = Vector6d::Zero(), slide = Vector6d::Zero();
    down[2] = -0.25;  // 0.75 m down in 3 s: the hand meets the table top (z 0.2 m)
    slide[0] = 0.05;
    slide[2] = -0.1;
    bool touched = false;
    double min_distance = 1;
    auto run = [&](const Vector6d& twist, double seconds) {
      for (int k = 0; k < static_cast<int>(seconds / dt); ++k) {
        sim.observe();
        sim.control_step(twist);
        touched |= arm_touches(m, sim.data(), table, first_arm_body);
        min_distance = std::min(min_distance, sim.controller().last_keep_out_distance());
      }
      sim.observe();
    };
    run(down, 3.0);
    const double x0 = sim.tcp_position().x(), z0 = sim.tcp_position().z();
    // The blocked part of the command holds the reference back (anti-windup) until the leash lets it go
    // after lead_release_time (2 s); then the reference leads along the table.
    run(slide, 5.0);
    if (!keep_out) {
      EXPECT_TRUE(touched) << "the test's motion must reach the table";
      EXPECT_TRUE(std::isinf(sim.controller().last_keep_out_distance()));
      continue;
    }
    EXPECT_FALSE(touched);
    // Measured: the closest point 10.0 mm from the table (the clearance), 0.17 m slid, 2 mm lower.
    EXPECT_GT(min_distance, 0.008) << "the clearance is 10 mm";
    EXPECT_GT(sim.controller().last_keep_out_active(), 0);
    EXPECT_GT(sim.tcp_position().x() - x0, 0.03);  // slides along the table
    EXPECT_GT(sim.tcp_position().z(), z0 - 0.01);  // and goes no lower
  }
}

TEST(TaskSpaceController, RejectsBadConfig) {
  Scene scene(model_path("panda.xml"));
  PandaSimConfig cfg;
  cfg.control_dt = 0.0105;  // not a multiple of 1 ms
  EXPECT_THROW(PandaSim(scene, cfg), std::runtime_error);
  cfg = PandaSimConfig{};
  cfg.controller.damping = std::nan("");
  EXPECT_THROW(PandaSim(scene, cfg), std::runtime_error);
  cfg = PandaSimConfig{};
  cfg.controller.velocity_limits[3] = 0;
  EXPECT_THROW(PandaSim(scene, cfg), std::runtime_error);
  EXPECT_NE(describe(PandaSimConfig{}).find("controller.position_gain=5"), std::string::npos);
  PouringSceneConfig sc;
  sc.num_particles = 1;
  PouringScene ps(sc);
  // Missing, a plane, a moving body's box, listed twice.
  const std::vector<std::vector<std::string>> bad = {
      {"no_such_geom"}, {"floor"}, {"hand_c"}, {"table", "bowl_base", "table"}};
  for (const std::vector<std::string>& geoms : bad) {
    cfg = pouring_sim_config();
    cfg.controller.keep_out.clear();
    for (const std::string& g : geoms) cfg.controller.keep_out.push_back({g});
    EXPECT_THROW(PandaSim(ps.scene(), cfg), std::runtime_error) << geoms.front();
  }
  cfg = pouring_sim_config();
  cfg.controller.keep_out = {{"table"}, {"bowl_base"}, {"bowl_wall_px"}};  // static bodies, any of them
  EXPECT_NO_THROW(PandaSim(ps.scene(), cfg));
  cfg = pouring_sim_config();
  cfg.controller.keep_out[0].influence = cfg.controller.keep_out[0].clearance;
  EXPECT_THROW(PandaSim(ps.scene(), cfg), std::runtime_error);
}

TEST(Perturbation, PushActsOnlyInsideItsWindow) {
  Scene scene(model_path("panda.xml"));
  PerturbationConfig pc;
  pc.pushes = paper_pushes(0.0);
  Perturbation p(pc);
  const int hand = scene.body_id("hand");
  p.apply(scene.model(), scene.data(), hand, 0.1);
  EXPECT_EQ(scene.data()->xfrc_applied[6 * hand + 1], -100);
  p.apply(scene.model(), scene.data(), hand, 0.2);  // end is exclusive
  EXPECT_EQ(scene.data()->xfrc_applied[6 * hand + 1], 0);
  p.apply(scene.model(), scene.data(), hand, 4.1);
  EXPECT_EQ(scene.data()->xfrc_applied[6 * hand + 2], 100);
  pc.pushes = {Push{1.0, 0.5, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  EXPECT_THROW(Perturbation{pc}, std::runtime_error);
  pc.pushes.clear();
  pc.position_noise_std = -1;
  EXPECT_THROW(Perturbation{pc}, std::runtime_error);
}

TEST(Perturbation, NoiseIsReproducibleForASeedAndHasTheRequestedStd) {
  PerturbationConfig pc;
  pc.position_noise_std = 0.01;
  pc.seed = 42;
  Perturbation a(pc), b(pc);
  const Eigen::Vector3d p(0.5, 0, 0.5);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  std::vector<Eigen::Vector3d> first;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d x = a.observe_position(p), y = b.observe_position(p);
    ASSERT_EQ(x, y);
    if (k < 5) first.push_back(x);
    sum += x.x() - p.x();
    sum2 += (x.x() - p.x()) * (x.x() - p.x());
  }
  EXPECT_NEAR(sum / n, 0.0, 5e-4);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 3e-4);
  a.reseed();
  for (int k = 0; k < 5; ++k) EXPECT_EQ(a.observe_position(p), first[k]);
  pc.seed = 43;
  Perturbation c(pc);
  EXPECT_NE(c.observe_position(p), first[0]);
}

}  // namespace
}  // namespace andp::sim
