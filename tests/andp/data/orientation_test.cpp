#include "andp/data/orientation.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/LU>

namespace andp {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 random_vector(std::mt19937_64& rng, double max_norm) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, max_norm);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized() * u(rng);
}

TEST(Orientation, ExpLogRoundTripIncludingSmallAndNearPiAngles) {
  std::mt19937_64 rng(3);
  for (double max_angle : {1e-9, 1e-5, 1e-3, 0.5, 2.0, kPi - 1e-6}) {
    for (int k = 0; k < 50; ++k) {
      const Vec3 r = random_vector(rng, max_angle);
      const Mat3 R = so3_exp(r);
      EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0, 1e-14);
      EXPECT_NEAR(R.determinant(), 1, 1e-14);
      EXPECT_LT((so3_log(R) - r).norm(), 1e-9 * std::max(1.0, r.norm())) << "angle " << r.norm();
    }
  }
  // Exactly pi: either sign of the axis is the same rotation.
  const Vec3 r(0, 0, kPi);
  EXPECT_NEAR((so3_exp(so3_log(so3_exp(r))) - so3_exp(r)).norm(), 0, 1e-12);
}

TEST(Orientation, SmallAngleExpAndLogMatchTheFirstOrderTerms) {
  const Vec3 r(1e-8, -2e-8, 3e-8);
  EXPECT_NEAR((so3_exp(r) - (Mat3::Identity() + skew(r))).norm(), 0, 1e-14);
  const Vec3 back = so3_log(so3_exp(r));
  EXPECT_NEAR((back - r).norm() / r.norm(), 0, 1e-7);
  // Jacobian series: J_l(r) = I + [r]x / 2 + O(r^2), J_l^-1 = I - [r]x / 2 + O(r^2).
  EXPECT_NEAR((so3_left_jacobian(r) - (Mat3::Identity() + 0.5 * skew(r))).norm(), 0, 1e-15);
  EXPECT_NEAR((so3_left_jacobian_inverse(r) - (Mat3::Identity() - 0.5 * skew(r))).norm(), 0, 1e-15);
  // Continuity across the series switch points.
  for (double t : {1e-4, 1e-2}) {
    const Vec3 a = Vec3(1, 2, -1).normalized() * t * (1 - 1e-12),
               b = Vec3(1, 2, -1).normalized() * t * (1 + 1e-12);
    EXPECT_NEAR((so3_left_jacobian(a) - so3_left_jacobian(b)).norm(), 0, 1e-13);
    EXPECT_NEAR((so3_left_jacobian_inverse(a) - so3_left_jacobian_inverse(b)).norm(), 0, 1e-13);
    EXPECT_NEAR((so3_exp(a) - so3_exp(b)).norm(), 0, 1e-13);  // the points differ by 2e-14
  }
}

// d/dt exp(r + t rdot) at t = 0 equals [J_l(r) rdot]x exp(r) (left) and exp(r) [J_r(r) rdot]x (right).
TEST(Orientation, JacobiansMatchFiniteDifferencesOfExp) {
  std::mt19937_64 rng(5);
  for (double max_angle : {1e-3, 0.3, 1.5, 3.0}) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 r = random_vector(rng, max_angle), rdot = random_vector(rng, 1.0);
      const double h = 1e-6;
      const Mat3 Rdot = (so3_exp(r + h * rdot) - so3_exp(r - h * rdot)) / (2 * h);
      const Mat3 R = so3_exp(r);
      const Mat3 W_left = Rdot * R.transpose(), W_right = R.transpose() * Rdot;
      const Vec3 w_left(W_left(2, 1), W_left(0, 2), W_left(1, 0));
      const Vec3 w_right(W_right(2, 1), W_right(0, 2), W_right(1, 0));
      EXPECT_LT((so3_left_jacobian(r) * rdot - w_left).norm(), 1e-8);
      EXPECT_LT((so3_right_jacobian(r) * rdot - w_right).norm(), 1e-8);
      EXPECT_LT((so3_left_jacobian_inverse(r) * so3_left_jacobian(r) - Mat3::Identity()).norm(), 1e-12);
      EXPECT_LT((so3_right_jacobian_inverse(r) * so3_right_jacobian(r) - Mat3::Identity()).norm(), 1e-12);
    }
  }
}

