#include "sim/task_space_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "common/so3.hpp"

namespace andp::sim {
TaskSpaceController::TaskSpaceController(const mjModel* model, const PandaIndices& indices,
                                         const TaskSpaceControllerConfig& config)
    : model_(model), idx_(indices), config_(config), jacp_(3 * model->nv), jacr_(3 * model->nv) {
  if (!(config.max_position_error > 0) || !(config.max_orientation_error > 0))
    throw std::runtime_error(
        "TaskSpaceControllerConfig: max_position_error and max_orientation_error must be > 0");
  if (!(config.damping >= 0) || !std::isfinite(config.damping))
    throw std::runtime_error("TaskSpaceControllerConfig.damping must be finite and >= 0, got " +
                             std::to_string(config.damping));
  for (double g :
       {config.position_gain, config.orientation_gain, config.nullspace_gain, config.max_linear_speed,
        config.max_angular_speed, config.joint_limit_margin, config.singular_threshold, config.max_damping,
        config.lead_release_time, config.joint_braking})
    if (!(g >= 0) || !std::isfinite(g))
      throw std::runtime_error("TaskSpaceControllerConfig: gains, speeds and margin must be finite and >= 0");
  for (int i = 0; i < kPandaDof; ++i) {
    if (!(config.velocity_limits[i] > 0))
      throw std::runtime_error("TaskSpaceControllerConfig.velocity_limits[" + std::to_string(i) +
                               "] must be > 0");
    const int j = idx_.joint[i];
    lower_[i] = model->jnt_range[2 * j] + config.joint_limit_margin;
    upper_[i] = model->jnt_range[2 * j + 1] - config.joint_limit_margin;
    vmax_[i] = config.velocity_limits[i];
    posture_[i] = config.nullspace_posture[i];
  }
  keep_out_distance_ = std::numeric_limits<double>::infinity();
  // The arm's geoms: those of the bodies moved by the arm's joints.
  std::vector<int> arm_geoms;
  const int first_body = model->jnt_bodyid[idx_.joint[0]];
  for (int g = 0; g < model->ngeom; ++g) {
    int b = model->geom_bodyid[g];
    while (b > 0 && b != first_body) b = model->body_parentid[b];
    if (b == first_body) arm_geoms.push_back(g);
  }
  for (size_t e = 0; e < config_.keep_out.size(); ++e) {
    const KeepOutBox& entry = config_.keep_out[e];
    const std::string field = "TaskSpaceControllerConfig.keep_out: '" + entry.geom + "'";
    if (!(entry.clearance >= 0) || !(entry.influence > entry.clearance) || !(entry.speed > 0) ||
        !std::isfinite(entry.influence) || !std::isfinite(entry.speed))
      throw std::runtime_error(field + " needs 0 <= clearance < influence and a finite speed > 0");
    const int box = mj_name2id(model, mjOBJ_GEOM, entry.geom.c_str());
    if (box < 0) throw std::runtime_error(field + ": no such geom in the model");
    if (model->geom_type[box] != mjGEOM_BOX) throw std::runtime_error(field + " must be a box geom");
    if (model->body_weldid[model->geom_bodyid[box]] != 0)
      throw std::runtime_error(field + " must belong to a static body (welded to the world)");
    for (size_t f = 0; f < e; ++f)
      if (config_.keep_out[f].geom == entry.geom) throw std::runtime_error(field + " is listed twice");
    // The arm's geoms that can collide with the box.
    for (const int g : arm_geoms) {
      const bool collides = (model->geom_contype[g] & model->geom_conaffinity[box]) ||
                            (model->geom_contype[box] & model->geom_conaffinity[g]);
      if (!collides) continue;
      // MuJoCo's narrow phase takes the lower geom type first.
      const int t_arm = model->geom_type[g];
      if (!mjCOLLISIONFUNC[std::min(t_arm, int{mjGEOM_BOX})][std::max(t_arm, int{mjGEOM_BOX})])
        throw std::runtime_error(field + ": MuJoCo has no distance function for arm geom " +
                                 std::to_string(g) + " (type " + std::to_string(t_arm) + ") against a box");
      keep_out_pairs_.push_back({box, g, static_cast<int>(e), t_arm > mjGEOM_BOX});
    }
  }
  keep_out_contacts_.resize(mjMAXCONPAIR);
  keep_out_rows_.reserve(keep_out_pairs_.size() * mjMAXCONPAIR);
}

void TaskSpaceController::keep_out(const mjData* d) {
  keep_out_active_ = 0;
  keep_out_distance_ = std::numeric_limits<double>::infinity();
  keep_out_rows_.clear();  // keeps its capacity: no allocation here
  const int nv = model_->nv;
  // The arm's points within the influence distance of a box: MuJoCo's own narrow phase with the influence
  // as margin gives each pair's nearest points and the normal between them (exact for the arm's capsules and
  // boxes; a sampled surface missed a box edge crossing a thin wall between its samples).
  for (const KeepOutPair& pair : keep_out_pairs_) {
    const KeepOutBox& entry = config_.keep_out[pair.entry];
    const double ds = entry.clearance, di = entry.influence;
    const int g1 = pair.box_first ? pair.box : pair.arm, g2 = pair.box_first ? pair.arm : pair.box;
    const double centres = (Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * g1) -
                            Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * g2))
                               .norm();
    if (centres > model_->geom_rbound[g1] + model_->geom_rbound[g2] + di) continue;  // bounding spheres apart
    const int n = mjCOLLISIONFUNC[model_->geom_type[g1]][model_->geom_type[g2]](
        model_, d, keep_out_contacts_.data(), g1, g2, di);
    for (int k = 0; k < n; ++k) {
      const mjContact& con = keep_out_contacts_[k];
      if (!(con.dist < di)) continue;
      keep_out_distance_ = std::min(keep_out_distance_, con.dist);
      // frame[0..2] points from g1 to g2; `away` from the box to the arm. The contact point lies between the
      // surfaces on that normal, so the arm body's velocity there has the arm surface's normal component.
      const double sign = pair.box_first ? 1.0 : -1.0;
      mj_jac(model_, d, jacp_.data(), nullptr, con.pos, model_->geom_bodyid[pair.arm]);
      KeepOutRow r;
      for (int i = 0; i < kPandaDof; ++i) {
        const int col = idx_.dof[i];
        r.row[i] = sign * (con.frame[0] * jacp_[col] + con.frame[1] * jacp_[nv + col] +
                           con.frame[2] * jacp_[2 * nv + col]);
      }
      r.bound = -entry.speed * (con.dist - ds) / (di - ds);
      keep_out_rows_.push_back(r);
    }
  }
  // Sequential projections of qd_ onto each bound (a few sweeps settle the handful of rows).
  for (int sweep = 0; sweep < 3; ++sweep) {
    for (const KeepOutRow& r : keep_out_rows_) {
      const double speed = r.row.dot(qd_), norm2 = r.row.squaredNorm();
      if (speed >= r.bound || norm2 < 1e-12) continue;
      qd_ += r.row.transpose() * ((r.bound - speed) / norm2);
      if (sweep == 0) ++keep_out_active_;
    }
  }
}

