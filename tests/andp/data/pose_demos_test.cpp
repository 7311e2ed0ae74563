#include "andp/data/pose_demos.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace andp {
namespace {

TEST(PoseDemos, FindsTheOrientationBlockOrNamesWhatIsWrong) {
  auto rv = find_orientation_columns({"x", "y", "z", "rx", "ry", "rz", "g"}, "f.csv");
  ASSERT_TRUE(rv);
  EXPECT_EQ(rv->kind, OrientationColumnsKind::kRotationVector);
  EXPECT_EQ(rv->first, 3);
  EXPECT_EQ(rv->count(), 3);
  auto q = find_orientation_columns({"qw", "qx", "qy", "qz"}, "f.csv");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->kind, OrientationColumnsKind::kQuaternion);
  EXPECT_EQ(q->first, 0);
  EXPECT_EQ(q->count(), 4);
  EXPECT_FALSE(find_orientation_columns({"x", "y", "r_x"}, "f.csv"));
  auto message = [](const std::vector<std::string>& names) {
    try {
      find_orientation_columns(names, "f.csv");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({"x", "qw", "qx", "qy"}),
            "f.csv: orientation column 'qz' is missing (an orientation is the adjacent columns qw,qx,qy,qz)");
  EXPECT_NE(message({"rx", "ry", "x", "rz"}).find("column 'rz' is not after 'ry'"), std::string::npos);
  EXPECT_NE(message({"ry", "rx", "rz"}).find("must be adjacent and in this order"), std::string::npos);
  EXPECT_NE(message({"rx", "ry", "rz", "qw", "qx", "qy", "qz"}).find("both a rotation vector"),
            std::string::npos);
}

TEST(PoseDemos, QuaternionAndRotationVectorGiveTheSameRotation) {
  const Vec3 r(0.4, -1.1, 0.7);
  const Mat3 R = so3_exp(r);
  const Eigen::Quaterniond q(R);
  Vec qv(4), rv(3);
  qv << q.w(), q.x(), q.y(), q.z();
  rv << r.x(), r.y(), r.z();
  EXPECT_NEAR((rotation_from_columns(qv, OrientationColumnsKind::kQuaternion, "q") - R).norm(), 0, 1e-14);
  EXPECT_NEAR((rotation_from_columns(-qv, OrientationColumnsKind::kQuaternion, "q") - R).norm(), 0, 1e-14);
  EXPECT_NEAR((rotation_from_columns(rv, OrientationColumnsKind::kRotationVector, "r") - R).norm(), 0, 1e-15);
  // Within the norm tolerance the quaternion is normalised; beyond it, refused naming the context.
  EXPECT_NEAR((rotation_from_columns(qv * (1 + 5e-4), OrientationColumnsKind::kQuaternion, "q") - R).norm(),
              0, 1e-14);
  try {
    rotation_from_columns(qv * 0.9, OrientationColumnsKind::kQuaternion, "demo 3, sample 4");
    FAIL() << "a quaternion of norm 0.9 was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("demo 3, sample 4: the quaternion (qw,qx,qy,qz) has norm 0.9"),
              std::string::npos)
        << e.what();
  }
  Vec bad = rv;
  bad[1] = std::nan("");
  EXPECT_THROW(rotation_from_columns(bad, OrientationColumnsKind::kRotationVector, "r"), std::runtime_error);
}

TEST(PoseDemos, ChordalMeanOfRotationsAboutOneAxisIsTheMiddleOne) {
  const Vec3 axis = Vec3(1, 2, -1).normalized();
  const Mat3 base = so3_exp(Vec3(0.2, 0.1, -0.4));
  const Mat3 mean = chordal_mean({base * so3_exp(-0.3 * axis), base, base * so3_exp(0.3 * axis)});
  EXPECT_NEAR((mean - base).norm(), 0, 1e-12);
  EXPECT_THROW(chordal_mean({}), std::invalid_argument);
}