// The log side: d/dt log(exp([w]x t) R) = J_l^-1(r) w.
TEST(Orientation, InverseJacobianMatchesFiniteDifferencesOfLog) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 40; ++k) {
    const Vec3 r = random_vector(rng, 2.5), w = random_vector(rng, 1.0);
    const double h = 1e-6;
    const Mat3 R = so3_exp(r);
    const Vec3 rdot = (so3_log(so3_exp(h * w) * R) - so3_log(so3_exp(-h * w) * R)) / (2 * h);
    EXPECT_LT((so3_left_jacobian_inverse(r) * w - rdot).norm(), 1e-7);
  }
}

TEST(Orientation, EulerXyzRoundTripAndRateMatrix) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ua(-3.0, 3.0), ub(-1.4, 1.4);
  for (int k = 0; k < 50; ++k) {
    const Vec3 e(ua(rng), ub(rng), ua(rng));
    const Mat3 R = euler_xyz_to_matrix(e);
    EXPECT_LT((matrix_to_euler_xyz(R) - e).norm(), 1e-12);
    const Vec3 edot = random_vector(rng, 1.0);
    const double h = 1e-6;
    const Mat3 W =
        (euler_xyz_to_matrix(e + h * edot) - euler_xyz_to_matrix(e - h * edot)) / (2 * h) * R.transpose();
    EXPECT_LT((euler_xyz_rate_matrix(e) * edot - Vec3(W(2, 1), W(0, 2), W(1, 0))).norm(), 1e-8);
  }
  EXPECT_THROW(coordinate_rate_from_angular_velocity(Vec3(0, kPi / 2, 0), Vec3(1, 0, 0), Mat3::Identity(),
                                                     OrientationChart::kEulerXyz),
               std::domain_error);
}

// A policy's rdot turned into w and integrated as the controller does (R <- exp(w dt) R) must follow the
// orientation the coordinates describe, R(t) = R* exp(r(t)), for both charts.
TEST(Orientation, IntegratingAngularVelocityReproducesTheCoordinatePath) {
  const Mat3 R_star = so3_exp(Vec3(0.3, -1.2, 0.7));
  for (OrientationChart chart : {OrientationChart::kRotationVector, OrientationChart::kEulerXyz}) {
    auto r_of_t = [](double t) { return Vec3(2.0 * std::cos(t), 0.6 * std::sin(2 * t), -0.8 * std::sin(t)); };
    auto rdot_of_t = [](double t) {
      return Vec3(-2.0 * std::sin(t), 1.2 * std::cos(2 * t), -0.8 * std::cos(t));
    };
    Mat3 R = orientation_from_coordinates(r_of_t(0), R_star, chart);
    const double dt = 1e-4;
    const int steps = 20000;  // 2 s
    for (int k = 0; k < steps; ++k) {
      const double tm = (k + 0.5) * dt;  // midpoint rule: second order
      const Vec3 w = angular_velocity_from_coordinate_rate(r_of_t(tm), rdot_of_t(tm), R_star, chart);
      R = so3_exp(w * dt) * R;
    }
    const Mat3 expected = orientation_from_coordinates(r_of_t(steps * dt), R_star, chart);
    EXPECT_LT(so3_log(expected.transpose() * R).norm(), 1e-6) << to_string(chart);
    // Coordinates relative to R* round-trip.
    EXPECT_LT((orientation_coordinates(expected, R_star, chart) - r_of_t(steps * dt)).norm(), 1e-10);
  }
  // The wrong map (identity instead of J_l) does not: the test can tell them apart.
  Mat3 R = so3_exp(Vec3(2.0, 0, 0));
  for (int k = 0; k < 20000; ++k) {
    const double tm = (k + 0.5) * 1e-4;
    R = so3_exp(Vec3(-2.0 * std::sin(tm), 1.2 * std::cos(2 * tm), -0.8 * std::cos(tm)) * 1e-4) * R;
  }
  EXPECT_GT(
      so3_log(so3_exp(Vec3(2.0 * std::cos(2.0), 0.6 * std::sin(4.0), -0.8 * std::sin(2.0))).transpose() * R)
          .norm(),
      1e-2);
}

