#pragma once
// The three scripted demonstrations of the paper's multi-task experiment (reference code's velocity
// scripts), executed on the simulated Panda through the task-space controller and recorded at the control
// rate. Sample k holds the time, the TCP position, the velocity commanded from that position, and the TCP
// velocity measured, all at the same instant t_k = k * control_dt; the per-step callback runs at that instant
// too (before the command is applied), so an image rendered there pairs with sample k, never with k + 1.
//
// Scripts (g = goal, p = TCP position, t = k * dt), steps 0..1299 at 100 Hz:
//   curve ("angle"): v = [2(gx-x), 0.5(gy-y), 0.1 cos(pi t / 6)]; 350 <= k < 1000: v = 2(g-p); then 0
//   line:            v = 0.5(g-p);                                 800 <= k < 1000: v = 2(g-p); then 0
//   sine:            v = [0.5(gx-x), 0.12, -0.3 sin(pi t)];        350 <= k < 1000: v = 5(g-p); then 0
#include <functional>
#include <string>

#include <mujoco/mujoco.h>
#include <Eigen/Core>

#include "common/config_json.hpp"
#include "common/eigen_json.hpp"
#include "sim/panda_sim.hpp"

namespace andp::sim {

enum class DemoMotion { kCurve, kLine, kSine };
const char* motion_name(DemoMotion motion);            // "curve", "line", "sine"
DemoMotion motion_from_name(const std::string& name);  // throws on an unknown name

struct DemonstratorConfig {
  Eigen::Vector3d goal = Eigen::Vector3d(0.55, 0.404, 0.52);  // m
  int steps = 1300;                                           // control steps (13 s at 100 Hz)
  bool reset_to_start = true;                                 // sim.reset(start_pose) first
  JointArray start_pose = kStartPose;
};
ANDP_CONFIG_JSON(DemonstratorConfig, goal, steps, reset_to_start, start_pose)

// The scripted velocity (m/s) at control step k, time t (s), TCP position p.
Eigen::Vector3d demo_velocity(DemoMotion motion, int step, double t, const Eigen::Vector3d& p,
                              const Eigen::Vector3d& goal);

// One scripted demonstration run in the simulator (the learner's recorded trajectory is andp::Demonstration).
struct DemoRun {
  DemoMotion motion = DemoMotion::kLine;
  Eigen::RowVectorXd time;              // 1 x T, s
  Eigen::Matrix3Xd position;            // 3 x T, m
  Eigen::Matrix3Xd commanded_velocity;  // 3 x T, m/s
  Eigen::Matrix3Xd measured_velocity;   // 3 x T, m/s
};

// Called at step k with the model and data at instant t_k (kinematics current), before the command.
using DemoStepCallback = std::function<void(int step, const mjModel* model, const mjData* data)>;

DemoRun run_demonstration(PandaSim& sim, DemoMotion motion, const DemonstratorConfig& config = {},
                          const DemoStepCallback& callback = {});

}  // namespace andp::sim
