#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "andp/eval/rollout.hpp"
#include "pouring/pouring.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/video_writer.hpp"

namespace andp::bench::pouring {
namespace {

// Joint start of replicate j of a set: a replicate centre (round robin) plus uniform noise, clipped to the
// limits.
sim::JointArray replicate_start(const Settings& s, bool sweep, int j) {
  const uint64_t seed = s.start_seed == 0 ? s.seed : s.start_seed;
  std::mt19937_64 rng(seed * 1000003 + (sweep ? 500009 : 0) + 7919 * static_cast<uint64_t>(j));
  std::uniform_real_distribution<double> u(-1, 1);
  sim::JointArray q = kReplicateStarts[j % kReplicateStarts.size()];
  const double noise = sweep ? s.sweep_noise : s.protocol_noise;
  const sim::JointArray lo = {-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8},
                        hi = {2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8};
  for (int i = 0; i < sim::kPandaDof; ++i) q[i] = std::clamp(q[i] + noise * u(rng), lo[i], hi[i]);
  return q;
}

// The learned field as a pose policy: x = [p; r], xdot = f(x), twist = [v; M(r) rdot]. After the first step
// r is the chart representative nearest the last step's, so the state stays continuous across the chart's
// cut as in the open-loop rollout. With the principal one a start 1.9 rad from R* that the field turned
// through |r| = pi jumped to the far side; the arm then turned the long way into its joint limits and the
// table (measured on validation starts: 7 of 50 runs of training seed 3 lost that way).
sim::PosePolicy make_policy(Shared& sh, andp::VelocityField& field) {
  struct State {  // allocated here, not per step
    Vec x = Vec::Zero(6), xdot = Vec::Zero(6);
    Vec3 last_r = Vec3::Zero();
  };
  auto st = std::make_shared<State>();
  return [&sh, &field, st](int k, double, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    const Vec3 r = k == 0 ? andp::orientation_coordinates(R, sh.R_star, sh.chart)
                          : andp::orientation_coordinates_near(R, sh.R_star, sh.chart, st->last_r);
    st->last_r = r;
    st->x.head<3>() = p;
    st->x.tail<3>() = sh.s.rotation_scale * r;
    field.evaluate(st->x, st->xdot);
    sim::Vector6d twist;
    twist.head<3>() = st->xdot.head<3>();
    twist.tail<3>() = andp::coordinate_rate_to_angular_velocity(r, sh.R_star, sh.chart) * st->xdot.tail<3>() /
                      sh.s.rotation_scale;
    return twist;
  };
}

double angle_deg(const Mat3& a, const Mat3& b) { return andp::so3_log(a.transpose() * b).norm() * 180 / kPi; }

struct Convergence {
  bool converged = true;  // the end is within the tolerance
  double time = 0;        // s, from the last sample outside the tolerance
};

// Time to converge: from the last sample outside the tolerance (not converged if the end is outside it).
Convergence convergence(const Shared& sh, const sim::PoseTrajectory& tr) {
  Convergence c;
  for (int k = tr.size() - 1; k >= 0; --k) {
    const double e_p = (tr.position[k] - sh.p_star).norm();
    const double e_r = angle_deg(tr.rotation[k], sh.R_star);
    if (e_p > sh.s.converge_position || e_r > sh.s.converge_angle || !std::isfinite(e_p + e_r)) {
      if (k == tr.size() - 1) c.converged = false;
      c.time = tr.time[k] + 0.01;
      break;
    }
  }
  return c;
}

// The same field integrated open loop (no robot) from the replicate's first pose: separates what the policy
// does from what the arm and contacts do to it.
void add_open_loop_errors(const Shared& sh, andp::VelocityField& field, const sim::PoseTrajectory& tr,
                          json& rec) {
  andp::RolloutConfig rc;
  rc.dt = 0.01;
  rc.max_steps = static_cast<int>(std::lround(sh.s.duration / rc.dt));
  const Mat x0 = pose_matrix(tr, sh.R_star, sh.chart, sh.s.rotation_scale);
  const andp::Rollout ro = andp::rollout(field, x0.col(0), rc);
  const Vec e = ro.x.col(ro.x.cols() - 1) - sh.attractor;
  rec["open_loop_final_position_error_mm"] = 1000 * e.head<3>().norm();
  rec["open_loop_final_orientation_error_deg"] = e.tail<3>().norm() / sh.s.rotation_scale * 180 / kPi;
}

// Every 5th state of the run (for the figure).
json trajectory_record(const Shared& sh, const sim::PoseTrajectory& tr) {
  const Mat x = pose_matrix(tr, sh.R_star, sh.chart, sh.s.rotation_scale);
  json t = json::array(), xs = json::array();
  for (int k = 0; k < x.cols(); k += 5) {
    t.push_back(tr.time[k]);
    xs.push_back(std::vector<double>(x.col(k).data(), x.col(k).data() + 6));
  }
  return {{"t", t}, {"x", xs}};
}

}  // namespace

json run_replicate(Shared& sh, int t, bool andp_policy, bool sweep, int j, bool keep_trajectory,
                   const sim::EpisodeObserver& observer) {
  const SeedModels& models = sh.models.at(t);
  if (!models.andp_model || !models.bc_model)
    throw std::logic_error("pouring: training seed index " + std::to_string(t) + " was not trained");
  std::unique_ptr<andp::VelocityField> field;
  if (andp_policy)
    field = std::make_unique<andp::AndpStatePolicy>(models.andp_model);
  else
    field = std::make_unique<andp::BcPolicy>(models.bc_model);
  sim::PouringEpisodeConfig epc;
  epc.start = replicate_start(sh.s, sweep, j);
  epc.duration = sh.s.duration;
  const sim::PouringEpisode ep =
      sim::run_pouring_episode(*sh.scene, *sh.sim, make_policy(sh, *field), epc, observer);
  const Convergence conv = convergence(sh, ep.trajectory);
  const bool converged = conv.converged;
  const double t_conv = conv.time;
  json rec = {{"method", andp_policy ? "ANDP" : "BC"},
              {"set", sweep ? "sweep" : "protocol"},
              {"train_seed", models.seed},
              {"replicate", j},
              {"start_q", std::vector<double>(epc.start.begin(), epc.start.end())},
              {"in_bowl", ep.in_bowl},
              {"in_cup", ep.in_cup},
              {"particles", ep.particles},
              {"percent_in_bowl", 100.0 * ep.fraction_in_bowl},
              {"final_position_error_mm", 1000 * (ep.final_position - sh.p_star).norm()},
              {"final_orientation_error_deg", angle_deg(ep.final_rotation, sh.R_star)},
              {"converged", converged && ep.finite},
              {"time_to_converge_s", converged ? t_conv : -1.0},
              {"finite", ep.finite},
              {"min_singular_value", ep.min_singular_value},
              {"tracking_linear_rms_mm_s", 1000 * ep.tracking_linear_rms},
              {"tracking_linear_max_mm_s", 1000 * ep.tracking_linear_max},
              {"tracking_angular_rms_deg_s", ep.tracking_angular_rms * 180 / kPi},
              {"tracking_angular_max_deg_s", ep.tracking_angular_max * 180 / kPi},
              {"min_joint_limit_margin_rad", ep.min_joint_limit_margin},
              {"min_slowdown", ep.min_slowdown},
              {"min_joint_limit_joint", ep.min_joint_limit_joint + 1},
              {"arm_world_contact_s", ep.arm_world_contact_time},
              {"first_arm_world_contact",
               ep.first_arm_world_contact.empty() ? std::string("-") : ep.first_arm_world_contact},
              {"wall_seconds", ep.wall_seconds}};
  add_open_loop_errors(sh, *field, ep.trajectory, rec);
  if (j == 0)
    rec["training"] =
        andp_policy
            ? training_record(static_cast<long long>(models.andp_model->num_params()), models.andp_result)
            : training_record(static_cast<long long>(models.bc_model->num_params()), models.bc_result);
  if (keep_trajectory) rec["trajectory"] = trajectory_record(sh, ep.trajectory);
  return rec;
}

json worst_protocol_replicate(const Settings& s, const std::vector<json>& records) {
  const json* worst = nullptr;
  for (const json& r : records) {
    if (r.at("method") != "ANDP" || r.at("set") != "protocol") continue;
    const double pct = r.at("percent_in_bowl").get<double>(),
                 err = r.at("final_position_error_mm").get<double>();
    if (!worst || pct < worst->at("percent_in_bowl").get<double>() ||
        (pct == worst->at("percent_in_bowl").get<double>() &&
         err > worst->at("final_position_error_mm").get<double>()))
      worst = &r;
  }
  if (!worst) throw std::runtime_error("pouring: no ANDP protocol replicate to film");
  return {{"train_seed_index", worst->at("train_seed").get<uint64_t>() - s.seed},
          {"replicate", worst->at("replicate")},
          {"record", *worst}};
}

json record_video(Shared& sh, const std::string& out_dir, int t, int j) {
  try {
    const int w = 320, h = 240;
    sim::OffscreenRendererConfig rc;
    rc.free_camera.lookat[0] = 0.5;
    rc.free_camera.lookat[1] = 0.08;
    rc.free_camera.lookat[2] = 0.35;
    rc.free_camera.distance = 1.2;
    rc.free_camera.azimuth = 200;
    rc.free_camera.elevation = -20;
    sim::OffscreenRenderer renderer(sh.scene->scene().model(), w, h, rc);
    sim::VideoWriterConfig vwc;
    vwc.fps = 25;
    sim::VideoWriter video(out_dir + "/pouring_worst_replicate.mp4", w, h, vwc);
    cv::Mat frame;
    const json rec =
        run_replicate(sh, t, true, false, j, false, [&](int step, const mjModel*, const mjData* d) {
          if (step % 4 == 0) {
            renderer.render_rgb(d, -1, frame);
            video.write(frame);
          }
        });
    video.close();
    return {{"video", std::filesystem::path(video.path()).filename().string()},
            {"train_seed", rec.at("train_seed")},
            {"replicate", j},
            {"percent_in_bowl", rec.at("percent_in_bowl")},
            {"final_position_error_mm", rec.at("final_position_error_mm")}};
  } catch (const std::exception& e) {
    return {{"video_skipped", e.what()}};
  }
}

}  // namespace andp::bench::pouring