void TaskSpaceController::reset(const mjData* d) {
  const int s = idx_.tcp_site;
  p_ref_ = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * s);
  R_ref_ = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * s);
  xdot_.setZero();
  command_.setZero();
  slowdown_ = 1.0;
  position_hold_time_ = rotation_hold_time_ = 0;
  qd_.setZero();
}

void TaskSpaceController::set_orientation_reference(const Eigen::Matrix3d& R) {
  if (!R.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      R.determinant() < 0)
    throw std::invalid_argument("task-space controller: the orientation reference is not a rotation matrix");
  R_ref_ = R;
}

Vector6d TaskSpaceController::limit_command(const Vector6d& twist) {
  // One factor for the whole twist, so a too-fast command is the same motion slowed down (a time rescaling
  // of the policy's flow: same path, same decrease of its Lyapunov function). Clamping v and w apart turns a
  // fast 6-D command into another direction (docs/measurements.md, the task-space controller).
  Eigen::Vector3d v = twist.head<3>();
  Eigen::Vector3d w =
      config_.mode == TaskMode::kTwist ? Eigen::Vector3d(twist.tail<3>()) : Eigen::Vector3d::Zero();
  if (!v.allFinite() || !w.allFinite()) {  // never integrate NaN into the reference: hold position instead
    v.setZero();
    w.setZero();
  }
  const double vn = v.norm(), wn = w.norm();
  double slow = 1.0;
  if (vn > config_.max_linear_speed) slow = std::min(slow, config_.max_linear_speed / vn);
  if (wn > config_.max_angular_speed) slow = std::min(slow, config_.max_angular_speed / wn);
  v *= slow;
  w *= slow;
  command_ << v, w;
  slowdown_ = slow;
  return command_;
}

void TaskSpaceController::damped_pseudoinverse(const mjData* d) {
  mj_jacSite(model_, d, jacp_.data(), jacr_.data(), idx_.tcp_site);
  const int nv = model_->nv;
  for (int i = 0; i < kPandaDof; ++i) {
    const int c = idx_.dof[i];
    for (int r = 0; r < 3; ++r) {
      J_(r, i) = jacp_[r * nv + c];
      J_(r + 3, i) = jacr_[r * nv + c];
    }
  }
  A_.noalias() = J_ * J_.transpose();
  eig_.compute(A_, Eigen::EigenvaluesOnly);
  s_min_ = std::sqrt(std::max(0.0, eig_.eigenvalues()[0]));
  double lambda2 = config_.damping * config_.damping;
  if (s_min_ < config_.singular_threshold) {
    const double r = s_min_ / config_.singular_threshold;
    lambda2 += config_.max_damping * config_.max_damping * (1 - r * r);
  }
  A_.diagonal().array() += lambda2;
  J_pinv_.noalias() = J_.transpose() * A_.llt().solve(Eigen::Matrix<double, 6, 6>::Identity());
}

