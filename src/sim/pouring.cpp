#include "sim/pouring.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "common/so3.hpp"
#include "sim/panda.hpp"

namespace andp::sim {
namespace {

// The part of `text` between the end of the <mujoco ...> start tag and </mujoco>.
std::string mujoco_body(const std::string& text, const std::string& file) {
  const std::regex open_re("<mujoco\\b[^>]*>");
  std::smatch m;
  if (!std::regex_search(text, m, open_re)) throw std::runtime_error("'" + file + "': no <mujoco> element");
  const size_t begin = m.position(0) + m.length(0);
  const size_t end = text.rfind("</mujoco>");
  if (end == std::string::npos || end < begin)
    throw std::runtime_error("'" + file + "': no closing </mujoco>");
  return text.substr(begin, end - begin);
}

double minimum_jerk(double s) {
  if (s <= 0) return 0;
  if (s >= 1) return 1;
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }

Eigen::Matrix3d slerp(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double s) {
  const Eigen::Quaterniond qa(a), qb(b);
  return qa.slerp(s, qb).toRotationMatrix();
}

}  // namespace

std::string build_pouring_xml(const PouringSceneConfig& c) {
  namespace fs = std::filesystem;
  const std::string& tpl_path = c.template_path;
  if (c.num_particles < 1 || c.num_particles > 200)
    throw std::runtime_error("PouringSceneConfig.num_particles = " + std::to_string(c.num_particles) +
                             " outside 1..200");
  if (!(c.particle_radius > 0) || !(c.particle_mass > 0) || !(c.particle_friction > 0) ||
      !(c.particle_solref_timeconst > 0))
    throw std::runtime_error("PouringSceneConfig: particle radius, mass, friction and solref must be > 0");
  std::string text = read_text(tpl_path, "pouring scene template");

  // Markers are searched from the root element on: the header comment quotes them.
  const size_t root = text.find("<mujoco");
  if (root == std::string::npos)
    throw std::runtime_error("pouring scene template '" + tpl_path + "': no <mujoco> element");
  const std::regex include_re("<include\\s+file\\s*=\\s*\"([^\"]+)\"\\s*/>");
  std::smatch inc;
  if (!std::regex_search(text.cbegin() + root, text.cend(), inc, include_re))
    throw std::runtime_error("pouring scene template '" + tpl_path +
                             "': no <include file=\"...\"/> of the Panda");
  const fs::path panda_path = fs::path(tpl_path).parent_path() / inc[1].str();
  const size_t inc_pos = root + inc.position(0), inc_len = inc.length(0);
  std::string panda =
      mujoco_body(read_text(panda_path, "Panda model (included by '" + tpl_path + "')"), panda_path.string());
  // The template's <option> governs (particle settings); MJCF would otherwise merge both.
  panda = std::regex_replace(panda, std::regex("<option\\b[^>]*/>"), "");

  const std::string cup_begin = "<!-- cup:begin", cup_end = "<!-- cup:end -->";
  const size_t cb = text.find(cup_begin, root), ce = text.find(cup_end, root);
  if (cb == std::string::npos || ce == std::string::npos || ce < cb)
    throw std::runtime_error("pouring scene template '" + tpl_path + "': no '" + cup_begin + " ... " +
                             cup_end + "' block");
  const size_t cb_end = text.find("-->", cb);
  const std::string cup = text.substr(cb_end + 3, ce - cb_end - 3);
  const std::regex tcp_re("<site\\s+name\\s*=\\s*\"tcp\"[^>]*/>");
  std::smatch tcp;
  if (!std::regex_search(panda, tcp, tcp_re))
    throw std::runtime_error("Panda model '" + panda_path.string() +
                             "': no <site name=\"tcp\" .../> in the hand");
  panda.insert(tcp.position(0) + tcp.length(0), "\n" + cup);

  std::ostringstream particles;
  particles.precision(10);
  for (int k = 0; k < c.num_particles; ++k) {
    // Parking spots on the floor behind the robot; place_particles_in_cup moves them.
    particles << "    <body name=\"particle" << k << "\" pos=\"" << -1.0 - 0.03 * (k % 10) << " "
              << -0.3 + 0.03 * (k / 10) << " " << c.particle_radius << "\">\n"
              << "      <freejoint name=\"particle" << k << "\"/>\n"
              << "      <geom name=\"particle" << k << "\" type=\"sphere\" size=\"" << c.particle_radius
              << "\" mass=\"" << c.particle_mass << "\" friction=\"" << c.particle_friction
              << " 0.005 0.0001\" solref=\"" << c.particle_solref_timeconst
              << " 1\" contype=\"4\" conaffinity=\"7\" rgba=\"0.85 0.1 0.1 1\"/>\n"
              << "    </body>\n";
  }
  const std::string marker = "<!-- particles -->";
  // Order matters: edit from the back so earlier offsets stay valid (particles, cup, include).
  const size_t pm = text.find(marker, root);
  if (pm == std::string::npos || pm < ce)
    throw std::runtime_error("pouring scene template '" + tpl_path + "': no '" + marker +
                             "' marker after the cup block");
  text.replace(pm, marker.size(), particles.str());
  text.erase(cb, ce + cup_end.size() - cb);
  if (inc_pos > cb)
    throw std::runtime_error("pouring scene template '" + tpl_path + "': include after the cup");
  text.replace(inc_pos, inc_len, panda);
  return text;
}

PandaSimConfig pouring_sim_config() {
  PandaSimConfig c;
  c.controller.mode = TaskMode::kTwist;
  c.servo_damping_in_joints = true;
  c.joint_reference_anti_windup = true;
  // The table: 1 cm clear, slowed from 5 cm. The bowl's walls: no clearance, slowed from 2 cm, so only an
  // approach onto a wall is damped, sliding over it is not. The expert's pour pose ends outside that
  // influence, so at the goal no damper row binds (PouringExpertConfig::pour_position).
  c.controller.keep_out = {{"table", 0.01, 0.05, 0.1}};
  for (const char* wall : {"bowl_wall_px", "bowl_wall_nx", "bowl_wall_py", "bowl_wall_ny"})
    c.controller.keep_out.push_back({wall, 0.0, 0.02, 0.1});
  return c;
}

PouringScene::PouringScene(const PouringSceneConfig& config)
    : config_(config), scene_(XmlText{build_pouring_xml(config), config.template_path}) {
  mjModel* m = scene_.model();
  for (int k = 0; k < config.num_particles; ++k) {
    const int j = scene_.joint_id("particle" + std::to_string(k));
    particle_qpos_.push_back(m->jnt_qposadr[j]);
    particle_dof_.push_back(m->jnt_dofadr[j]);
  }
  cup_body_ = scene_.body_id("cup");
  const int bowl = scene_.body_id("bowl");
  const int num = mj_name2id(m, mjOBJ_NUMERIC, "bowl_inner");
  if (num < 0 || m->numeric_size[num] < 3)
    throw std::runtime_error("pouring scene '" + config.template_path +
                             "': needs <numeric name=\"bowl_inner\" data=\"half_x half_y rim_height\"/>");
  const mjtNum* v = m->numeric_data + m->numeric_adr[num];
  bowl_.half_x = v[0];
  bowl_.half_y = v[1];
  bowl_.rim_height = v[2];
  mj_forward(m, scene_.data());
  bowl_.origin = Eigen::Map<const Eigen::Vector3d>(scene_.data()->xpos + 3 * bowl);
}

void PouringScene::place_particles_in_cup(mjData* d) const {
  const mjModel* m = scene_.model();
  const double r = config_.particle_radius, gap = 0.001, s = 2 * r + gap;
  const int per_row = static_cast<int>(std::floor((2 * cup_inner_half_ - gap) / s));
  if (per_row < 1) throw std::runtime_error("PouringScene: particles too large for the cup");
  const int per_layer = per_row * per_row;
  const int layers = (num_particles() + per_layer - 1) / per_layer;
  if (gap + r + (layers - 1) * s + r > cup_depth_ + 2 * r)
    throw std::runtime_error("PouringScene: " + std::to_string(num_particles()) +
                             " particles do not fit in the cup (" + std::to_string(layers) + " layers)");
  const Eigen::Map<const Eigen::Vector3d> cup_pos(d->xpos + 3 * cup_body_);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> cup_rot(d->xmat + 9 * cup_body_);
  for (int k = 0; k < num_particles(); ++k) {
    const int layer = k / per_layer, in_layer = k % per_layer;
    const Eigen::Vector3d local((in_layer % per_row - (per_row - 1) / 2.0) * s,
                                (in_layer / per_row - (per_row - 1) / 2.0) * s, gap + r + layer * s);
    const Eigen::Vector3d w = cup_pos + cup_rot * local;
    mjtNum* q = d->qpos + particle_qpos_[k];
    q[0] = w.x();
    q[1] = w.y();
    q[2] = w.z();
    q[3] = 1;
    q[4] = q[5] = q[6] = 0;
    for (int i = 0; i < 6; ++i) d->qvel[particle_dof_[k] + i] = 0;
  }
  mj_forward(m, d);
}

Eigen::Vector3d PouringScene::particle_position(const mjData* d, int k) const {
  return Eigen::Map<const Eigen::Vector3d>(d->qpos + particle_qpos_.at(k));
}

int PouringScene::count_in_bowl(const mjData* d) const {
  int n = 0;
  for (int k = 0; k < num_particles(); ++k) {
    const Eigen::Vector3d rel = particle_position(d, k) - bowl_.origin;
    if (std::abs(rel.x()) < bowl_.half_x && std::abs(rel.y()) < bowl_.half_y && rel.z() > 0 &&
        rel.z() < bowl_.rim_height)
      ++n;
  }
  return n;
}

int PouringScene::count_in_cup(const mjData* d) const {
  const Eigen::Map<const Eigen::Vector3d> cup_pos(d->xpos + 3 * cup_body_);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> cup_rot(d->xmat + 9 * cup_body_);
  int n = 0;
  for (int k = 0; k < num_particles(); ++k) {
    const Eigen::Vector3d local = cup_rot.transpose() * (particle_position(d, k) - cup_pos);
    if (std::abs(local.x()) < cup_inner_half_ && std::abs(local.y()) < cup_inner_half_ && local.z() > -1e-3 &&
        local.z() < cup_depth_)
      ++n;
  }
  return n;
}

Eigen::Matrix3d upright_orientation() {
  // kStartPose: hand x = world x, hand y = world -y, hand z = world -z (TCP site frame = hand frame).
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return R;
}

Eigen::Matrix3d pour_orientation(double pour_tilt) { return rot_x(pour_tilt) * upright_orientation(); }

double expert_duration(const PouringExpertConfig& c) { return c.transport_time + c.pour_time - c.overlap; }

PosePolicy make_expert_policy(const PouringExpertConfig& c, const Eigen::Vector3d& p0,
                              const Eigen::Matrix3d& R0) {
  if (!(c.transport_time > 0) || !(c.pour_time > 0) || c.overlap < 0 || c.overlap > c.transport_time)
    throw std::invalid_argument("PouringExpertConfig: times must be > 0 and 0 <= overlap <= transport_time");
  const Eigen::Vector3d p_pre = c.pour_position + c.pre_pour_offset;
  const Eigen::Matrix3d R_pre = pour_orientation(c.pre_pour_tilt), R_end = pour_orientation(c.pour_tilt);
  const double total = expert_duration(c);
  auto desired = [=](double t, Eigen::Vector3d& p, Eigen::Matrix3d& R) {
    const double s1 = minimum_jerk(t / c.transport_time);
    const double s2 = minimum_jerk((t - (c.transport_time - c.overlap)) / c.pour_time);
    const double env = t < total ? std::sin(kPi * std::max(0.0, t) / total) : 0.0;
    const double w = 2 * kPi * c.tremor_frequency;
    const Eigen::Vector3d tremor(std::sin(w * t + c.tremor_phase), std::sin(1.3 * w * t + 2 * c.tremor_phase),
                                 std::sin(0.8 * w * t - c.tremor_phase));
    p = p0 + (p_pre - p0) * s1 + c.path_bump * std::sin(kPi * s1) + (c.pour_position - p_pre) * s2 +
        c.tremor_amplitude * env * tremor;
    const Eigen::Matrix3d Ra = slerp(R0, R_pre, s1);
    R = slerp(Ra, R_end, s2);
  };
  return [=](int, double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    const double h = 1e-4;
    Eigen::Vector3d pd, pp, pm;
    Eigen::Matrix3d Rd, Rp, Rm;
    desired(t, pd, Rd);
    desired(t + h, pp, Rp);
    desired(t - h, pm, Rm);
    Vector6d twist;
    twist.head<3>() = (pp - pm) / (2 * h) + c.feedback_gain * (pd - p);
    twist.tail<3>() = so3_log_via_quaternion(Rp * Rm.transpose()) / (2 * h) +
                      c.feedback_gain * so3_log_via_quaternion(Rd * R.transpose());
    return twist;
  };
}

PouringExpertConfig vary_expert(const PouringExpertConfig& base, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  PouringExpertConfig c = base;
  const double speed = std::exp(std::log(1.25) * u(rng));  // 0.8 .. 1.25
  c.transport_time *= speed;
  c.pour_time *= std::exp(std::log(1.2) * u(rng));
  c.overlap = (0.2 + 0.5 * u01(rng)) * std::min(c.transport_time, c.pour_time) * 0.5;
  for (int i = 0; i < 3; ++i) c.pour_position[i] += 0.01 * u(rng);
  c.pour_tilt += 0.05 * u(rng);
  c.pre_pour_tilt += 0.1 * u(rng);
  c.path_bump = Eigen::Vector3d(0.03 * u(rng), 0.03 * u(rng), 0.02 + 0.04 * u01(rng));
  c.tremor_phase = 2 * kPi * u01(rng);
  return c;
}

namespace {
// The first contact between an arm geom (contype 2) and a world geom (contype 1): its (arm, world) geoms, or
// {-1, -1} when there is none. The contact classes are models/pouring_scene.xml's.
std::pair<int, int> arm_world_contact(const mjModel* m, const mjData* d) {
  for (int c = 0; c < d->ncon; ++c) {
    int arm = d->contact[c].geom1, world = d->contact[c].geom2;
    if (m->geom_contype[arm] != 2) std::swap(arm, world);
    if (m->geom_contype[arm] == 2 && m->geom_contype[world] == 1) return {arm, world};
  }
  return {-1, -1};
}

// "arm body/world geom", e.g. "link7/bowl_wall_px".
std::string contact_name(const mjModel* m, std::pair<int, int> geoms) {
  const char* body = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[geoms.first]);
  const char* geom = mj_id2name(m, mjOBJ_GEOM, geoms.second);
  return std::string(body ? body : "?") + "/" + (geom ? geom : "?");
}
}  // namespace