TEST(Orientation, NearestRotationAndChartNames) {
  const Mat3 R = so3_exp(Vec3(0.2, 0.4, -0.1));
  EXPECT_LT((nearest_rotation(1.7 * R) - R).norm(), 1e-12);
  const Mat3 mean = nearest_rotation(so3_exp(Vec3(0, 0, 0.1)) + so3_exp(Vec3(0, 0, -0.1)));
  EXPECT_LT((mean - Mat3::Identity()).norm(), 1e-12);
  EXPECT_EQ(orientation_chart_from_string("euler_xyz"), OrientationChart::kEulerXyz);
  EXPECT_EQ(orientation_chart_from_string(to_string(OrientationChart::kRotationVector)),
            OrientationChart::kRotationVector);
  EXPECT_THROW(orientation_chart_from_string("quaternion"), std::invalid_argument);
}

// A rotation that keeps turning through the chart's cut: orientation_coordinates jumps to the far side,
// orientation_coordinates_near follows the path (as an integrated coordinate does) and still maps back to R.
TEST(Orientation, CoordinatesNearThePreviousOnesStayContinuousAcrossTheChartsCut) {
  const Mat3 R_star = so3_exp(Vec3(0.3, -0.2, 0.5));
  const Vec3 axis = Vec3(1, 0.2, -0.1).normalized();
  // Rotation vector: r = t axis for t from 2.5 to 4.5 rad (the cut at pi), then back to 2.5.
  Vec3 previous =
      orientation_coordinates(R_star * so3_exp(2.5 * axis), R_star, OrientationChart::kRotationVector);
  double largest_principal_step = 0;
  for (int k = 1; k <= 400; ++k) {
    const double t = k <= 200 ? 2.5 + 0.01 * k : 4.5 - 0.01 * (k - 200);
    const Mat3 R = R_star * so3_exp(t * axis);
    const Vec3 r = orientation_coordinates_near(R, R_star, OrientationChart::kRotationVector, previous);
    EXPECT_LT((r - t * axis).norm(), 1e-9) << "t = " << t;
    // (log near pi recovers the axis from the symmetric part: 3e-10 measured)
    EXPECT_LT((orientation_from_coordinates(r, R_star, OrientationChart::kRotationVector) - R).norm(), 1e-9);
    const Vec3 principal = orientation_coordinates(R, R_star, OrientationChart::kRotationVector);
    const Mat3 R_before = R_star * so3_exp((k <= 200 ? t - 0.01 : t + 0.01) * axis);
    largest_principal_step = std::max(
        largest_principal_step,
        (principal - orientation_coordinates(R_before, R_star, OrientationChart::kRotationVector)).norm());
    previous = r;
  }
  EXPECT_GT(largest_principal_step, 6);  // the principal coordinates jump by ~2 pi at the cut
  // With the principal coordinates as the previous ones, nothing changes.
  const Vec3 r0(0.4, -1.2, 0.7);
  EXPECT_LT(
      (orientation_coordinates_near(R_star * so3_exp(r0), R_star, OrientationChart::kRotationVector, r0) - r0)
          .norm(),
      1e-12);

  // Euler XYZ: a through pi, then b through pi / 2 (past the gimbal-lock point, off it by 0.02 rad in c).
  previous = Vec3(2.9, 0.3, -0.4);
  for (int k = 1; k <= 100; ++k) {
    const Vec3 e(2.9 + 0.01 * k, 0.3 + 0.015 * k, -0.4 + 0.004 * k);  // a to 3.9, b to 1.8 > pi / 2
    const Mat3 R = R_star * euler_xyz_to_matrix(e);
    const Vec3 r = orientation_coordinates_near(R, R_star, OrientationChart::kEulerXyz, previous);
    if (std::abs(e[1] - kPi / 2) > 0.05) {
      EXPECT_LT((r - e).norm(), 1e-7) << "step " << k;
    }
    EXPECT_LT((orientation_from_coordinates(r, R_star, OrientationChart::kEulerXyz) - R).norm(), 1e-12);
    previous = r;
  }
}

}  // namespace
}  // namespace andp
