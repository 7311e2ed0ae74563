#pragma once
// The simulated pouring task: scene generation with N free spheres, particle placement in the cup, the
// in-bowl count, a scripted "human-like" pouring expert, and a closed-loop episode runner for any 6-D policy.
//
// Frames and units: world frame, metres, radians, seconds. A pose is the TCP site's (p, R)
// (models/panda.xml); the cup is rigid on the hand (models/pouring_scene.xml), so TCP pose and cup pose map
// one to one. A twist is [v; w], world frame, about the TCP, as andp::sim::PandaSim::control_step takes it
// (kTwist mode). Knows nothing of learning: policies come in as a callback.
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/config_json.hpp"
#include "common/data_path.hpp"
#include "common/eigen_json.hpp"
#include "sim/panda_sim.hpp"
#include "sim/scene.hpp"

namespace andp::sim {

struct PouringSceneConfig {
  std::string template_path = data_path("models/pouring_scene.xml");
  int num_particles = 30;          // 1..200 (20-50 measured stable and fast)
  double particle_radius = 0.006;  // m
  double particle_mass = 0.001;    // kg
  double particle_friction = 0.6;
  double particle_solref_timeconst = 0.004;  // s (>= 2 dt)
};
ANDP_CONFIG_JSON(PouringSceneConfig, template_path, num_particles, particle_radius, particle_mass,
                 particle_friction, particle_solref_timeconst)

// The Panda sim settings for the pouring scene: twist control, the servos' kv in the joint damping, which the
// scene's Euler integrator needs (PandaSimConfig::servo_damping_in_joints), and the joint targets'
// anti-windup (the hand or a link can rest on the bowl or the table).
PandaSimConfig pouring_sim_config();

// The generated MJCF text (self-contained: panda.xml inlined, the cup inside the hand, N particle bodies).
// Throws std::runtime_error naming the template (or panda.xml) file when it is missing, unreadable, or lacks
// a marker the generator needs (include, cup:begin/cup:end, particles, the tcp site), or for bad parameters.
std::string build_pouring_xml(const PouringSceneConfig& config);

struct BowlGeometry {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // bowl body origin (bottom of its base), world
  double half_x = 0, half_y = 0;                     // inner half-widths (m)
  double rim_height = 0;                             // rim above origin (m)
};

// The scene with its particles. Owns the Scene (PandaSim works on it).
class PouringScene {
 public:
  explicit PouringScene(const PouringSceneConfig& config = {});
  PouringScene(const PouringScene&) = delete;
  PouringScene& operator=(const PouringScene&) = delete;

  Scene& scene() { return scene_; }
  const Scene& scene() const { return scene_; }
  const PouringSceneConfig& config() const { return config_; }
  int num_particles() const { return static_cast<int>(particle_qpos_.size()); }
  const BowlGeometry& bowl() const { return bowl_; }
  int cup_body() const { return cup_body_; }

  // Puts the particles on a grid inside the cup (cup frame layers, 1 mm gaps) at rest. Reads the cup pose
  // from d's kinematics (must be current), then runs mj_forward so the kinematics match the new state.
  // Throws if the cup cannot hold that many particles in its depth.
  void place_particles_in_cup(mjData* d) const;
  // Particles inside the bowl: within the inner walls (|dx| < half_x, |dy| < half_y) and between the
  // bowl's base and its rim. Reads qpos (no kinematics needed).
  int count_in_bowl(const mjData* d) const;
  // Particles still in the cup (inside its walls and below its rim, cup frame). Needs current kinematics.
  int count_in_cup(const mjData* d) const;
  Eigen::Vector3d particle_position(const mjData* d, int k) const;

