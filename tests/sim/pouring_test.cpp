#include "sim/pouring.hpp"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "sim_test_support.hpp"

namespace andp::sim {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(PouringScene, GeneratesTheRequestedParticlesAndItsSimMovesServoDampingIntoJoints) {
  PouringSceneConfig c;
  c.num_particles = 7;
  PouringScene ps(c);
  const mjModel* m = ps.scene().model();
  EXPECT_EQ(ps.num_particles(), 7);
  EXPECT_EQ(m->nq, 7 + 7 * 7);  // arm hinges + one free joint per sphere
  EXPECT_EQ(m->opt.integrator, mjINT_EULER);
  EXPECT_EQ(m->opt.solver, mjSOL_CG);
  EXPECT_NEAR(m->opt.timestep, 0.002, 1e-12);
  // The cup is a child of the hand (rigid), not a free body.
  EXPECT_EQ(m->body_parentid[ps.cup_body()], ps.scene().body_id("hand"));
  const PandaIndices idx = PandaIndices::find(ps.scene());
  const int a = idx.actuator[0];
  EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 2], -450.0);  // the servo's kv, in the actuator
  // Euler needs the servo damping in the joints: a sim without it is refused, one with it moves kv for its
  // lifetime and lifts the force range (the limit is applied in code).
  EXPECT_THROW(PandaSim(ps.scene(), PandaSimConfig{}), std::runtime_error);
  {
    PandaSim sim(ps.scene(), pouring_sim_config());
    EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 2], 0.0);
    EXPECT_NEAR(m->dof_damping[idx.dof[0]], 1 + 450, 1e-9);
    EXPECT_EQ(m->actuator_forcelimited[a], 0);
    // A second sim on the same scene would move nothing: refused.
    EXPECT_THROW(PandaSim(ps.scene(), pouring_sim_config()), std::runtime_error);
  }
  EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 2], -450.0);
  EXPECT_NEAR(m->dof_damping[idx.dof[0]], 1, 1e-9);
  EXPECT_EQ(m->actuator_forcelimited[a], 1);
  EXPECT_NEAR(ps.bowl().half_x, 0.075, 1e-12);
}

TEST(PouringScene, ParticlesStartInTheCupAndTheExpertPoursThemIntoTheBowl) {
  PouringSceneConfig c;
  c.num_particles = 12;
  PouringScene ps(c);
  PandaSim sim(ps.scene(), pouring_sim_config());
  sim.reset(kStartPose);
  ps.place_particles_in_cup(sim.mutable_data());
  EXPECT_EQ(ps.count_in_cup(sim.data()), 12);
  EXPECT_EQ(ps.count_in_bowl(sim.data()), 0);

  PouringExpertConfig ec;
  PouringEpisodeConfig epc;
  epc.start = kStartPose;
  epc.duration = expert_duration(ec) + 1.0;
  sim.reset(kStartPose);
  const PosePolicy expert = make_expert_policy(ec, sim.tcp_position(), sim.tcp_rotation());
  const PouringEpisode ep = run_pouring_episode(ps, sim, expert, epc);
  EXPECT_TRUE(ep.finite);
  EXPECT_LT((ep.final_position - ec.pour_position).norm(), 0.005);
  const Eigen::AngleAxisd err(pour_orientation(ec.pour_tilt).transpose() * ep.final_rotation);
  EXPECT_LT(std::abs(err.angle()), 0.03);
  // The bowl sits under the expert's pour point: all spheres land in it (measured 12/12).
  EXPECT_GE(ep.in_bowl, 11) << "in cup " << ep.in_cup;
  EXPECT_EQ(ep.trajectory.size(), static_cast<int>(std::lround(epc.duration / 0.01)) + 1);

  // Holding still: nothing leaves the cup.
  const PosePolicy hold = [](int, double, const Eigen::Vector3d&, const Eigen::Matrix3d&) {
    return Vector6d::Zero().eval();
  };
  epc.duration = 1.0;
  const PouringEpisode still = run_pouring_episode(ps, sim, hold, epc);
  EXPECT_EQ(still.in_cup, 12);
  EXPECT_EQ(still.in_bowl, 0);

  // Tracking: the expert's twists are followed closely and never slowed by the speed limits, standing still
  // is followed exactly, and a command 3x beyond the linear speed limit is slowed to a third.
  // Measured: expert 0.32 mm/s and 0.001 rad/s RMS; standing still 0.03 mm/s and 6e-5 rad/s at most.
  EXPECT_LT(ep.tracking_linear_rms, 0.002);
  EXPECT_LT(ep.tracking_angular_rms, 0.01);
  EXPECT_EQ(ep.min_slowdown, 1.0);
  EXPECT_LT(still.tracking_linear_max, 0.001);
  EXPECT_LT(still.tracking_angular_max, 0.001);
  for (const PouringEpisode* e : {&ep, &still}) {
    EXPECT_GT(e->min_joint_limit_margin, 0.0);
    EXPECT_GE(e->min_joint_limit_joint, 0);
    EXPECT_LT(e->min_joint_limit_joint, kPandaDof);
  }
  const double too_fast = 3 * sim.config().controller.max_linear_speed;
  const PosePolicy rush = [too_fast](int, double, const Eigen::Vector3d&, const Eigen::Matrix3d&) {
    Vector6d t = Vector6d::Zero();
    t[2] = -too_fast;
    return t;
  };
  epc.duration = 0.2;
  const PouringEpisode rushed = run_pouring_episode(ps, sim, rush, epc);
  EXPECT_NEAR(rushed.min_slowdown, 1.0 / 3.0, 1e-12);

  // Contacts of the arm with the world: none while pouring or holding still. Driving the hand down for 4 s
  // meets the table or the bowl on it, which names the pair; with the keep-out boxes of the pouring config
  // (the table and the bowl's walls) it meets neither.
  for (const PouringEpisode* e : {&ep, &still}) {
    EXPECT_EQ(e->arm_world_contact_time, 0.0);
    EXPECT_EQ(e->first_arm_world_contact, "");
  }
  const PosePolicy down = [](int, double, const Eigen::Vector3d&, const Eigen::Matrix3d&) {
    Vector6d t = Vector6d::Zero();
    t[2] = -0.2;
    return t;
  };
  epc.duration = 4.0;
  const PouringEpisode kept = run_pouring_episode(ps, sim, down, epc);
  EXPECT_EQ(kept.arm_world_contact_time, 0.0) << kept.first_arm_world_contact;
  PandaSimConfig bare_config = pouring_sim_config();
  bare_config.controller.keep_out.clear();
  PouringScene bare_scene(c);  // one PandaSim per scene
  PandaSim bare(bare_scene.scene(), bare_config);
  const PouringEpisode pressed = run_pouring_episode(bare_scene, bare, down, epc);
  EXPECT_GT(pressed.arm_world_contact_time, 0.5);
  EXPECT_TRUE(std::regex_match(pressed.first_arm_world_contact, std::regex(".+/(table|bowl_.+|floor)")))
      << pressed.first_arm_world_contact;
}

