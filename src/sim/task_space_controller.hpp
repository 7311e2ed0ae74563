#pragma once
// Task-space velocity control of the Panda's TCP: a desired twist -> joint velocities, by damped least
// squares on the site Jacobian (mj_jacSite), with feedback on an integrated reference pose.
//
//   xdot = [v + Kp (p_ref - p) ; w + Kr log(R_ref R^T)]        (world frame, linear first)
//   qd   = J^+ xdot + (I - J^+ J) Kn (q_posture - q),  J^+ = J^T (J J^T + lambda^2 I)^-1
//
// then uniformly scaled into the joint velocity limits and clipped so that q stays inside the joint range
// (minus a margin) over one control period. The reference integrates the commanded twist (p_ref += v dt),
// so the feedback removes drift and lag without changing the commanded velocity field; it stops advancing
// while the arm trails it by more than max_position_error (anti-windup), and a reference held back for longer
// than lead_release_time is kept on a leash of that length (likewise the orientation in kTwist mode).
// kPosition mode: only the 3-D linear velocity is commanded; the orientation reference is held (captured at
// reset()). kTwist mode: the full 6-D twist [v; w] is commanded and R_ref integrates w.
// An optional keep-out box (the table) bounds how fast the arm's geoms may approach it (a velocity damper on
// the joint velocities, applied after the velocity limits).
// compute() does not allocate (fixed-size Eigen, buffers sized in the constructor).
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "common/config_json.hpp"
#include "sim/panda.hpp"

namespace andp::sim {

enum class TaskMode { kPosition, kTwist };
ANDP_ENUM_JSON(TaskMode, {TaskMode::kPosition, "position"}, {TaskMode::kTwist, "twist"})

// A keep-out box: a box geom of a static body (welded to the world: the table, a bowl's wall; any
// orientation) that the arm's geoms able to collide with it are kept away from by a velocity damper. Where an
// arm geom is at distance d from the box (MuJoCo's narrow phase), its nearest point may approach the box no
// faster than speed (d - clearance) / (influence - clearance) once d < influence, and is pushed out below
// the clearance.
struct KeepOutBox {
  std::string geom;
  double clearance = 0.01;  // m
  double influence = 0.05;  // m
  double speed = 0.1;       // m/s, the approach speed allowed at the influence distance
};
ANDP_CONFIG_JSON(KeepOutBox, geom, clearance, influence, speed)

struct TaskSpaceControllerConfig {
  TaskMode mode = TaskMode::kPosition;
  // lambda of the damped least squares. The damping scales the commanded motion by s^2 / (s^2 + lambda^2)
  // along a Jacobian singular direction s (s ~ 0.2 at the start pose): the feedback then trails by that
  // fraction of v / Kp, so it is small (the tracking errors per lambda: docs/measurements.md, the task-space
  // controller). Near singularities the joint velocity clamp bounds the result.
  double damping = 0.01;
  // Near singularities (smallest singular value s_min of J below singular_threshold) the damping rises
  // smoothly: lambda^2 = damping^2 + max_damping^2 (1 - (s_min / singular_threshold)^2) (Maciejewski).
  // The threshold sits below the s_min of the demo goals, so the damping leaves no offset at a goal
  // (docs/measurements.md, the task-space controller).
  double singular_threshold = 0.02;
  double max_damping = 0.05;
  // Anti-windup: the reference stops advancing once it is this far (m / rad) ahead of the achieved pose, so
  // a command the arm cannot follow leaves no offset behind (pushes are still corrected in full).
  double max_position_error = 0.02;
  double max_orientation_error = 0.2;
  // A reference held back (its steps refused by the anti-windup) for this long (s) goes on a leash: each step
  // is taken and the lead shortened back to max_position_error (max_orientation_error), so it turns toward
  // the commanded motion. A lead left frozen where the arm cannot go (the top of the workspace) cancels the
  // feasible part of every later command (docs/measurements.md, the task-space controller's leash). Pushes
  // are corrected in ~1 s, well inside it, so they are still corrected in full.
  double lead_release_time = 2.0;
  double position_gain = 5.0;     // Kp, 1/s, on p_ref - p
  double orientation_gain = 5.0;  // Kr, 1/s, on the log-map orientation error
  double nullspace_gain = 1.0;    // Kn, 1/s, posture term toward nullspace_posture
  JointArray nullspace_posture = kStartPose;
  JointArray velocity_limits = kVelocityLimits;  // rad/s
  // Cartesian speed limits. A twist beyond either is scaled down as a whole (v and w by one factor).
  double max_linear_speed = kMaxLinearSpeed;    // m/s
  double max_angular_speed = kMaxAngularSpeed;  // rad/s
  double joint_limit_margin = 0.02;             // rad kept from each joint limit
  // Deceleration (rad/s^2) a joint must be able to stop with before its limit: the speed toward a limit is
  // at most sqrt(2 joint_braking distance). The Panda's joint acceleration limits are 7.5-20 rad/s^2.
  double joint_braking = 5.0;
  // Keep-out boxes (none by default). The field knows nothing of obstacles; a finger resting on the table
  // holds the hand with friction, short of a goal its open-loop rollout reaches (docs/measurements.md,
  // pouring closed loop).
  std::vector<KeepOutBox> keep_out;
};
ANDP_CONFIG_JSON(TaskSpaceControllerConfig, mode, damping, singular_threshold, max_damping,
                 max_position_error, max_orientation_error, lead_release_time, position_gain,
                 orientation_gain, nullspace_gain, nullspace_posture, velocity_limits, max_linear_speed,
                 max_angular_speed, joint_limit_margin, joint_braking, keep_out)

class TaskSpaceController {
 public:
  TaskSpaceController(const mjModel* model, const PandaIndices& indices,
                      const TaskSpaceControllerConfig& config);