TEST(PoseDemos, StatesAreChartRowsThatVanishAtTheAttractorOrientation) {
  DemoSet set;
  set.source = "poses";
  set.state_names = {"x", "qw", "qx", "qy", "qz", "g"};
  const Mat3 R_star = so3_exp(Vec3(0.5, 0.1, 0.2));
  Demonstration demo;
  demo.id = 4;
  demo.t = Vec::LinSpaced(3, 0, 1);
  demo.x.resize(6, 3);
  const std::vector<Mat3> Rs = {R_star * so3_exp(Vec3(0.3, 0, 0)), R_star * so3_exp(Vec3(0, 0.1, 0)), R_star};
  for (int j = 0; j < 3; ++j) {
    const Eigen::Quaterniond q(Rs[j]);
    demo.x.col(j) << 1.0 - j, q.w(), q.x(), q.y(), q.z(), 7.0;
  }
  set.demos.push_back(demo);
  const OrientationColumns c = *find_orientation_columns(set.state_names, set.source);
  const std::vector<Mat3> finals = final_orientations(set, c);
  ASSERT_EQ(finals.size(), 1u);
  EXPECT_NEAR((finals[0] - R_star).norm(), 0, 1e-14);
  for (const OrientationChart chart : {OrientationChart::kRotationVector, OrientationChart::kEulerXyz}) {
    const PoseChart pc{chart, chordal_mean(finals), 0.25};
    const DemoSet out = to_pose_states(set, c, pc);
    EXPECT_EQ(out.state_names, (std::vector<std::string>{"x", "r_x", "r_y", "r_z", "g"}));
    ASSERT_EQ(out.demos[0].x.rows(), 5);
    EXPECT_EQ(out.demos[0].x.row(0), set.demos[0].x.row(0));
    EXPECT_EQ(out.demos[0].x.row(4), set.demos[0].x.row(5));
    EXPECT_NEAR(out.demos[0].x.col(2).segment<3>(1).norm(), 0, 1e-14);
    for (int j = 0; j < 3; ++j) {
      const Vec3 rows = out.demos[0].x.col(j).segment<3>(1);
      EXPECT_NEAR((orientation_from_coordinates(rows / 0.25, pc.R_star, chart) - Rs[j]).norm(), 0, 1e-12);
    }
  }
  // A bad quaternion names the source, demo, sample and columns.
  set.demos[0].x(1, 1) *= 3;
  try {
    to_pose_states(set, c, PoseChart{});
    FAIL() << "a quaternion of the wrong norm was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("poses: demo 4, sample 1 (t = 0.5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("columns qw,qx,qy,qz"), std::string::npos) << e.what();
  }
}

TEST(PoseDemos, PoseStatesStackPositionsAndScaledChartRows) {
  const PoseChart pc{OrientationChart::kRotationVector, so3_exp(Vec3(0, 0, 1)), 0.1};
  const std::vector<Vec3> p = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  const std::vector<Mat3> R = {pc.R_star * so3_exp(Vec3(0.2, 0, 0)), pc.R_star};
  const Mat x = pose_states(p, R, pc);
  ASSERT_EQ(x.rows(), 6);
  ASSERT_EQ(x.cols(), 2);
  EXPECT_EQ(x.col(0).head<3>(), p[0]);
  EXPECT_NEAR((x.col(0).tail<3>() - Vec3(0.02, 0, 0)).norm(), 0, 1e-15);
  EXPECT_EQ(x.col(1).tail<3>(), Vec3::Zero());
  EXPECT_THROW(pose_states(p, {R[0]}, pc), std::invalid_argument);
}

TEST(PoseDemos, TheModelFileRecordReadsBackAndRejectsBadFields) {
  PoseConversion c;
  c.columns.kind = OrientationColumnsKind::kQuaternion;
  c.columns.first = 3;
  c.chart = {OrientationChart::kEulerXyz, so3_exp(Vec3(0.1, -0.7, 2.0)), 0.3};
  const nlohmann::json j = to_json(c);
  EXPECT_EQ(j.at("columns"), (std::vector<std::string>{"qw", "qx", "qy", "qz"}));
  const PoseConversion back = pose_conversion_from_json(nlohmann::json::parse(j.dump()), "m.json");
  EXPECT_EQ(back.columns.kind, c.columns.kind);
  EXPECT_EQ(back.columns.first, 3);
  EXPECT_EQ(back.chart.chart, c.chart.chart);
  EXPECT_EQ(back.chart.R_star, c.chart.R_star);  // shortest round-trip doubles: exact
  EXPECT_EQ(back.chart.rotation_scale, 0.3);
  const Eigen::Quaterniond q(
      j.at("R_star_quaternion")[0].get<double>(), j.at("R_star_quaternion")[1].get<double>(),
      j.at("R_star_quaternion")[2].get<double>(), j.at("R_star_quaternion")[3].get<double>());
  EXPECT_NEAR((q.toRotationMatrix() - c.chart.R_star).norm(), 0, 1e-14);
  auto message = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json bad = j;
    if (value.is_null())
      bad.erase(key);
    else
      bad[key] = value;
    try {
      pose_conversion_from_json(bad, "m.json: training.orientation");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("chart", nullptr), "m.json: training.orientation: field 'chart' is missing");
  EXPECT_NE(message("chart", "quat").find("chart: unknown orientation chart 'quat'"), std::string::npos);
  EXPECT_NE(message("input", "euler").find("input: must be"), std::string::npos);
  EXPECT_NE(message("R_star", {{1, 0, 0}, {0, 1, 0}, {0, 0, 2}}).find("R_star: is not a rotation"),
            std::string::npos);
  EXPECT_NE(message("R_star", {{1, 0, 0}, {0, 1, 0}}).find("R_star: must be 3 rows"), std::string::npos);
  EXPECT_NE(message("rotation_scale", -1).find("rotation_scale: must be a finite number > 0"),
            std::string::npos);
  EXPECT_NE(message("first_state_row", 1.5).find("first_state_row"), std::string::npos);
}

}  // namespace
}  // namespace andp
