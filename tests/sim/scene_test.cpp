// Scene loading, error handling and the Panda model's kinematics against the modified-DH formula.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "sim/panda.hpp"
#include "sim/scene.hpp"
#include "sim_test_support.hpp"

namespace andp::sim {
namespace {

using test::model_path;
using test::TempDir;

// Franka modified DH (Craig): T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i); then the flange
// (d = 0.107), the hand (RotZ(-pi/4)) and the TCP 0.1034 m along the hand's z.
Eigen::Isometry3d dh_tcp(const Vector7d& q) {
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    T = T * Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX()) * Eigen::Translation3d(a[i], 0, 0) *
        Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d[i]);
  }
  T = T * Eigen::Translation3d(0, 0, 0.107) * Eigen::AngleAxisd(-kPi / 4, Eigen::Vector3d::UnitZ()) *
      Eigen::Translation3d(0, 0, 0.1034);
  return T;
}

TEST(Scene, LoadsPandaWithSevenActuatedJoints) {
  Scene scene(model_path("panda.xml"));
  EXPECT_EQ(scene.model()->nq, 7);
  EXPECT_EQ(scene.model()->nu, 7);
  EXPECT_EQ(scene.model()->opt.integrator, mjINT_IMPLICIT);
  const PandaIndices idx = PandaIndices::find(scene);
  EXPECT_GE(idx.tcp_site, 0);
  EXPECT_GE(scene.camera_id("hand_cam"), 0);
  // Torque limits are the actuators' force ranges.
  for (int i = 0; i < kPandaDof; ++i) {
    EXPECT_TRUE(scene.model()->actuator_forcelimited[idx.actuator[i]]);
    EXPECT_DOUBLE_EQ(scene.model()->actuator_forcerange[2 * idx.actuator[i] + 1], kTorqueLimits[i]);
    EXPECT_DOUBLE_EQ(scene.model()->dof_armature[idx.dof[i]], 0.1);
  }
  // The velocity limits are recorded in the model as custom numeric data.
  const int n = mj_name2id(scene.model(), mjOBJ_NUMERIC, "panda_velocity_limits");
  ASSERT_GE(n, 0);
  ASSERT_EQ(scene.model()->numeric_size[n], 7);
  for (int i = 0; i < 7; ++i)
    EXPECT_DOUBLE_EQ(scene.model()->numeric_data[scene.model()->numeric_adr[n] + i], kVelocityLimits[i]);
}

TEST(Scene, ForwardKinematicsMatchesModifiedDh) {
  Scene scene(model_path("panda.xml"));
  const PandaIndices idx = PandaIndices::find(scene);
  mjModel* m = scene.model();
  mjData* d = scene.data();
  std::vector<Vector7d> qs;
  qs.push_back(to_vector(kReadyPose));
  qs.push_back(to_vector(kStartPose));
  qs.push_back(Vector7d::Zero());
  Vector7d q;
  q << 0.3, -0.5, 0.7, -1.9, 0.4, 1.2, -0.8;
  qs.push_back(q);
  q << -1.2, 0.9, -1.5, -0.3, 2.0, 3.0, 2.5;
  qs.push_back(q);
  q << 2.5, 1.5, 2.0, -2.9, -2.5, 0.1, -2.0;
  qs.push_back(q);
  for (const Vector7d& qi : qs) {
    for (int i = 0; i < 7; ++i) d->qpos[idx.qpos[i]] = qi[i];
    mj_kinematics(m, d);
    const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * idx.tcp_site);
    const Eigen::Matrix3d R =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * idx.tcp_site);
    const Eigen::Isometry3d T = dh_tcp(qi);
    EXPECT_LT((p - T.translation()).norm(), 1e-6) << "q = " << qi.transpose();
    EXPECT_LT((R - T.rotation()).norm(), 1e-6) << "q = " << qi.transpose();
  }
  // The published ready-pose TCP.
  for (int i = 0; i < 7; ++i) d->qpos[idx.qpos[i]] = kReadyPose[i];
  mj_kinematics(m, d);
  EXPECT_NEAR(d->site_xpos[3 * idx.tcp_site + 0], 0.30689, 1e-5);
  EXPECT_NEAR(d->site_xpos[3 * idx.tcp_site + 1], 0.0, 1e-9);
  EXPECT_NEAR(d->site_xpos[3 * idx.tcp_site + 2], 0.48688, 1e-5);
}

TEST(Scene, StartPosePutsTcpAtPaperPositionPointingDown) {
  Scene scene(model_path("panda.xml"));
  const PandaIndices idx = PandaIndices::find(scene);
  for (int i = 0; i < 7; ++i) scene.data()->qpos[idx.qpos[i]] = kStartPose[i];
  mj_forward(scene.model(), scene.data());
  const double* p = scene.data()->site_xpos + 3 * idx.tcp_site;
  EXPECT_NEAR(p[0], 0.5545, 1e-3);
  EXPECT_NEAR(p[1], 0.0, 1e-9);
  EXPECT_NEAR(p[2], 0.5215, 1e-3);
  const double* R = scene.data()->site_xmat + 9 * idx.tcp_site;
  EXPECT_NEAR(R[8], -1.0, 1e-9);  // hand z axis = world -z
  // The hand camera looks along world +x (camera looks along its local -z), image up = world +z.
  const int cam = scene.camera_id("hand_cam");
  const double* C = scene.data()->cam_xmat + 9 * cam;
  EXPECT_NEAR(-C[2], 1.0, 1e-9);  // -z column, x component
  EXPECT_NEAR(C[7], 1.0, 1e-9);   // y column, z component
}

