#include "sim/task_space_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace andp::sim {
namespace {

// Rotation vector of R (log map), no allocation.
Eigen::Vector3d log_map(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Rotation matrix of the rotation vector w (exp map).
Eigen::Matrix3d exp_map(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Signed distance of point x to the axis-aligned box (centre c, half sizes h) and the unit outward direction
// from the box to x (inside: toward the nearest face).
double box_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& c, const Eigen::Vector3d& h,
                    Eigen::Vector3d& normal) {
  const Eigen::Vector3d local = x - c;
  const Eigen::Vector3d q = local.cwiseAbs() - h;
  if ((q.array() > 0).any()) {
    const Eigen::Vector3d outside = q.cwiseMax(0.0);
    const double dist = outside.norm();
    for (int k = 0; k < 3; ++k) normal[k] = local[k] < 0 ? -outside[k] : outside[k];
    normal /= dist;
    return dist;
  }
  int face = 0;
  q.maxCoeff(&face);  // the least negative: the nearest face
  normal.setZero();
  normal[face] = local[face] < 0 ? -1.0 : 1.0;
  return q[face];
}

// Up to 8 sample points of geom g (world frame) and the radius to subtract from their distances: a box's
// corners (radius 0), a capsule's segment ends and middle, a sphere's centre; any other type its bounding
// sphere. Returns the number of points.
int geom_samples(const mjModel* m, const mjData* d, int g, Eigen::Vector3d* points, double* radius) {
  const Eigen::Map<const Eigen::Vector3d> c(d->geom_xpos + 3 * g);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g);
  const mjtNum* size = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_BOX: {
      int n = 0;
      for (int sx = -1; sx <= 1; sx += 2)
        for (int sy = -1; sy <= 1; sy += 2)
          for (int sz = -1; sz <= 1; sz += 2)
            points[n++] = c + R * Eigen::Vector3d(sx * size[0], sy * size[1], sz * size[2]);
      *radius = 0;
      return n;
    }
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER: {
      const Eigen::Vector3d axis = R.col(2) * size[1];
      points[0] = c - axis;
      points[1] = c;
      points[2] = c + axis;
      *radius = size[0];
      return 3;
    }
    case mjGEOM_SPHERE:
      points[0] = c;
      *radius = size[0];
      return 1;
    default:
      points[0] = c;
      *radius = m->geom_rbound[g];
      return 1;
  }
}

}  // namespace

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
  if (!config.keep_out_geom.empty()) {
    if (!(config.keep_out_clearance >= 0) || !(config.keep_out_influence > config.keep_out_clearance) ||
        !(config.keep_out_speed > 0) || !std::isfinite(config.keep_out_influence) ||
        !std::isfinite(config.keep_out_speed))
      throw std::runtime_error(
          "TaskSpaceControllerConfig: keep_out needs 0 <= clearance < influence and a finite speed > 0");
    const int box = mj_name2id(model, mjOBJ_GEOM, config.keep_out_geom.c_str());
    if (box < 0)
      throw std::runtime_error("TaskSpaceControllerConfig.keep_out_geom: no geom '" + config.keep_out_geom +
                               "' in the model");
    if (model->geom_type[box] != mjGEOM_BOX || model->geom_bodyid[box] != 0)
      throw std::runtime_error("TaskSpaceControllerConfig.keep_out_geom: '" + config.keep_out_geom +
                               "' must be a box geom of the world body");
    const mjtNum* quat = model->geom_quat + 4 * box;
    if (std::abs(std::abs(quat[0]) - 1) > 1e-9)
      throw std::runtime_error("TaskSpaceControllerConfig.keep_out_geom: '" + config.keep_out_geom +
                               "' must be axis-aligned");
    box_center_ = Eigen::Map<const Eigen::Vector3d>(model->geom_pos + 3 * box);
    box_half_ = Eigen::Map<const Eigen::Vector3d>(model->geom_size + 3 * box);
    // The arm's geoms (bodies moved by the arm's joints) that can collide with the box.
    const int first_body = model->jnt_bodyid[idx_.joint[0]];
    for (int g = 0; g < model->ngeom; ++g) {
      int b = model->geom_bodyid[g];
      while (b > 0 && b != first_body) b = model->body_parentid[b];
      if (b != first_body) continue;
      const bool collides = (model->geom_contype[g] & model->geom_conaffinity[box]) ||
                            (model->geom_contype[box] & model->geom_conaffinity[g]);
      if (collides) keep_out_geoms_.push_back(g);
    }
  }
}