// Euler with the servos' kv in the joint damping and the torque limit applied in code is the same servo as
// the implicit integrator's actuator (kv and the force range in the actuator): the same joint path for a
// pour, and for a twist step that drives the wrist into its 12 Nm limit (kv qdot alone would be 400 Nm).
TEST(PouringScene, EulerWithServoDampingInTheJointsMovesTheArmAsTheImplicitIntegratorDoes) {
  test::TempDir dir;
  std::filesystem::copy_file(test::model_path("panda.xml"), dir.path / "panda.xml");
  std::string text = read(test::model_path("pouring_scene.xml"));
  const std::string euler = "integrator=\"Euler\"";
  ASSERT_NE(text.find(euler), std::string::npos);
  text.replace(text.find(euler), euler.size(), "integrator=\"implicit\"");
  PouringSceneConfig c;
  c.num_particles = 1;
  PouringScene ps_euler(c);
  c.template_path = dir.write("implicit.xml", text);
  PouringScene ps_implicit(c);
  PandaSim euler_sim(ps_euler.scene(), pouring_sim_config());
  PandaSimConfig implicit_config = pouring_sim_config();
  implicit_config.servo_damping_in_joints = false;
  PandaSim implicit_sim(ps_implicit.scene(), implicit_config);

  const PouringExpertConfig ec;
  PouringEpisodeConfig epc;
  epc.duration = expert_duration(ec);
  std::vector<PouringEpisode> eps;
  for (PouringScene* ps : {&ps_euler, &ps_implicit}) {
    PandaSim& sim = ps == &ps_euler ? euler_sim : implicit_sim;
    sim.reset(kStartPose);
    eps.push_back(
        run_pouring_episode(*ps, sim, make_expert_policy(ec, sim.tcp_position(), sim.tcp_rotation()), epc));
  }
  ASSERT_EQ(eps[0].trajectory.size(), eps[1].trajectory.size());
  double max_gap = 0;
  for (int k = 0; k < eps[0].trajectory.size(); ++k)
    max_gap = std::max(max_gap, (eps[0].trajectory.position[k] - eps[1].trajectory.position[k]).norm());
  EXPECT_LT(max_gap, 1e-5) << max_gap;          // m (measured 2e-7)
  EXPECT_LT(eps[0].tracking_linear_rms, 2e-3);  // m/s

  // A twist step about z: the wrist servo saturates at once (forcerange 12 Nm).
  const PandaIndices& idx = euler_sim.indices();
  Vector6d spin = Vector6d::Zero();
  spin[5] = 2.0;
  std::vector<Vector7d> q[2];
  bool saturated = false;
  for (int s = 0; s < 2; ++s) {
    PandaSim& sim = s == 0 ? euler_sim : implicit_sim;
    sim.reset(kStartPose);
    for (int k = 0; k < 40; ++k) {
      sim.control_step(spin);
      q[s].push_back(sim.joint_positions());
      if (s == 1) saturated |= std::abs(sim.data()->actuator_force[idx.actuator[6]]) >= 12 - 1e-9;
    }
  }
  EXPECT_TRUE(saturated) << "the step should drive the wrist servo into its torque limit";
  double max_q_gap = 0;
  for (size_t k = 0; k < q[0].size(); ++k)
    max_q_gap = std::max(max_q_gap, (q[0][k] - q[1][k]).cwiseAbs().maxCoeff());
  EXPECT_LT(max_q_gap, 1e-5) << max_q_gap;  // rad (measured 9e-8; 0.09 without the limit in code)
}

