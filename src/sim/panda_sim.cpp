#include "sim/panda_sim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace andp::sim {

PandaSim::PandaSim(Scene& scene, const PandaSimConfig& config)
    : scene_(scene),
      m_(scene.model()),
      d_(scene.data()),
      config_(config),
      idx_(PandaIndices::find(scene)),
      controller_(scene.model(), idx_, config.controller) {
  const double dt = m_->opt.timestep;
  const double ratio = config.control_dt / dt;
  if (!(config.control_dt > 0) || !std::isfinite(ratio) || std::abs(ratio - std::round(ratio)) > 1e-6 ||
      std::round(ratio) < 1)
    throw std::runtime_error("PandaSimConfig.control_dt = " + std::to_string(config.control_dt) +
                             " s is not a positive multiple of the timestep " + std::to_string(dt) +
                             " s of scene '" + scene.path() + "'");
  substeps_ = static_cast<int>(std::round(ratio));
  for (int i = 0; i < kPandaDof; ++i) {
    const int a = idx_.actuator[i];
    const double kp = m_->actuator_gainprm[a * mjNGAIN];
    const double kv = -m_->actuator_biasprm[a * mjNBIAS + 2];
    if (m_->actuator_biastype[a] != mjBIAS_AFFINE || !(kp > 0) ||
        std::abs(m_->actuator_biasprm[a * mjNBIAS + 1] + kp) > 1e-9 * kp)
      throw std::runtime_error("scene '" + scene.path() + "': actuator" + std::to_string(i + 1) +
                               " is not a position servo (general, biastype affine, biasprm 0 -kp -kv)");
    feedforward_[i] = (kv + m_->dof_damping[idx_.dof[i]]) / kp;
    kp_[i] = kp;
  }
  if (m_->opt.integrator == mjINT_EULER && !config.servo_damping_in_joints)
    throw std::runtime_error(
        "scene '" + scene.path() +
        "' integrates with Euler, which integrates the servos' kv explicitly (unstable at "
        "the Panda's gains): set PandaSimConfig::servo_damping_in_joints");
  if (config.servo_damping_in_joints || config.joint_reference_anti_windup) {
    for (int i = 0; i < kPandaDof; ++i) {
      const int a = idx_.actuator[i];
      const double limit = std::min(-m_->actuator_forcerange[2 * a], m_->actuator_forcerange[2 * a + 1]);
      if (!m_->actuator_forcelimited[a] || !(limit > 0))
        throw std::runtime_error("scene '" + scene.path() + "': actuator" + std::to_string(i + 1) +
                                 " has no symmetric torque limit (forcerange) for servo_damping_in_joints or "
                                 "joint_reference_anti_windup (is another PandaSim with "
                                 "servo_damping_in_joints using this scene?)");
      torque_limit_[i] = limit;
    }
  }
  if (config.servo_damping_in_joints) {
    for (int i = 0; i < kPandaDof; ++i) {
      const int a = idx_.actuator[i];
      const double kv = -m_->actuator_biasprm[a * mjNBIAS + 2];
      if (!(kv > 0))
        throw std::runtime_error("scene '" + scene.path() + "': actuator" + std::to_string(i + 1) +
                                 " has no kv to move into the joint damping (is another PandaSim with "
                                 "servo_damping_in_joints using this scene?)");
      moved_kv_[i] = kv;
      m_->actuator_biasprm[a * mjNBIAS + 2] = 0;
      m_->dof_damping[idx_.dof[i]] += kv;
      m_->actuator_forcelimited[a] = 0;  // the limit is applied in physics_substep
    }
  }
  reset();
}

PandaSim::~PandaSim() {
  if (!config_.servo_damping_in_joints) return;
  for (int i = 0; i < kPandaDof; ++i) {
    const int a = idx_.actuator[i];
    m_->actuator_biasprm[a * mjNBIAS + 2] = -moved_kv_[i];
    m_->dof_damping[idx_.dof[i]] -= moved_kv_[i];
    m_->actuator_forcelimited[a] = 1;
  }
}

void PandaSim::reset(const JointArray& q) {
  mj_resetData(m_, d_);
  for (int i = 0; i < kPandaDof; ++i) d_->qpos[idx_.qpos[i]] = q[i];
  q_ref_ = to_vector(q);
  qd_cmd_.setZero();
  for (int i = 0; i < kPandaDof; ++i) d_->ctrl[idx_.actuator[i]] = q_ref_[i];
  kinematics_current_ = false;
  observe();
  controller_.reset(d_);
}

