#pragma once
// Orientation coordinates for 6-D pose policies (pouring), relative to a fixed attractor orientation R*.
//
// A pose (p, R) becomes x_c = [p; r] with r = phi(R*^T R), 3 numbers that are 0 exactly at R = R*, so the
// ANDP guarantee (x_c -> x*_c = [p*; 0]) means R -> R*. Two charts phi:
//   kRotationVector: r = log(R*^T R) (axis * angle, |r| < pi). Smooth everywhere except |r| = pi.
//   kEulerXyz:       R*^T R = Rx(a) Ry(b) Rz(c), r = (a, b, c) (the paper's representation). Singular at
//                    b = +-pi/2 (gimbal lock).
// A policy outputs rdot; the controller needs the world-frame angular velocity w (Rdot = [w]x R):
//   rotation vector: w = R* J_l(r) rdot, J_l the left Jacobian of SO(3) (d/dt exp(r) = [J_l(r) rdot]x
//   exp(r));
//                    equivalently w = R J_r(r) rdot with J_r(r) = J_l(-r) = J_l(r)^T.
//   Euler XYZ:       w = R* E(r) rdot, E = [[1,0,sin b],[0,cos a,-sin a cos b],[0,sin a,cos a cos b]].
// Units: radians, rad/s. All functions are allocation-free (fixed-size Eigen); the series below small angles
// keep them accurate to double precision near r = 0.
#include <string>

#include <Eigen/Core>

#include "common/so3.hpp"  // exp, log, their Jacobians and the Euler XYZ chart

namespace andp {

enum class OrientationChart { kRotationVector, kEulerXyz };
std::string to_string(OrientationChart chart);                         // "rotation_vector", "euler_xyz"
OrientationChart orientation_chart_from_string(const std::string& s);  // throws std::invalid_argument

// Chart coordinates of R relative to R_star, and back.
Vec3 orientation_coordinates(const Mat3& R, const Mat3& R_star, OrientationChart chart);
Mat3 orientation_from_coordinates(const Vec3& r, const Mat3& R_star, OrientationChart chart);
// The chart coordinates of R nearest `previous` (the last sample's coordinates): along a trajectory they stay
// continuous where orientation_coordinates jumps to the far side of the chart's cut (|r| = pi for the
// rotation vector; a or c = +-pi, or b past +-pi/2, for Euler XYZ). A policy fed the jump sees another state
// and its guarantee, which holds along continuous coordinates, is void there. Candidates: the rotation vector
// theta u or (theta - 2 pi) u (so |r| <= 2 pi, where J_l(r) stays invertible except at 2 pi); Euler (a, b, c)
// or (a + pi, pi - b, c + pi), with a and c shifted by whole turns. Every candidate maps back to R.
Vec3 orientation_coordinates_near(const Mat3& R, const Mat3& R_star, OrientationChart chart,
                                  const Vec3& previous);
// The matrix M(r) with w_world = M(r) rdot (R* J_l(r) or R* E(r)).
Mat3 coordinate_rate_to_angular_velocity(const Vec3& r, const Mat3& R_star, OrientationChart chart);
Vec3 angular_velocity_from_coordinate_rate(const Vec3& r, const Vec3& rdot, const Mat3& R_star,
                                           OrientationChart chart);
// The inverse map rdot = M(r)^-1 w (demo velocities, tests). Throws std::domain_error at the Euler
// singularity (|cos b| < 1e-9).
Vec3 coordinate_rate_from_angular_velocity(const Vec3& r, const Vec3& w_world, const Mat3& R_star,
                                           OrientationChart chart);

}  // namespace andp
