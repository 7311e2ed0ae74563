#pragma once
// The rotation group SO(3), shared by the learner's orientation coordinates (andp/data/orientation.hpp) and
// the world's controller and pouring task: the exponential and logarithm (the rotation-vector chart), the
// Jacobians of exp, and the Euler XYZ chart.
//
// Two exp/log pairs, which agree to round-off away from pi but not to the bit. Each caller keeps the pair its
// results were recorded with: one changed bit moves a trained model, and a contact simulation amplifies it.
//   so3_exp / so3_log: closed forms from the matrix (trace and antisymmetric part), with Taylor series below
//     1e-4 rad and the axis from the symmetric part within 1e-4 rad of pi. The learner's charts use them.
//     Near pi, above the 1e-4 rad of its own branch there, log loses digits (its angle comes from acos of
//     the trace and enters through sin): about 1e-16 / (pi - |r|)^2, 2e-11 at 1e-2 rad from pi, 2e-7 at
//     1e-4.
//   so3_exp_via_angle_axis / so3_log_via_quaternion: through Eigen's AngleAxis (log: the matrix's quaternion,
//     angle 2 atan2(|v|, |w|)), exact to about 1e-15 at every angle. The simulated controller and the pouring
//     episode's measures use them.
// Units: radians. All functions are allocation-free (fixed-size Eigen).
#include <Eigen/Core>

namespace andp {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// [w]x, the cross-product matrix.
Mat3 skew(const Vec3& w);
// SO(3) exponential and logarithm. log returns |r| <= pi; near pi the axis is recovered from the symmetric
// part. `R` must be a rotation (orthonormal, det 1) to about 1e-9.
Mat3 so3_exp(const Vec3& r);
Vec3 so3_log(const Mat3& R);
// The same maps through Eigen's AngleAxis (see above): exp is the identity below |w| = 1e-15; log returns
// angle * axis of the matrix's quaternion, angle in [0, pi].
Mat3 so3_exp_via_angle_axis(const Vec3& w);
Vec3 so3_log_via_quaternion(const Mat3& R);

// Left and right Jacobians of SO(3) and their inverses:
//   J_l(r) = I + (1 - cos t)/t^2 [r]x + (t - sin t)/t^3 [r]x^2,  t = |r|;  J_r(r) = J_l(-r).
// The inverses are singular at t = 2 pi (fine for |r| <= pi).
Mat3 so3_left_jacobian(const Vec3& r);
Mat3 so3_right_jacobian(const Vec3& r);
Mat3 so3_left_jacobian_inverse(const Vec3& r);
Mat3 so3_right_jacobian_inverse(const Vec3& r);

// Euler XYZ (intrinsic, R = Rx(a) Ry(b) Rz(c)) and back; b in [-pi/2, pi/2], a, c in (-pi, pi].
Mat3 euler_xyz_to_matrix(const Vec3& e);
Vec3 matrix_to_euler_xyz(const Mat3& R);
// E(e): world angular velocity of R(e) = E(e) edot.
Mat3 euler_xyz_rate_matrix(const Vec3& e);

// Rotation closest to M in the Frobenius norm (polar factor, det +1): the chordal mean of rotations is
// nearest_rotation(sum R_i).
Mat3 nearest_rotation(const Mat3& M);

}  // namespace andp
