// The SO(3) maps of common/so3.hpp: both exp/log pairs invert each other for |w| < pi, near 0 and near pi,
// exp(log(R)) = R for random rotations, and the two pairs agree to round-off.
#include "common/so3.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/LU>

namespace andp {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct ExpLog {
  std::string name;
  std::function<Mat3(const Vec3&)> exp;
  std::function<Vec3(const Mat3&)> log;
  double near_pi_error;  // how far exp(log(R)) may be from R within 0.1 rad of pi (so3.hpp)
};

std::vector<ExpLog> exp_log_pairs() {
  return {{"so3_exp/so3_log", so3_exp, so3_log, 1e-6},
          {"so3_exp_via_angle_axis/so3_log_via_quaternion", so3_exp_via_angle_axis, so3_log_via_quaternion,
           1e-14}};
}

// A random direction of length uniform in [min_norm, max_norm].
Vec3 random_vector(std::mt19937_64& rng, double min_norm, double max_norm) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(min_norm, max_norm);
  return Vec3(n(rng), n(rng), n(rng)).normalized() * u(rng);
}

// A rotation uniform on SO(3): a normalised Gaussian quaternion.
Mat3 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

TEST(So3, LogOfExpIsTheRotationVectorBelowPi) {
  for (const ExpLog& pair : exp_log_pairs()) {
    SCOPED_TRACE(pair.name);
    std::mt19937_64 rng(5);
    for (double max_angle : {1e-12, 1e-6, 1e-4, 1e-2, 1.0, 3.0}) {
      for (int k = 0; k < 100; ++k) {
        const Vec3 w = random_vector(rng, 0.5 * max_angle, max_angle);
        const Mat3 R = pair.exp(w);
        EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0, 1e-14);
        EXPECT_NEAR(R.determinant(), 1, 1e-14);
        EXPECT_LT((pair.log(R) - w).norm(), 1e-14 + 1e-12 * w.norm()) << "angle " << w.norm();
      }
    }
    EXPECT_EQ(pair.log(Mat3::Identity()), Vec3::Zero());
    EXPECT_EQ(pair.exp(Vec3::Zero()), Mat3::Identity());
  }
}

TEST(So3, LogOfExpNearPiKeepsTheAxisAndItsSign) {
  for (const ExpLog& pair : exp_log_pairs()) {
    SCOPED_TRACE(pair.name);
    std::mt19937_64 rng(7);
    for (double below_pi : {1e-3, 1e-5, 1e-7}) {
      for (int k = 0; k < 100; ++k) {
        const Vec3 w = random_vector(rng, kPi - below_pi, kPi - below_pi);
        // acos near -1 leaves the closed form's angle good to about sqrt(eps) / sin: a looser bound.
        EXPECT_LT((pair.log(pair.exp(w)) - w).norm(), 2e-8) << "pi - " << below_pi;
      }
    }
    // Exactly pi: either sign of the axis is the same rotation, and log returns one of them.
    for (const Vec3& axis : {Vec3(0, 0, 1), Vec3(1, 1, 0).normalized(), Vec3(-1, 2, 3).normalized()}) {
      const Mat3 R = pair.exp(kPi * axis);
      const Vec3 r = pair.log(R);
      EXPECT_NEAR(r.norm(), kPi, 1e-7);
      EXPECT_NEAR(std::abs(r.normalized().dot(axis)), 1, 1e-12);
      EXPECT_NEAR((pair.exp(r) - R).norm(), 0, 1e-12);
    }
  }
}

TEST(So3, ExpOfLogIsTheRotationForRandomRotations) {
  for (const ExpLog& pair : exp_log_pairs()) {
    SCOPED_TRACE(pair.name);
    std::mt19937_64 rng(11);
    for (int k = 0; k < 1000; ++k) {
      const Mat3 R = random_rotation(rng);
      const Vec3 r = pair.log(R);
      EXPECT_LE(r.norm(), kPi + 1e-12);
      EXPECT_NEAR((pair.exp(r) - R).norm(), 0, r.norm() < kPi - 0.1 ? 1e-12 : pair.near_pi_error);
    }
  }
}

// The controller's and the learner's maps are the same functions up to round-off away from pi (they are kept
// apart so that neither caller's results move in the last bit).
TEST(So3, TheTwoExpLogPairsAgreeToRoundOffAwayFromPi) {
  std::mt19937_64 rng(13);
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R = random_rotation(rng);
    if (so3_log(R).norm() > kPi - 0.1) continue;  // nearer pi so3_log loses digits (so3.hpp)
    EXPECT_LT((so3_log(R) - so3_log_via_quaternion(R)).norm(), 1e-12);
    const Vec3 w = random_vector(rng, 0, kPi);
    EXPECT_LT((so3_exp(w) - so3_exp_via_angle_axis(w)).norm(), 1e-14);
  }
}

TEST(So3, SkewIsTheCrossProductAndEulerXyzAndNearestRotationRoundTrip) {
  const Vec3 a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
  EXPECT_NEAR((skew(a) * b - a.cross(b)).norm(), 0, 1e-15);
  std::mt19937_64 rng(17);
  for (int k = 0; k < 100; ++k) {
    const Mat3 R = random_rotation(rng);
    EXPECT_NEAR((euler_xyz_to_matrix(matrix_to_euler_xyz(R)) - R).norm(), 0, 1e-12);
    // R times a symmetric positive definite stretch: its polar factor is R.
    const Mat3 g = Mat3::Random();
    EXPECT_NEAR((nearest_rotation(R * (Mat3::Identity() + 0.1 * (g + g.transpose()) / 4)) - R).norm(), 0,
                1e-12);
  }
}

}  // namespace
}  // namespace andp