void TaskSpaceController::limit_joint_positions(const Vector7d& q, double dt) {
  // Never command a step past the range (minus margin), and approach a limit no faster than the joint can
  // stop within the distance left (braking at joint_braking rad/s^2): a joint arriving at full speed
  // overshoots its limit by the servo's lag and inertia (docs/measurements.md, the task-space controller).
  if (!(dt > 0)) return;
  const double a = config_.joint_braking;
  for (int i = 0; i < kPandaDof; ++i) {
    const double up = upper_[i] - q[i], down = q[i] - lower_[i];
    const double hi = up > 0 ? std::min(up / dt, std::sqrt(2 * a * up)) : 0.0;
    const double lo = down > 0 ? std::min(down / dt, std::sqrt(2 * a * down)) : 0.0;
    qd_[i] = std::clamp(qd_[i], -lo, hi);
  }
}

void TaskSpaceController::advance_reference(const Eigen::Vector3d& p, const Eigen::Matrix3d& R,
                                            const Vector6d& command, const Eigen::Vector3d& e_p,
                                            const Eigen::Vector3d& e_r, double dt) {
  // Conditional integration (anti-windup): the reference does not run further ahead of the arm than
  // max_*_error, so a command the arm cannot follow (workspace boundary, limits, contact) leaves no offset
  // behind; a push (the arm moving away from the reference) is still fully corrected.
  // A reference held back for longer than lead_release_time goes on a leash: each step is taken and the lead
  // shortened back to max_*_error, so that it turns toward the commanded motion instead of pointing, frozen,
  // where the arm cannot go. The clock runs while steps are refused, whatever the lead's length: a lead held
  // just inside max_position_error froze for good when the clock ran only beyond it (docs/measurements.md,
  // the task-space controller's leash).
  const Eigen::Vector3d v = command.head<3>(), w = command.tail<3>();
  const Eigen::Vector3d p_next = p_ref_ + v * dt;
  const double e_next = (p_next - p).norm();
  const bool hold_position = e_next > config_.max_position_error && e_next > e_p.norm();
  position_hold_time_ = hold_position ? position_hold_time_ + dt : 0.0;
  if (!hold_position)
    p_ref_ = p_next;
  else if (position_hold_time_ > config_.lead_release_time)
    p_ref_ = p + (p_next - p) * (config_.max_position_error / e_next);
  if (config_.mode != TaskMode::kTwist) return;
  const Eigen::Matrix3d R_next = so3_exp_via_angle_axis(w * dt) * R_ref_;
  const Eigen::Vector3d r_lead = so3_log_via_quaternion(R_next * R.transpose());
  const double r_next = r_lead.norm();
  const bool hold_rotation = r_next > config_.max_orientation_error && r_next > e_r.norm();
  rotation_hold_time_ = hold_rotation ? rotation_hold_time_ + dt : 0.0;
  if (!hold_rotation)
    R_ref_ = R_next;
  else if (rotation_hold_time_ > config_.lead_release_time)
    R_ref_ = so3_exp_via_angle_axis(r_lead * (config_.max_orientation_error / r_next)) * R;
}

const Vector7d& TaskSpaceController::compute(const mjData* d, const Vector6d& twist, double dt) {
  const int s = idx_.tcp_site;
  const Eigen::Map<const Eigen::Vector3d> p(d->site_xpos + 3 * s);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->site_xmat + 9 * s);
  const Vector6d command = limit_command(twist);

  const Eigen::Vector3d e_p = p_ref_ - p;
  const Eigen::Vector3d e_r = so3_log_via_quaternion(R_ref_ * R.transpose());
  xdot_.head<3>() = command.head<3>() + config_.position_gain * e_p;
  xdot_.tail<3>() = command.tail<3>() + config_.orientation_gain * e_r;

  damped_pseudoinverse(d);
  Vector7d q;
  for (int i = 0; i < kPandaDof; ++i) q[i] = d->qpos[idx_.qpos[i]];
  const Vector7d posture = config_.nullspace_gain * (posture_ - q);
  qd_.noalias() = J_pinv_ * xdot_;
  qd_.noalias() += posture - J_pinv_ * (J_ * posture);

  // Velocity limits: uniform scaling keeps the task-space direction.
  keep_out(d);  // before the scaling, which keeps a bounded approach bounded
  const double scale = (qd_.cwiseAbs().array() / vmax_.array()).maxCoeff();
  if (scale > 1) qd_ /= scale;
  limit_joint_positions(q, dt);
  advance_reference(p, R, command, e_p, e_r, dt);
  return qd_;
}

}  // namespace andp::sim
