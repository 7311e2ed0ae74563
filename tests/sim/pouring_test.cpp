#include "sim/pouring.hpp"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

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

PandaSimConfig twist_config() {
  PandaSimConfig c;
  c.controller.mode = TaskMode::kTwist;
  return c;
}

TEST(PouringScene, GeneratesTheRequestedParticlesAndMovesServoDampingIntoJoints) {
  PouringSceneConfig c;
  c.num_particles = 7;
  PouringScene ps(c);
  const mjModel* m = ps.scene().model();
  EXPECT_EQ(ps.num_particles(), 7);
  EXPECT_EQ(m->nq, 7 + 7 * 7);  // arm hinges + one free joint per sphere
  EXPECT_EQ(m->opt.integrator, mjINT_IMPLICIT);
  EXPECT_EQ(m->opt.solver, mjSOL_CG);
  EXPECT_NEAR(m->opt.timestep, 0.002, 1e-12);
  // The cup is a child of the hand (rigid), not a free body.
  EXPECT_EQ(m->body_parentid[ps.cup_body()], ps.scene().body_id("hand"));
  const PandaIndices idx = PandaIndices::find(ps.scene());
  EXPECT_EQ(m->actuator_biasprm[idx.actuator[0] * mjNBIAS + 2], -450.0);  // implicit: servo kv kept
  c.joint_damping_servos = true;  // the Euler variant: kv moved into the joint damping
  PouringScene moved(c);
  EXPECT_EQ(moved.scene().model()->actuator_biasprm[idx.actuator[0] * mjNBIAS + 2], 0.0);
  EXPECT_NEAR(moved.scene().model()->dof_damping[idx.dof[0]], 1 + 450, 1e-9);
  EXPECT_NEAR(ps.bowl().half_x, 0.075, 1e-12);
}

TEST(PouringScene, ParticlesStartInTheCupAndTheExpertPoursThemIntoTheBowl) {
  PouringSceneConfig c;
  c.num_particles = 12;
  PouringScene ps(c);
  PandaSim sim(ps.scene(), twist_config());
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

  // Contacts of the arm with the world: none while pouring or holding still; driving the hand down into the
  // table for 4 s meets it (or the bowl on it) and names the pair.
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
  const PouringEpisode pressed = run_pouring_episode(ps, sim, down, epc);
  EXPECT_GT(pressed.arm_world_contact_time, 0.5);
  EXPECT_TRUE(std::regex_match(pressed.first_arm_world_contact, std::regex(".+/(table|bowl_.+|floor)")))
      << pressed.first_arm_world_contact;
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
