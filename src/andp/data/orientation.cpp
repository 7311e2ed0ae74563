#include "andp/data/orientation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/LU>

namespace andp {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

std::string to_string(OrientationChart chart) {
  return chart == OrientationChart::kRotationVector ? "rotation_vector" : "euler_xyz";
}

OrientationChart orientation_chart_from_string(const std::string& s) {
  if (s == "rotation_vector") return OrientationChart::kRotationVector;
  if (s == "euler_xyz") return OrientationChart::kEulerXyz;
  throw std::invalid_argument("unknown orientation chart '" + s +
                              "' (expected rotation_vector or euler_xyz)");
}

Vec3 orientation_coordinates(const Mat3& R, const Mat3& R_star, OrientationChart chart) {
  const Mat3 rel = R_star.transpose() * R;
  return chart == OrientationChart::kRotationVector ? so3_log(rel) : matrix_to_euler_xyz(rel);
}

Vec3 orientation_coordinates_near(const Mat3& R, const Mat3& R_star, OrientationChart chart,
                                  const Vec3& previous) {
  const Vec3 r = orientation_coordinates(R, R_star, chart);
  Vec3 best = r;
  const auto consider = [&](const Vec3& c) {
    if ((c - previous).squaredNorm() < (best - previous).squaredNorm()) best = c;
  };
  if (chart == OrientationChart::kRotationVector) {
    const double t = r.norm();
    if (t > 1e-9) consider(r * ((t - 2 * kPi) / t));  // the same rotation, the other way round the axis
    return best;
  }
  const auto turns_near = [](double angle, double target) {
    return angle + 2 * kPi * std::round((target - angle) / (2 * kPi));
  };
  for (const Vec3& branch : {r, Vec3(r[0] + kPi, kPi - r[1], r[2] + kPi)})
    consider(Vec3(turns_near(branch[0], previous[0]), branch[1], turns_near(branch[2], previous[2])));
  return best;
}

Mat3 orientation_from_coordinates(const Vec3& r, const Mat3& R_star, OrientationChart chart) {
  return R_star * (chart == OrientationChart::kRotationVector ? so3_exp(r) : euler_xyz_to_matrix(r));
}

Mat3 coordinate_rate_to_angular_velocity(const Vec3& r, const Mat3& R_star, OrientationChart chart) {
  return R_star *
         (chart == OrientationChart::kRotationVector ? so3_left_jacobian(r) : euler_xyz_rate_matrix(r));
}

Vec3 angular_velocity_from_coordinate_rate(const Vec3& r, const Vec3& rdot, const Mat3& R_star,
                                           OrientationChart chart) {
  return coordinate_rate_to_angular_velocity(r, R_star, chart) * rdot;
}

Vec3 coordinate_rate_from_angular_velocity(const Vec3& r, const Vec3& w_world, const Mat3& R_star,
                                           OrientationChart chart) {
  const Vec3 w_star = R_star.transpose() * w_world;
  if (chart == OrientationChart::kRotationVector) return so3_left_jacobian_inverse(r) * w_star;
  if (std::abs(std::cos(r[1])) < 1e-9)
    throw std::domain_error("Euler XYZ rate: gimbal lock (b = " + std::to_string(r[1]) + " rad)");
  return euler_xyz_rate_matrix(r).inverse() * w_star;
}

}  // namespace andp