TEST(Scene, MissingFileErrorNamesTheFile) {
  const std::string path = "/nonexistent/folder/no_scene.xml";
  try {
    Scene scene(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(Scene(SceneConfig{path, false}), std::runtime_error);
}

TEST(Scene, MalformedXmlErrorNamesTheFileAndLine) {
  TempDir dir;
  const std::string path =
      dir.write("broken.xml", "<mujoco>\n  <worldbody>\n    <body name=\"a\">\n  </worldbody>\n");
  try {
    Scene scene(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    for (char& c : msg) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    EXPECT_NE(msg.find("line"), std::string::npos) << msg;
  }
  const std::string bad_attr = dir.write("bad_attr.xml",
                                         "<mujoco><worldbody><geom type=\"sphere\" size=\"x\"/>"
                                         "</worldbody></mujoco>");
  try {
    Scene scene(bad_attr);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad_attr), std::string::npos) << e.what();
  }
}

TEST(Scene, MissingTextureErrorNamesTheTextureFile) {
  TempDir dir;
  const std::string path =
      dir.write("tex.xml",
                "<mujoco><asset><texture name=\"t\" type=\"2d\" file=\"textures/absent_sign.png\"/>"
                "<material name=\"m\" texture=\"t\"/></asset><worldbody><geom type=\"box\" size=\"1 1 1\" "
                "material=\"m\"/>"
                "</worldbody></mujoco>");
  for (bool check : {true, false}) {
    try {
      Scene scene(SceneConfig{path, check});
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      if (check) {
        EXPECT_NE(msg.find("absent_sign.png"), std::string::npos) << msg;
      }
    }
  }
}

TEST(Scene, MissingIncludeErrorNamesTheIncludedFile) {
  TempDir dir;
  const std::string path = dir.write("inc.xml", "<mujoco><include file=\"robot_absent.xml\"/></mujoco>");
  try {
    Scene scene(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("robot_absent.xml"), std::string::npos) << e.what();
  }
}

// MuJoCo 2.2 loops forever, growing memory, on a scene that includes itself: refused before it loads.
TEST(Scene, AnIncludeCycleIsRefusedNamingTheChain) {
  TempDir dir;
  const std::string self = dir.write("self.xml", "<mujoco><include file=\"self.xml\"/></mujoco>");
  dir.write("b.xml", "<mujoco><include file=\"a.xml\"/></mujoco>");
  const std::string a = dir.write("a.xml", "<mujoco><include file=\"b.xml\"/></mujoco>");
  for (const std::string& path : {self, a}) {
    for (bool check : {true, false}) {
      try {
        Scene scene(SceneConfig{path, check});
        FAIL() << "no exception for " << path;
      } catch (const std::runtime_error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("include cycle"), std::string::npos) << msg;
        EXPECT_NE(msg.find(path + " -> "), std::string::npos) << msg;
      }
    }
  }
}

TEST(Scene, LookupErrorsNameTheMissingObject) {
  Scene scene(model_path("panda.xml"));
  try {
    scene.body_id("no_such_body");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no_such_body"), std::string::npos) << msg;
    EXPECT_NE(msg.find("body"), std::string::npos) << msg;
  }
  EXPECT_THROW(scene.site_id("nope"), std::runtime_error);
  EXPECT_THROW(scene.camera_id("nope"), std::runtime_error);
  EXPECT_THROW(scene.joint_id("nope"), std::runtime_error);
  EXPECT_EQ(scene.body_id("hand"), mj_name2id(scene.model(), mjOBJ_BODY, "hand"));
}

TEST(Scene, MujocoErrorsThrowAndWarningsGoToTheCallback) {
  install_mujoco_handlers();
  EXPECT_THROW(mju_error("deliberate test error"), std::runtime_error);
  std::vector<std::string> warnings;
  set_mujoco_log_callback([&](const std::string& m) { warnings.push_back(m); });
  mju_warning("deliberate test warning");
  set_mujoco_log_callback(nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("deliberate test warning"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists("MUJOCO_LOG.TXT"));
  set_mujoco_log_callback([](const std::string&) {});
}

TEST(Scene, SplitStepEqualsFullStep) {
  // PandaSim relies on mj_step1 + mj_step2 being mj_step (implicit integrator included).
  Scene a(model_path("panda.xml")), b(model_path("panda.xml"));
  for (int i = 0; i < 7; ++i) {
    a.data()->qpos[i] = b.data()->qpos[i] = kStartPose[i];
    a.data()->ctrl[i] = b.data()->ctrl[i] = kStartPose[i] + 0.1;
  }
  for (int k = 0; k < 200; ++k) {
    mj_step(a.model(), a.data());
    mj_step1(b.model(), b.data());
    mj_step2(b.model(), b.data());
  }
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(a.data()->qpos[i], b.data()->qpos[i]);
    EXPECT_EQ(a.data()->qvel[i], b.data()->qvel[i]);
  }
}

}  // namespace
}  // namespace andp::sim