void TaskSpaceController::keep_out(const mjData* d) {
  keep_out_active_ = 0;
  keep_out_distance_ = std::numeric_limits<double>::infinity();
  if (keep_out_geoms_.empty()) return;
  const double ds = config_.keep_out_clearance, di = config_.keep_out_influence;
  const int nv = model_->nv;
  Eigen::Vector3d points[8], normal;
  Eigen::Matrix<double, 1, 7> row;
  // Sequential projections onto each bound (a few sweeps settle the handful of points near the box).
  for (int sweep = 0; sweep < 3; ++sweep) {
    for (const int g : keep_out_geoms_) {
      double radius = 0;
      const int n = geom_samples(model_, d, g, points, &radius);
      for (int k = 0; k < n; ++k) {
        const double dist = box_distance(points[k], box_center_, box_half_, normal) - radius;
        if (sweep == 0) keep_out_distance_ = std::min(keep_out_distance_, dist);
        if (dist >= di) continue;
        mj_jac(model_, d, jacp_.data(), nullptr, points[k].data(), model_->geom_bodyid[g]);
        for (int i = 0; i < kPandaDof; ++i) {
          const int c = idx_.dof[i];
          row[i] = normal[0] * jacp_[c] + normal[1] * jacp_[nv + c] + normal[2] * jacp_[2 * nv + c];
        }
        const double bound = -config_.keep_out_speed * (dist - ds) / (di - ds);
        const double speed = row.dot(qd_), norm2 = row.squaredNorm();
        if (speed >= bound || norm2 < 1e-12) continue;
        qd_ += row.transpose() * ((bound - speed) / norm2);
        if (sweep == 0) ++keep_out_active_;
      }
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

const Vector7d& TaskSpaceController::compute(const mjData* d, const Vector6d& twist, double dt) {
  const int s = idx_.tcp_site;
  const Eigen::Map<const Eigen::Vector3d> p(d->site_xpos + 3 * s);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->site_xmat + 9 * s);

  // Clamp the command to the Cartesian limits, keeping its direction: one factor for the whole twist, so a
  // too-fast command is the same motion slowed down (a time rescaling of the policy's flow: same path, same
  // decrease of its Lyapunov function). Clamping v and w apart turned a fast 6-D command into another
  // direction -- measured on the pouring sweep: the field asked for 5 rad/s, the arm turned at 2.5 rad/s
  // while translating at full speed, left the field's path and ended at a joint limit 0.1-0.9 m off.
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

  const Eigen::Vector3d e_p = p_ref_ - p;
  const Eigen::Vector3d e_r = log_map(R_ref_ * R.transpose());
  xdot_.head<3>() = v + config_.position_gain * e_p;
  xdot_.tail<3>() = w + config_.orientation_gain * e_r;

  mj_jacSite(model_, d, jacp_.data(), jacr_.data(), s);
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

  Vector7d q;
  for (int i = 0; i < kPandaDof; ++i) q[i] = d->qpos[idx_.qpos[i]];
  const Vector7d posture = config_.nullspace_gain * (posture_ - q);
  qd_.noalias() = J_pinv_ * xdot_;
  qd_.noalias() += posture - J_pinv_ * (J_ * posture);

  // Velocity limits: uniform scaling keeps the task-space direction.
  keep_out(d);  // before the scaling, which keeps a bounded approach bounded
  const double scale = (qd_.cwiseAbs().array() / vmax_.array()).maxCoeff();
  if (scale > 1) qd_ /= scale;
  // Position limits: never command a step past the range (minus margin), and approach a limit no faster than
  // the joint can stop within the distance left (braking at joint_braking rad/s^2): a joint arriving at full
  // speed overshot its limit by the servo's lag and inertia (measured: 0.03 rad on the bare arm, up to
  // 0.12 rad with the pouring cup).
  if (dt > 0) {
    const double a = config_.joint_braking;
    for (int i = 0; i < kPandaDof; ++i) {
      const double up = upper_[i] - q[i], down = q[i] - lower_[i];
      const double hi = up > 0 ? std::min(up / dt, std::sqrt(2 * a * up)) : 0.0;
      const double lo = down > 0 ? std::min(down / dt, std::sqrt(2 * a * down)) : 0.0;
      qd_[i] = std::clamp(qd_[i], -lo, hi);
    }
  }

  // Conditional integration (anti-windup): the reference does not run further ahead of the arm than
  // max_*_error, so a command the arm cannot follow (workspace boundary, limits, contact) leaves no offset
  // behind; a push (the arm moving away from the reference) is still fully corrected.
  // A reference held back for longer than lead_release_time goes on a leash: each step is taken and the lead
  // shortened back to max_*_error, so that it turns toward the commanded motion instead of pointing, frozen,
  // where the arm cannot go. The clock runs while steps are refused, whatever the lead's length: a lead held
  // just inside max_position_error froze for good when the clock ran only beyond it (measured: a multi-task
  // run stood 0.25 m from its goal for 12 s at the fixed-orientation workspace boundary, the frozen lead
  // cancelling the feasible part of the field's command).
  const Eigen::Vector3d p_next = p_ref_ + v * dt;
  const double e_next = (p_next - p).norm();
  const bool hold_position = e_next > config_.max_position_error && e_next > e_p.norm();
  position_hold_time_ = hold_position ? position_hold_time_ + dt : 0.0;
  if (!hold_position)
    p_ref_ = p_next;
  else if (position_hold_time_ > config_.lead_release_time)
    p_ref_ = p + (p_next - p) * (config_.max_position_error / e_next);
  if (config_.mode == TaskMode::kTwist) {
    const Eigen::Matrix3d R_next = exp_map(w * dt) * R_ref_;
    const Eigen::Vector3d r_lead = log_map(R_next * R.transpose());
    const double r_next = r_lead.norm();
    const bool hold_rotation = r_next > config_.max_orientation_error && r_next > e_r.norm();
    rotation_hold_time_ = hold_rotation ? rotation_hold_time_ + dt : 0.0;
    if (!hold_rotation)
      R_ref_ = R_next;
    else if (rotation_hold_time_ > config_.lead_release_time)
      R_ref_ = exp_map(r_lead * (config_.max_orientation_error / r_next)) * R;
  }
  return qd_;
}

}  // namespace andp::sim
