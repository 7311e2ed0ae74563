#pragma once
// The simulated Panda under task-space velocity control: physics at the model's timestep (models/panda.xml:
// 1 ms, implicit), the controller at a fixed control rate (100 Hz default) with zero-order hold.
//
// Within one control period the joint velocity qd computed at its start is held; the servo target ramps
// q_ref += qd dt_physics and the actuators get ctrl = q_ref + ((kv + damping) / kp) qd (velocity
// feed-forward through the position servo, so no lag). Gravity and Coriolis forces are cancelled each
// physics step (qfrc_applied = qfrc_bias of the current state: mj_step1, set, mj_step2).
//
// Servo damping: the servo's -kv qdot term lives in the actuator (biasprm), which only the implicit
// integrator integrates implicitly; explicit Euler is unstable there (kv dt / armature = 4 at 2 ms). With
// servo_damping_in_joints the sim moves kv into the joint damping, which Euler integrates implicitly, for
// its lifetime (the destructor puts it back). The actuator's force range would then clamp the feed-forward
// that compensates the moved damping (the arm crawled at half the commanded speed), so the range is lifted
// and the Panda's torque limit is applied in code to the servo torque kp (ctrl - q) - kv qdot, as the
// actuator did before.
//
// State access: observe() makes the kinematics (site/body poses, velocities) match qpos/qvel at time(); all
// getters read that. control_step() observes first, so the state a caller read before control_step() is
// exactly the state the command was computed from (same instant).
// control_step() does not allocate.
#include <array>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/config_json.hpp"
#include "sim/panda.hpp"
#include "sim/perturbation.hpp"
#include "sim/scene.hpp"
#include "sim/task_space_controller.hpp"

namespace andp::sim {

struct PandaSimConfig {
  double control_dt = 0.01;          // s; must be a whole multiple of the model's timestep
  bool gravity_compensation = true;  // qfrc_applied = qfrc_bias (gravity + Coriolis) on the 7 arm dofs only
  TaskSpaceControllerConfig controller;
  // Each servo's kv in the joint damping instead of the actuator, for the Euler integrator (see above).
  bool servo_damping_in_joints = false;
  // Anti-windup of the joint targets: q_ref stays within torque_limit / kp of q, the lead at which the servo
  // already gives its full torque. Without it a joint blocked by a contact kept integrating its target; on
  // release the stored lead threw the arm at 4-7 rad/s (measured in a pouring run whose hand pressed on the
  // table). Needs each actuator's torque limit (forcerange).
  bool joint_reference_anti_windup = false;
};
ANDP_CONFIG_JSON(PandaSimConfig, control_dt, gravity_compensation, controller, servo_damping_in_joints,
                 joint_reference_anti_windup)

class PandaSim {
 public:
  // Uses the scene's model and data (the scene must outlive the sim). Throws if the scene has no Panda or
  // control_dt is not a positive multiple of the physics timestep, or, with servo_damping_in_joints, if
  // the servos have no kv left to move (another sim holds the scene) or no torque limit.
  PandaSim(Scene& scene, const PandaSimConfig& config = {});
  ~PandaSim();
  PandaSim(const PandaSim&) = delete;
  PandaSim& operator=(const PandaSim&) = delete;

  const PandaSimConfig& config() const { return config_; }
  const PandaIndices& indices() const { return idx_; }
  const mjModel* model() const { return m_; }
  const mjData* data() const { return d_; }
  mjData* mutable_data() { return d_; }
  int physics_steps_per_control() const { return substeps_; }

  // mj_resetData, q = `q`, zero velocity, time 0, servo targets = q, controller reference = current pose.
  void reset(const JointArray& q = kStartPose);
  // After reset(): the hand orientation the controller holds (kPosition mode), instead of the start pose's.
  void set_orientation_reference(const Eigen::Matrix3d& R) { controller_.set_orientation_reference(R); }
  // Pushes applied each physics step (nullptr: none). Not owned.
  void set_perturbation(const Perturbation* perturbation) { perturbation_ = perturbation; }

  // Brings kinematics and velocities up to date with the state (cheap when already current).
  void observe();
  // One control period with the twist held: [v; w] world frame (w ignored in kPosition mode).
  void control_step(const Vector6d& twist);
  void control_step_linear(const Eigen::Vector3d& linear_velocity);  // twist [v; 0]

  double time() const { return d_->time; }
  Vector7d joint_positions() const;
  Vector7d joint_velocities() const;
  // After observe(): TCP pose and twist [v; w] (world frame, about the TCP).
  Eigen::Vector3d tcp_position() const;
  Eigen::Matrix3d tcp_rotation() const;
  Eigen::Quaterniond tcp_orientation() const;
  Vector6d tcp_velocity() const;
  const TaskSpaceController& controller() const { return controller_; }
  const Vector7d& joint_reference() const { return q_ref_; }

 private:
  void physics_substep(bool already_step1);

  Scene& scene_;
  mjModel* m_;
  mjData* d_;
  PandaSimConfig config_;
  PandaIndices idx_;
  TaskSpaceController controller_;
  const Perturbation* perturbation_ = nullptr;
  int substeps_ = 1;
  bool kinematics_current_ = false;
  Vector7d q_ref_ = Vector7d::Zero();
  Vector7d qd_cmd_ = Vector7d::Zero();
  Vector7d feedforward_ = Vector7d::Zero();  // (kv + damping) / kp per joint, seconds
  // servo_damping_in_joints: the moved kv, and the torque limit per joint (applied in code; also the lead
  // bound torque_limit / kp of joint_reference_anti_windup).
  Vector7d moved_kv_ = Vector7d::Zero(), kp_ = Vector7d::Zero(), torque_limit_ = Vector7d::Zero();
};

}  // namespace andp::sim