  const TaskSpaceControllerConfig& config() const { return config_; }

  // Captures the current TCP pose as the reference. `data` must have its kinematics computed.
  void reset(const mjData* data);
  // Replaces the orientation reference (kPosition mode holds it): a task whose hand orientation is fixed
  // (the multi-task camera) starts from a perturbed pose and turns back to it. Throws std::invalid_argument
  // unless R is a rotation (orthonormal within 1e-6, det +1).
  void set_orientation_reference(const Eigen::Matrix3d& R);

  // Joint velocities for `twist` ([v; w], world frame, m/s and rad/s; w ignored in kPosition mode) held over
  // the next `dt` seconds. Reads q and the TCP pose from `data` (kinematics must be current), then advances
  // the reference by the (clamped) twist times dt. Returns a reference to an internal vector.
  const Vector7d& compute(const mjData* data, const Vector6d& twist, double dt);

  const Eigen::Vector3d& reference_position() const { return p_ref_; }
  const Eigen::Matrix3d& reference_orientation() const { return R_ref_; }
  const Vector6d& last_task_velocity() const { return xdot_; }  // v + feedback, w + feedback
  // The twist of the last compute() after the Cartesian speed limits (v, w; w = 0 in kPosition mode), and by
  // how much the limits slowed it (1 = not at all, 0.5 = to half its speed).
  const Vector6d& last_command() const { return command_; }
  double last_slowdown() const { return slowdown_; }
  const Vector7d& last_joint_velocity() const { return qd_; }
  double last_min_singular_value() const { return s_min_; }
  // The smallest distance (m) between the arm and a keep-out box at the last compute(), infinity when none is
  // within its influence distance, and how many of those near points the damper bound.
  double last_keep_out_distance() const { return keep_out_distance_; }
  int last_keep_out_active() const { return keep_out_active_; }
  // The joint range minus joint_limit_margin, per joint: where the controller stops each joint.
  const Vector7d& joint_lower() const { return lower_; }
  const Vector7d& joint_upper() const { return upper_; }

 private:
  // The steps of compute(), in order.
  // The twist within the Cartesian speed limits (w = 0 in kPosition mode); sets command_ and slowdown_.
  Vector6d limit_command(const Vector6d& twist);
  // J_ at the TCP, s_min_, and J_pinv_ with the damping raised near singularities.
  void damped_pseudoinverse(const mjData* d);
  // Applies the keep-out damper to qd_ (a few sequential projections, one row per bound point).
  void keep_out(const mjData* d);
  // Clips qd_ so that q stays inside the joint range (minus margin) and can brake before a limit.
  void limit_joint_positions(const Vector7d& q, double dt);
  // Integrates the reference by the command over dt, with the anti-windup and the leash.
  void advance_reference(const Eigen::Vector3d& p, const Eigen::Matrix3d& R, const Vector6d& command,
                         const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r, double dt);

  const mjModel* model_;
  PandaIndices idx_;
  // Keep-out: each (box, arm geom) pair that can collide, the narrow phase's contacts of one pair, and the
  // velocity bounds of one step (row . qd >= bound), all sized at construction.
  struct KeepOutPair {
    int box = -1, arm = -1;
    int entry = -1;          // in config_.keep_out
    bool box_first = false;  // the narrow phase wants the lower geom type first
  };
  struct KeepOutRow {
    Eigen::Matrix<double, 1, 7> row;
    double bound = 0;
  };
  std::vector<KeepOutPair> keep_out_pairs_;
  std::vector<mjContact> keep_out_contacts_;
  std::vector<KeepOutRow> keep_out_rows_;
  double keep_out_distance_ = 0;
  int keep_out_active_ = 0;
  TaskSpaceControllerConfig config_;
  Vector7d lower_, upper_, vmax_, posture_;
  std::vector<mjtNum> jacp_, jacr_;  // 3 x nv, row-major, sized once
  Eigen::Matrix<double, 6, 7> J_;
  Eigen::Matrix<double, 7, 6> J_pinv_;
  Eigen::Matrix<double, 6, 6> A_;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig_;
  Eigen::Vector3d p_ref_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_ref_ = Eigen::Matrix3d::Identity();
  Vector6d xdot_ = Vector6d::Zero();
  Vector6d command_ = Vector6d::Zero();
  double slowdown_ = 1.0;
  Vector7d qd_ = Vector7d::Zero();
  double s_min_ = 0;
  // How long the reference's steps have been refused (s), position and orientation: the leash's clocks.
  double position_hold_time_ = 0, rotation_hold_time_ = 0;
};

}  // namespace andp::sim