namespace {

void check_episode_inputs(PouringScene& scene, PandaSim& sim, const PouringEpisodeConfig& config) {
  if (sim.config().controller.mode != TaskMode::kTwist)
    throw std::invalid_argument("run_pouring_episode: the PandaSim controller must be in TaskMode::kTwist");
  if (&sim.model()->opt != &scene.scene().model()->opt)
    throw std::invalid_argument("run_pouring_episode: the PandaSim is not built on this PouringScene");
  if (!(config.duration > 0) || config.settle_time < 0 || config.drain_time < 0)
    throw std::invalid_argument("PouringEpisodeConfig: duration > 0, settle and drain times >= 0");
}

// The measures of the policy phase that PouringEpisode reports, taken sample by sample.
class EpisodeMeter {
 public:
  EpisodeMeter(const PandaSim& sim, PouringEpisode* ep) : sim_(sim), ep_(*ep), dt_(sim.config().control_dt) {}

  // At sample k, the pose the arm reached: how closely it followed the period k-1 -> k (what was commanded
  // against what the arm did) and how close each joint is to its limit.
  void sample(int k, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    if (k > 0) {
      const double lin = ((p - last_p_) / dt_ - last_twist_.head<3>()).norm();
      const double ang =
          (so3_log_via_quaternion(R * last_R_.transpose()) / dt_ - last_twist_.tail<3>()).norm();
      sum_lin2_ += lin * lin;
      sum_ang2_ += ang * ang;
      ep_.tracking_linear_max = std::max(ep_.tracking_linear_max, lin);
      ep_.tracking_angular_max = std::max(ep_.tracking_angular_max, ang);
    }
    const mjModel* m = sim_.model();
    const Vector7d q = sim_.joint_positions();
    for (int i = 0; i < kPandaDof; ++i) {
      const int j = sim_.indices().joint[i];
      const double margin = std::min(q[i] - m->jnt_range[2 * j], m->jnt_range[2 * j + 1] - q[i]);
      if (margin < ep_.min_joint_limit_margin) {
        ep_.min_joint_limit_margin = margin;
        ep_.min_joint_limit_joint = i;
      }
    }
  }