 private:
  PouringSceneConfig config_;
  Scene scene_;
  std::vector<int> particle_qpos_, particle_dof_;
  BowlGeometry bowl_;
  int cup_body_ = -1;
  double cup_inner_half_ = 0.028, cup_depth_ = 0.07;
};

// The scripted expert: transport to a pre-pour pose above the bowl while still nearly upright, then tilt
// about world x into the pour pose, with minimum-jerk timing, a path bump and a slow tremor (human-like).
// Phases overlap (the tilt starts before the transport ends), as people blend motions.
struct PouringExpertConfig {
  // TCP at the end (m). Its height leaves the arm 28-45 mm above the bowl's nx/py corner at the end of the
  // four demos (with their +-1 cm variation): outside the walls' keep-out influence (2 cm,
  // pouring_sim_config), so the goal is not a pose the damper must hold the hand at (lower, a start could
  // settle on a wall beside the goal: docs/measurements.md, pouring closed loop).
  Eigen::Vector3d pour_position = Eigen::Vector3d(0.50, 0.09, 0.47);
  double pour_tilt = -2.1;       // rad about world x from the upright (hand-down) orientation; < 0: +y side
  double pre_pour_tilt = -0.25;  // rad (same sign as pour_tilt), reached at the end of the transport
  Eigen::Vector3d pre_pour_offset = Eigen::Vector3d(0, -0.04, 0.06);  // pre-pour TCP = pour_position + this
  double transport_time = 3.0;                                        // s
  double pour_time = 2.5;                                             // s
  double overlap = 0.4;    // s the pour starts before the transport ends
  double hold_time = 1.5;  // s at the final pose (recorded, trimmed by the learner side)
  Eigen::Vector3d path_bump = Eigen::Vector3d(0.0, 0.0, 0.04);  // m, sin(pi s) added along the transport
  double tremor_amplitude = 0.0015;                             // m, slow wobble of the hand (two sines)
  double tremor_frequency = 0.7;                                // Hz
  double tremor_phase = 0;                                      // rad
  double feedback_gain = 3.0;                                   // 1/s, on the expert's own tracking error
};
ANDP_CONFIG_JSON(PouringExpertConfig, pour_position, pour_tilt, pre_pour_tilt, pre_pour_offset,
                 transport_time, pour_time, overlap, hold_time, path_bump, tremor_amplitude, tremor_frequency,
                 tremor_phase, feedback_gain)

// A pose trajectory recorded at the control rate: sample k at t_k (s), TCP position and rotation.
struct PoseTrajectory {
  std::vector<double> time;
  std::vector<Eigen::Vector3d> position;
  std::vector<Eigen::Matrix3d> rotation;
  int size() const { return static_cast<int>(time.size()); }
};

// The upright (hand straight down, cup axis up) orientation of the start pose kStartPose.
Eigen::Matrix3d upright_orientation();
// The expert's final orientation: Rx(pour_tilt) * upright_orientation().
Eigen::Matrix3d pour_orientation(double pour_tilt);

struct PouringEpisodeConfig {
  JointArray start = kStartPose;
  double settle_time = 0.3;  // s with zero twist after the particles are placed (they fall into the cup)
  double duration = 10.0;    // s of policy control
  double drain_time = 1.0;   // s with zero twist at the end before counting (spheres in flight land)
  bool record = true;        // fill PouringEpisode::trajectory (at the control rate)
};
ANDP_CONFIG_JSON(PouringEpisodeConfig, start, settle_time, duration, drain_time, record)

struct PouringEpisode {
  PoseTrajectory trajectory;  // policy phase only, t = 0 at its start
  int in_bowl = 0, in_cup = 0, particles = 0;
  double fraction_in_bowl = 0;  // in_bowl / particles
  Eigen::Vector3d final_position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d final_rotation = Eigen::Matrix3d::Identity();
  double min_singular_value = 1e9;  // smallest Jacobian singular value met (controller)
  // How closely the arm follows the policy: the twist the controller was asked for in each control period
  // (the policy's, slowed as a whole where it exceeds the Cartesian speed limits) against the twist achieved
  // over it (pose difference / dt; angular: log(R_k+1 R_k^T) / dt, world frame).
  double tracking_linear_rms = 0, tracking_linear_max = 0;    // m/s
  double tracking_angular_rms = 0, tracking_angular_max = 0;  // rad/s
  double min_slowdown = 1.0;  // the strongest slow-down of the policy's twist by the speed limits (1 = none)
  // Closest approach of any joint to its limit during the policy phase (rad; the controller keeps its
  // margin), and that joint (0-based).
  double min_joint_limit_margin = 1e9;
  int min_joint_limit_joint = -1;
  // The arm (its contact class, contype 2: links, hand, fingers) touching the world (contype 1: floor, table,
  // bowl) during the policy phase: for how long, and the first pair met ("link7/bowl_wall_px", body/geom).
  double arm_world_contact_time = 0;  // s
  std::string first_arm_world_contact;
  double wall_seconds = 0;
  bool finite = true;  // false: the policy returned NaN/Inf (the command was replaced by 0)
};

// The command at control step k (t s since the policy phase began) from the current TCP pose.
using PosePolicy =
    std::function<Vector6d(int step, double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& R)>;
// Called after each control step (e.g. to render a video frame); may be empty.
using EpisodeObserver = std::function<void(int step, const mjModel* m, const mjData* d)>;

// Resets `sim` to config.start, places the particles, settles, runs `policy` for duration at the control
// rate, drains, counts. `sim` must be built on `scene.scene()` in TaskMode::kTwist.
PouringEpisode run_pouring_episode(PouringScene& scene, PandaSim& sim, const PosePolicy& policy,
                                   const PouringEpisodeConfig& config, const EpisodeObserver& observer = {});

// The expert as a PosePolicy for an episode starting at (p0, R0): desired pose and its derivative at t,
// tracked with feedback. Its nominal motion lasts transport + pour - overlap; then it holds.
PosePolicy make_expert_policy(const PouringExpertConfig& config, const Eigen::Vector3d& p0,
                              const Eigen::Matrix3d& R0);
double expert_duration(const PouringExpertConfig& config);

// Random variation of an expert config (durations x [0.8, 1.25], final pose +-1 cm / +-0.05 rad, bump,
// overlap, tremor phase), drawn from `rng`.
PouringExpertConfig vary_expert(const PouringExpertConfig& base, std::mt19937_64& rng);

}  // namespace andp::sim