void PandaSim::observe() {
  if (kinematics_current_) return;
  mj_step1(m_, d_);  // position and velocity stages (kinematics, cvel, qfrc_bias) of the current state
  kinematics_current_ = true;
}

void PandaSim::physics_substep(bool already_step1) {
  if (!already_step1) mj_step1(m_, d_);
  const double dt = m_->opt.timestep;
  for (int i = 0; i < kPandaDof; ++i) {
    // The controller keeps the commanded step inside the range as seen from q, but q trails q_ref (load,
    // contacts), so the integrated target could run past the limit and press the joint through MuJoCo's soft
    // limit. A safeguard: in the tests measured so far the target stayed within 2e-4 rad of the range; the
    // overshoot of the joints themselves (0.03 rad) was inertia, which the controller's braking bound
    // removes. The target stops at the controller's range, or where it already is if it started outside.
    const Vector7d& lower = controller_.joint_lower();
    const Vector7d& upper = controller_.joint_upper();
    const double next = q_ref_[i] + qd_cmd_[i] * dt;
    q_ref_[i] = std::clamp(next, std::min(lower[i], q_ref_[i]), std::max(upper[i], q_ref_[i]));
    const double feedforward = q_ref_[i] == next ? feedforward_[i] * qd_cmd_[i] : 0.0;
    // The velocity feed-forward stays: it cancels the damping, it is not the stored lead.
    const double q = d_->qpos[idx_.qpos[i]];
    if (config_.joint_reference_anti_windup) {
      const double max_lead = torque_limit_[i] / kp_[i];  // the lead of the full torque
      q_ref_[i] = std::clamp(q_ref_[i], q - max_lead, q + max_lead);
    }
    double ctrl = q_ref_[i] + feedforward;
    if (config_.servo_damping_in_joints) {
      // The servo torque the actuator would have produced, kp (ctrl - q) - kv qdot, within the Panda's limit;
      // the joint damping then adds -kv qdot (implicitly), so the actuator supplies the rest.
      const double qd = d_->qvel[idx_.dof[i]];
      const double torque = kp_[i] * (ctrl - q) - moved_kv_[i] * qd;
      const double limited = std::clamp(torque, -torque_limit_[i], torque_limit_[i]);
      if (limited != torque) ctrl = q + (limited + moved_kv_[i] * qd) / kp_[i];
    }
    d_->ctrl[idx_.actuator[i]] = ctrl;
  }
  // Only the arm's joints: other bodies of the scene (free objects, particles) must feel gravity.
  if (config_.gravity_compensation)
    for (int i = 0; i < kPandaDof; ++i) d_->qfrc_applied[idx_.dof[i]] = d_->qfrc_bias[idx_.dof[i]];
  if (perturbation_) perturbation_->apply(m_, d_, idx_.hand_body, d_->time);
  mj_step2(m_, d_);
}

void PandaSim::control_step(const Vector6d& twist) {
  observe();
  qd_cmd_ = controller_.compute(d_, twist, config_.control_dt);
  for (int k = 0; k < substeps_; ++k) physics_substep(k == 0);
  kinematics_current_ = false;
}

void PandaSim::control_step_linear(const Eigen::Vector3d& linear_velocity) {
  Vector6d twist;
  twist << linear_velocity, 0, 0, 0;
  control_step(twist);
}

Vector7d PandaSim::joint_positions() const {
  Vector7d q;
  for (int i = 0; i < kPandaDof; ++i) q[i] = d_->qpos[idx_.qpos[i]];
  return q;
}

Vector7d PandaSim::joint_velocities() const {
  Vector7d v;
  for (int i = 0; i < kPandaDof; ++i) v[i] = d_->qvel[idx_.dof[i]];
  return v;
}

Eigen::Vector3d PandaSim::tcp_position() const {
  return Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * idx_.tcp_site);
}

Eigen::Matrix3d PandaSim::tcp_rotation() const {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d_->site_xmat + 9 * idx_.tcp_site);
}

Eigen::Quaterniond PandaSim::tcp_orientation() const { return Eigen::Quaterniond(tcp_rotation()); }

Vector6d PandaSim::tcp_velocity() const {
  mjtNum v[6];  // [angular; linear], world-oriented, about the site
  mj_objectVelocity(m_, d_, mjOBJ_SITE, idx_.tcp_site, v, 0);
  Vector6d out;
  out << v[3], v[4], v[5], v[0], v[1], v[2];
  return out;
}

}  // namespace andp::sim
