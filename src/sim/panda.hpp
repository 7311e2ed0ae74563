#pragma once
// Franka Panda constants (models/panda.xml) and the indices of its joints in a loaded scene.
// Units: rad, rad/s, Nm, m. Joint order joint1..joint7.
#include <array>
#include <string>

#include <Eigen/Core>

#include "sim/scene.hpp"

namespace andp::sim {

constexpr int kPandaDof = 7;
using Vector7d = Eigen::Matrix<double, 7, 1>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using JointArray = std::array<double, kPandaDof>;

constexpr double kPi = 3.14159265358979323846;

// Franka's "ready" pose; the TCP is at (0.30689, 0, 0.48688) m, hand pointing down.
constexpr JointArray kReadyPose = {0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4};

// Start pose of the multi-task experiment: joint 6 = pi/2 and joint 7 = pi/4 as in the paper; q2 = 0 and
// q4 = -pi/2 keep the hand pointing exactly down (q6 = q2 - q4) and put the TCP at (0.5545, 0, 0.5211) m
// (the paper: about (0.5545, 0.0, 0.5215)). Found by Gauss-Newton on q1..q4 from the ready pose, which
// converged to this round pose within 3e-4 rad.
constexpr JointArray kStartPose = {0.0, 0.0, 0.0, -kPi / 2, 0.0, kPi / 2, kPi / 4};

constexpr JointArray kVelocityLimits = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
constexpr JointArray kTorqueLimits = {87, 87, 87, 87, 12, 12, 12};
constexpr double kMaxLinearSpeed = 1.7;   // m/s
constexpr double kMaxAngularSpeed = 2.5;  // rad/s

inline Vector7d to_vector(const JointArray& a) { return Eigen::Map<const Vector7d>(a.data()); }

// Where the Panda's joints live in mjModel/mjData arrays (a scene may add other bodies and joints).
struct PandaIndices {
  std::array<int, kPandaDof> joint{};     // joint ids
  std::array<int, kPandaDof> qpos{};      // qpos addresses
  std::array<int, kPandaDof> dof{};       // dof (qvel) addresses
  std::array<int, kPandaDof> actuator{};  // actuator ids
  int tcp_site = -1;
  int hand_body = -1;

  // Looks up joint1..7, actuator1..7, site `tcp`, body `hand`; throws naming what is missing.
  static PandaIndices find(const Scene& scene);
};

}  // namespace andp::sim