  // After the control step from (p, R): what the controller made of the command, and the arm's contacts.
  void control_step(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    const TaskSpaceController& controller = sim_.controller();
    last_twist_ = controller.last_command();
    ep_.min_slowdown = std::min(ep_.min_slowdown, controller.last_slowdown());
    last_p_ = p;
    last_R_ = R;
    ep_.min_singular_value = std::min(ep_.min_singular_value, controller.last_min_singular_value());
    if (const auto geoms = arm_world_contact(sim_.model(), sim_.data()); geoms.first >= 0) {
      ep_.arm_world_contact_time += dt_;
      if (ep_.first_arm_world_contact.empty())
        ep_.first_arm_world_contact = contact_name(sim_.model(), geoms);
    }
  }

  // The RMS tracking errors over `steps` periods.
  void finish(int steps) {
    if (steps <= 0) return;
    ep_.tracking_linear_rms = std::sqrt(sum_lin2_ / steps);
    ep_.tracking_angular_rms = std::sqrt(sum_ang2_ / steps);
  }

 private:
  const PandaSim& sim_;
  PouringEpisode& ep_;
  const double dt_;
  Vector6d last_twist_ = Vector6d::Zero();
  Eigen::Vector3d last_p_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d last_R_ = Eigen::Matrix3d::Identity();
  double sum_lin2_ = 0, sum_ang2_ = 0;
};

}  // namespace

