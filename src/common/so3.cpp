#include "common/so3.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace andp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Coefficients of J_l = I + a [r]x + b [r]x^2: a = (1 - cos t) / t^2, b = (t - sin t) / t^3, with Taylor
// series below 1e-4 rad where the closed forms lose digits to cancellation (b: all of them near 0).
void left_jacobian_coefficients(double t, double& a, double& b) {
  const double t2 = t * t;
  if (t < 1e-4) {
    a = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
    b = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0;
  } else if (t < 1e-2) {
    // (t - sin t) / t^3 still cancels 4-5 digits at 1e-2: one more series term keeps 1e-16.
    a = 2 * std::pow(std::sin(t / 2), 2) / t2;  // = (1 - cos t) / t^2 without cancellation
    b = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0;
  } else {
    a = 2 * std::pow(std::sin(t / 2), 2) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
}

// J_l^-1 = I - [r]x / 2 + c [r]x^2, c = 1/t^2 - (1 + cos t) / (2 t sin t); series 1/12 + t^2/720 + t^4/30240.
double left_jacobian_inverse_coefficient(double t) {
  const double t2 = t * t;
  if (t < 1e-2) return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0;
  return 1.0 / t2 - (1 + std::cos(t)) / (2 * t * std::sin(t));
}

}  // namespace

Mat3 skew(const Vec3& w) {
  Mat3 S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

Mat3 so3_exp(const Vec3& r) {
  const double t = r.norm();
  const Mat3 K = skew(r);
  double s, c;  // sin t / t, (1 - cos t) / t^2
  if (t < 1e-4) {
    const double t2 = t * t;
    s = 1 - t2 / 6.0 + t2 * t2 / 120.0;
    c = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    s = std::sin(t) / t;
    c = 2 * std::pow(std::sin(t / 2), 2) / (t * t);
  }
  return Mat3::Identity() + s * K + c * K * K;
}

Vec3 so3_log(const Mat3& R) {
  const double cos_t = std::clamp((R.trace() - 1) / 2, -1.0, 1.0);
  const Vec3 v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin t * axis
  const double t = std::acos(cos_t);
  if (t < 1e-4) return 0.5 * (1 + t * t / 6.0) * v;  // t / (2 sin t) series
  if (t < kPi - 1e-4) return t / (2 * std::sin(t)) * v;
  // Near pi sin t ~ 0: the axis comes from R + R^T = 2 cos t I + 2 (1 - cos t) a a^T; its sign from v.
  const Mat3 B = (R + R.transpose() - 2 * cos_t * Mat3::Identity()) / (2 * (1 - cos_t));
  int k = 0;
  B.diagonal().maxCoeff(&k);
  Vec3 a = B.col(k) / std::sqrt(std::max(B(k, k), 1e-300));
  a.normalize();
  if (a.dot(v) < 0) a = -a;
  return t * a;
}

Mat3 so3_exp_via_angle_axis(const Vec3& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Vec3 so3_log_via_quaternion(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Mat3 so3_left_jacobian(const Vec3& r) {
  double a, b;
  left_jacobian_coefficients(r.norm(), a, b);
  const Mat3 K = skew(r);
  return Mat3::Identity() + a * K + b * K * K;
}

Mat3 so3_right_jacobian(const Vec3& r) { return so3_left_jacobian(-r); }

Mat3 so3_left_jacobian_inverse(const Vec3& r) {
  const Mat3 K = skew(r);
  return Mat3::Identity() - 0.5 * K + left_jacobian_inverse_coefficient(r.norm()) * K * K;
}

Mat3 so3_right_jacobian_inverse(const Vec3& r) { return so3_left_jacobian_inverse(-r); }

Mat3 euler_xyz_to_matrix(const Vec3& e) {
  const double ca = std::cos(e[0]), sa = std::sin(e[0]), cb = std::cos(e[1]), sb = std::sin(e[1]);
  const double cc = std::cos(e[2]), sc = std::sin(e[2]);
  Mat3 Rx, Ry, Rz;
  Rx << 1, 0, 0, 0, ca, -sa, 0, sa, ca;
  Ry << cb, 0, sb, 0, 1, 0, -sb, 0, cb;
  Rz << cc, -sc, 0, sc, cc, 0, 0, 0, 1;
  return Rx * Ry * Rz;
}

Vec3 matrix_to_euler_xyz(const Mat3& R) {
  // R(0,2) = sin b, R(1,2) = -sin a cos b, R(2,2) = cos a cos b, R(0,1) = -cos b sin c, R(0,0) = cos b cos c.
  const double b = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  if (std::abs(R(0, 2)) < 1 - 1e-12) {
    return Vec3(std::atan2(-R(1, 2), R(2, 2)), b, std::atan2(-R(0, 1), R(0, 0)));
  }
  // Gimbal lock: only a +- c is defined; put it all in a.
  return Vec3(std::atan2(R(2, 1), R(1, 1)), b, 0.0);
}

Mat3 euler_xyz_rate_matrix(const Vec3& e) {
  const double ca = std::cos(e[0]), sa = std::sin(e[0]), cb = std::cos(e[1]), sb = std::sin(e[1]);
  Mat3 E;
  E << 1, 0, sb, 0, ca, -sa * cb, 0, sa, ca * cb;
  return E;
}

Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace andp