// The hand pressed down onto the table: without the joint targets' anti-windup the blocked joints keep
// integrating their targets, and on release the stored lead throws the arm; with it each target stays within
// torque_limit / kp of its joint (the lead of the full torque) and the release is calm.
TEST(PouringScene, JointReferenceAntiWindupBoundsTheTargetsLeadWhileAContactBlocksTheArm) {
  PouringSceneConfig c;
  c.num_particles = 1;
  PouringScene ps(c);
  double lead[2] = {0, 0}, release_speed[2] = {0, 0};
  bool contact[2] = {false, false};
  for (const bool anti_windup : {false, true}) {
    PandaSimConfig config = pouring_sim_config();
    config.joint_reference_anti_windup = anti_windup;
    config.controller.keep_out.clear();  // the test needs the hand pressed on the table
    PandaSim sim(ps.scene(), config);
    const PandaIndices& idx = sim.indices();
    sim.reset(kStartPose);
    Vector6d down = Vector6d::Zero();
    down[2] = -0.25;
    for (int k = 0; k < 300; ++k) {  // 3 s: 0.75 m down from 0.52 m, so the hand meets the table
      sim.control_step(down);
      contact[anti_windup] |= sim.data()->ncon > 0 && sim.tcp_position().z() < 0.3;
    }
    lead[anti_windup] = (sim.joint_reference() - sim.joint_positions()).cwiseAbs().maxCoeff();
    if (anti_windup) {
      for (int i = 0; i < kPandaDof; ++i) {
        const int a = idx.actuator[i];
        const double bound =
            sim.model()->actuator_forcerange[2 * a + 1] / sim.model()->actuator_gainprm[a * mjNGAIN];
        EXPECT_LE(std::abs(sim.joint_reference()[i] - sim.joint_positions()[i]),
                  bound + 1e-4)  // the joint moves on after the last clamp
            << "joint " << i + 1;
      }
    }
    // The contact lets go (contacts off), holding still: what the servos do with the lead they stored.
    mjModel* m = ps.scene().model();
    m->opt.disableflags |= mjDSBL_CONTACT;
    for (int k = 0; k < 50; ++k) {
      sim.control_step(Vector6d::Zero());
      release_speed[anti_windup] =
          std::max(release_speed[anti_windup], sim.joint_velocities().cwiseAbs().maxCoeff());
    }
    m->opt.disableflags &= ~mjDSBL_CONTACT;
  }
  EXPECT_TRUE(contact[0] && contact[1]);
  EXPECT_GT(lead[0], 5 * lead[1]) << lead[0] << " vs " << lead[1];  // measured 1.1 vs 0.024 rad
  // measured 4.3 vs 0.49 rad/s
  EXPECT_GT(release_speed[0], 3 * release_speed[1]) << release_speed[0] << " vs " << release_speed[1];
}

TEST(PouringScene, BadTemplatesAreReportedWithTheFileName) {
  PouringSceneConfig c;
  c.template_path = "/nonexistent/pouring_scene.xml";
  try {
    PouringScene ps(c);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/pouring_scene.xml"), std::string::npos) << e.what();
  }
  const std::string good = read(test::model_path("pouring_scene.xml"));
  test::TempDir dir;
  std::filesystem::copy_file(test::model_path("panda.xml"), dir.path / "panda.xml");
  {
    std::string t = good;
    t.replace(t.find("<!-- particles -->"), 18, "");
    c.template_path = dir.write("no_marker.xml", t);
    try {
      PouringScene ps(c);
      FAIL() << "no throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("no_marker.xml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("particles"), std::string::npos) << e.what();
    }
  }
  {
    std::string t = good;
    t.replace(t.rfind("file=\"panda.xml\""), 16, "file=\"missing_panda.xml\"");
    c.template_path = dir.write("no_panda.xml", t);
    try {
      PouringScene ps(c);
      FAIL() << "no throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("missing_panda.xml"), std::string::npos) << e.what();
    }
  }
  {
    std::string t = good;
    t.replace(t.find("</worldbody>"), 12, "</worldbodyx>");
    c.template_path = dir.write("bad_value.xml", t);
    try {
      PouringScene ps(c);
      FAIL() << "no throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad_value.xml"), std::string::npos) << e.what();
    }
  }
  c.template_path = test::model_path("pouring_scene.xml");
  c.num_particles = 0;
  EXPECT_THROW(PouringScene ps(c), std::runtime_error);
}

}  // namespace
}  // namespace andp::sim