PouringEpisode run_pouring_episode(PouringScene& scene, PandaSim& sim, const PosePolicy& policy,
                                   const PouringEpisodeConfig& config, const EpisodeObserver& observer) {
  check_episode_inputs(scene, sim, config);
  const auto t0 = std::chrono::steady_clock::now();
  const double dt = sim.config().control_dt;
  PouringEpisode ep;
  ep.particles = scene.num_particles();
  sim.reset(config.start);
  scene.place_particles_in_cup(sim.mutable_data());
  const Vector6d zero = Vector6d::Zero();
  const int settle = static_cast<int>(std::lround(config.settle_time / dt));
  const int steps = static_cast<int>(std::lround(config.duration / dt));
  const int drain = static_cast<int>(std::lround(config.drain_time / dt));
  for (int k = 0; k < settle; ++k) sim.control_step(zero);
  if (config.record) {
    ep.trajectory.time.reserve(steps + 1);
    ep.trajectory.position.reserve(steps + 1);
    ep.trajectory.rotation.reserve(steps + 1);
  }
  EpisodeMeter meter(sim, &ep);
  for (int k = 0; k <= steps; ++k) {
    sim.observe();
    const Eigen::Vector3d p = sim.tcp_position();
    const Eigen::Matrix3d R = sim.tcp_rotation();
    meter.sample(k, p, R);
    if (config.record) {
      ep.trajectory.time.push_back(k * dt);
      ep.trajectory.position.push_back(p);
      ep.trajectory.rotation.push_back(R);
    }
    if (k == steps) break;  // the last sample is the pose the policy phase ends in
    Vector6d twist = policy(k, k * dt, p, R);
    if (!twist.allFinite()) {
      ep.finite = false;
      twist.setZero();
    }
    sim.control_step(twist);
    meter.control_step(p, R);
    if (observer) observer(k, sim.model(), sim.data());
  }
  meter.finish(steps);
  ep.final_position = sim.tcp_position();
  ep.final_rotation = sim.tcp_rotation();
  for (int k = 0; k < drain; ++k) {
    sim.control_step(zero);
    if (observer) observer(steps + k, sim.model(), sim.data());
  }
  sim.observe();
  ep.in_bowl = scene.count_in_bowl(sim.data());
  ep.in_cup = scene.count_in_cup(sim.data());
  ep.fraction_in_bowl = static_cast<double>(ep.in_bowl) / ep.particles;
  ep.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ep;
}

}  // namespace andp::sim
