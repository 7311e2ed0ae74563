// Pouring with particles (ANDP paper, "Physical Robot Experiment", simulated in MuJoCo): a 6-D pose ANDP
// (position + orientation relative to the attractor, andp/orientation.hpp) learned from three scripted
// "human-like" pouring demonstrations drives the Panda's task-space twist controller at 100 Hz. Protocol:
// 10 replicates from seeded random joint configurations around the demo starts (the paper's protocol) and a
// wider sweep of 50, each scored by the % of spheres that end in the bowl; the behaviour-cloning baseline
// (same network, no DS structure) runs from the same starts. Percentiles are numpy-linear.
//
// Jobs: [0, R) ANDP protocol, [R, 2R) BC protocol, [2R, 2R+S) ANDP sweep, [2R+S, 2R+2S) BC sweep. Every job
// regenerates the (deterministic) demonstrations and models once per process (cached), so shards agree.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <random>
#include <sstream>

#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/learn/learner.hpp"
#include "andp/data/orientation.hpp"
#include "andp/plot/plot.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/eval/statistics.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/pouring.hpp"
#include "sim/video_writer.hpp"
#include "support/driver.hpp"

namespace {

using andp::Mat;
using andp::Mat3;
using andp::Vec;
using andp::Vec3;
using andp::bench::Table;
using nlohmann::json;
namespace sim = andp::sim;

constexpr double kPi = 3.14159265358979323846;
// The paper's 10 replicates (% of objects in the bowl).
const std::vector<double> kPaperReplicates = {90, 100, 50, 60, 100, 100, 100, 30, 100, 100};

struct Settings {
  bool quick = false;
  uint64_t seed = 1;
  int particles = 20;  // the low end of the 20-50: 30 took ~20 s per rollout here
  int replicates = 10;
  int sweep = 50;
  double protocol_noise = 0.1;  // rad, uniform per joint around a demo start
  double sweep_noise = 0.25;
  double duration = 15.0;  // s of policy control per replicate
  std::string chart = "rotation_vector";
  // The state's orientation rows are rotation_scale * r (m per rad): with raw radians the 2-rad tilt
  // dominates V = |x_c - x*|^2 and the learned field traded position error for rotation (rollouts ran 0.8 m
  // off before converging). A fixed linear scaling keeps the guarantee (s r -> 0 iff r -> 0).
  double rotation_scale = 0.1;
  double eps_fraction = 0.3;
  int epochs = 2000;
  int batch = 128;
  double learning_rate = 1e-3;
  double weight_decay = 1e-4;
  std::vector<int> hidden = {128, 64, 32};
  int num_systems = 4;
  double converge_position = 0.005;  // m
  double converge_angle = 2.0;       // deg
  std::string demo_csv;              // written by the driver (in the results folder); empty: out/demos.csv
};

json to_json(const Settings& s) {
  return {{"quick", s.quick},
          {"particles", s.particles},
          {"replicates", s.replicates},
          {"sweep", s.sweep},
          {"protocol_noise_rad", s.protocol_noise},
          {"sweep_noise_rad", s.sweep_noise},
          {"duration_s", s.duration},
          {"chart", s.chart},
          {"rotation_scale_m_per_rad", s.rotation_scale},
          {"eps_fraction", s.eps_fraction},
          {"epochs", s.epochs},
          {"batch", s.batch},
          {"learning_rate", s.learning_rate},
          {"weight_decay", s.weight_decay},
          {"hidden", s.hidden},
          {"num_systems", s.num_systems},
          {"converge_position_m", s.converge_position},
          {"converge_angle_deg", s.converge_angle},
          {"control_hz", 100},
          {"physics_dt_s", 0.002}};
}

// The three demonstration start configurations (hand down, cup upright): the experiment's start pose and
// two others to its left/right, nearer/farther.
const std::vector<sim::JointArray> kDemoStarts = {{0.0, 0.0, 0.0, -kPi / 2, 0.0, kPi / 2, kPi / 4},
                                                  {-0.35, 0.15, 0.0, -2.0, 0.0, 2.15, kPi / 4},
                                                  {0.3, -0.2, 0.0, -1.75, 0.0, 1.55, kPi / 4}};

sim::PandaSimConfig sim_config() {
  sim::PandaSimConfig c;
  c.controller.mode = sim::TaskMode::kTwist;
  return c;
}

struct Shared {
  Settings s;
  andp::OrientationChart chart;
  std::unique_ptr<sim::PouringScene> scene;
  std::unique_ptr<sim::PandaSim> sim;
  std::vector<sim::PoseTrajectory> demo_poses;
  std::vector<double> demo_fraction;
  andp::DemoSet demos;
  Mat3 R_star;
  Vec3 p_star;
  Vec attractor;
  std::shared_ptr<andp::AndpModel> andp_model;
  std::shared_ptr<andp::BcModel> bc_model;
  andp::TrainResult andp_result, bc_result;
};

Mat pose_matrix(const sim::PoseTrajectory& tr, const Mat3& R_star, andp::OrientationChart chart,
                double scale) {
  Mat x(6, tr.size());
  for (int k = 0; k < tr.size(); ++k) {
    x.col(k).head<3>() = tr.position[k];
    x.col(k).tail<3>() = scale * andp::orientation_coordinates(tr.rotation[k], R_star, chart);
  }
  return x;
}

std::unique_ptr<Shared> build_shared(const Settings& s, const std::string& out_dir) {
  auto sh = std::make_unique<Shared>();
  sh->s = s;
  sh->chart = andp::orientation_chart_from_string(s.chart);
  sim::PouringSceneConfig sc;
  sc.num_particles = s.particles;
  sh->scene = std::make_unique<sim::PouringScene>(sc);
  sh->sim = std::make_unique<sim::PandaSim>(sh->scene->scene(), sim_config());

  // Demonstrations: the expert with per-demo variation, recorded at the control rate.
  std::mt19937_64 rng(s.seed * 7919 + 17);
  sim::PouringExpertConfig base;
  for (size_t d = 0; d < kDemoStarts.size(); ++d) {
    const sim::PouringExpertConfig ec = sim::vary_expert(base, rng);
    sim::PouringEpisodeConfig epc;
    epc.start = kDemoStarts[d];
    epc.duration = sim::expert_duration(ec) + ec.hold_time;
    sh->sim->reset(epc.start);
    const sim::PosePolicy expert =
        sim::make_expert_policy(ec, sh->sim->tcp_position(), sh->sim->tcp_rotation());
    const sim::PouringEpisode ep = sim::run_pouring_episode(*sh->scene, *sh->sim, expert, epc);
    sh->demo_poses.push_back(ep.trajectory);
    sh->demo_fraction.push_back(ep.fraction_in_bowl);
  }
  // Attractor: mean final position and chordal mean final orientation of the recorded (untrimmed) demos.
  Mat3 sumR = Mat3::Zero();
  sh->p_star.setZero();
  for (const auto& tr : sh->demo_poses) {
    sumR += tr.rotation.back();
    sh->p_star += tr.position.back();
  }
  sh->p_star /= sh->demo_poses.size();
  sh->R_star = andp::nearest_rotation(sumR);
  sh->attractor = Vec::Zero(6);
  sh->attractor.head<3>() = sh->p_star;

  andp::DemoSet set;
  set.state_names = {"x", "y", "z", "r_x", "r_y", "r_z"};
  set.source = "pouring expert";
  for (size_t d = 0; d < sh->demo_poses.size(); ++d) {
    andp::Demonstration demo;
    demo.id = static_cast<int>(d) + 1;
    demo.t = Eigen::Map<const Vec>(sh->demo_poses[d].time.data(), sh->demo_poses[d].size());
    demo.x = pose_matrix(sh->demo_poses[d], sh->R_star, sh->chart, s.rotation_scale);
    set.demos.push_back(demo);
  }
  // Trim the motionless head/tail before saving, so the file holds no stationary samples.
  andp::VelocityConfig vc;
  vc.trim_motionless = true;
  andp::estimate_velocities(set, 6, vc);
  const std::string csv = s.demo_csv.empty() ? out_dir + "/demos.csv" : s.demo_csv;
  std::filesystem::create_directories(std::filesystem::path(csv).parent_path());
  andp::save_demo_csv(csv, set);
  // Train from the file, as a user of the CSV would.
  sh->demos = andp::load_demo_csv(csv);
  vc.trim_motionless = false;  // already trimmed
  andp::estimate_velocities(sh->demos, 6, vc);
  const andp::TrainingData data = andp::stack(sh->demos, 6);

  andp::LearnerConfig lc;
  lc.hidden = s.hidden;
  lc.num_systems = s.num_systems;
  lc.seed = s.seed;
  lc.eps_fraction = s.eps_fraction;
  andp::TrainerConfig tc;
  tc.optimizer = "adam";
  tc.epochs = s.epochs;
  tc.batch_size = s.batch;
  tc.learning_rate = s.learning_rate;
  tc.weight_decay = s.weight_decay;
  tc.patience = 0;
  tc.validation_fraction = 0.1;
  tc.seed = s.seed;
  tc.log_every = 0;
  auto a = andp::train_andp(data.x, data.xdot, sh->attractor, lc, tc, nullptr);
  sh->andp_model = a.model;
  sh->andp_result = a.result;
  auto b = andp::train_bc(data.x, data.xdot, sh->attractor, lc, tc, nullptr);
  sh->bc_model = b.model;
  sh->bc_result = b.result;
  return sh;
}

// Joint start of replicate j of a set: a demo start (round robin) plus uniform noise, clipped to the limits.
sim::JointArray replicate_start(const Settings& s, bool sweep, int j) {
  std::mt19937_64 rng(s.seed * 1000003 + (sweep ? 500009 : 0) + 7919 * static_cast<uint64_t>(j));
  std::uniform_real_distribution<double> u(-1, 1);
  sim::JointArray q = kDemoStarts[j % kDemoStarts.size()];
  const double noise = sweep ? s.sweep_noise : s.protocol_noise;
  const sim::JointArray lo = {-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8},
                        hi = {2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8};
  for (int i = 0; i < sim::kPandaDof; ++i) q[i] = std::clamp(q[i] + noise * u(rng), lo[i], hi[i]);
  return q;
}

// The learned field as a pose policy: x = [p; r], xdot = f(x), twist = [v; M(r) rdot].
sim::PosePolicy make_policy(Shared& sh, andp::VelocityField& field) {
  auto x = std::make_shared<Vec>(6), xdot = std::make_shared<Vec>(6);
  return [&sh, &field, x, xdot](int, double, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    const Vec3 r = andp::orientation_coordinates(R, sh.R_star, sh.chart);
    x->head<3>() = p;
    x->tail<3>() = sh.s.rotation_scale * r;
    field.evaluate(*x, *xdot);
    sim::Vector6d twist;
    twist.head<3>() = xdot->head<3>();
    twist.tail<3>() = andp::coordinate_rate_to_angular_velocity(r, sh.R_star, sh.chart) * xdot->tail<3>() /
                      sh.s.rotation_scale;
    return twist;
  };
}

double angle_deg(const Mat3& a, const Mat3& b) { return andp::so3_log(a.transpose() * b).norm() * 180 / kPi; }

json run_replicate(Shared& sh, bool andp_policy, bool sweep, int j, bool keep_trajectory,
                   const sim::EpisodeObserver& observer = {}) {
  std::unique_ptr<andp::VelocityField> field;
  if (andp_policy)
    field = std::make_unique<andp::AndpStatePolicy>(sh.andp_model);
  else
    field = std::make_unique<andp::BcPolicy>(sh.bc_model);
  sim::PouringEpisodeConfig epc;
  epc.start = replicate_start(sh.s, sweep, j);
  epc.duration = sh.s.duration;
  const sim::PouringEpisode ep =
      sim::run_pouring_episode(*sh.scene, *sh.sim, make_policy(sh, *field), epc, observer);
  // Time to converge: from the last sample outside the tolerance (inf if the end is outside it).
  double t_conv = 0;
  bool converged = true;
  for (int k = ep.trajectory.size() - 1; k >= 0; --k) {
    const double e_p = (ep.trajectory.position[k] - sh.p_star).norm();
    const double e_r = angle_deg(ep.trajectory.rotation[k], sh.R_star);
    if (e_p > sh.s.converge_position || e_r > sh.s.converge_angle || !std::isfinite(e_p + e_r)) {
      if (k == ep.trajectory.size() - 1) converged = false;
      t_conv = ep.trajectory.time[k] + 0.01;
      break;
    }
  }
  json rec = {{"method", andp_policy ? "ANDP" : "BC"},
              {"set", sweep ? "sweep" : "protocol"},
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
              {"wall_seconds", ep.wall_seconds}};
  {
    // The same field integrated open loop (no robot) from the replicate's first pose: separates what the
    // policy does from what the arm and contacts do to it.
    andp::RolloutConfig rc;
    rc.dt = 0.01;
    rc.max_steps = static_cast<int>(std::lround(sh.s.duration / rc.dt));
    const Mat x0 = pose_matrix(ep.trajectory, sh.R_star, sh.chart, sh.s.rotation_scale);
    const andp::Rollout ro = andp::rollout(*field, x0.col(0), rc);
    const Vec e = ro.x.col(ro.x.cols() - 1) - sh.attractor;
    rec["open_loop_final_position_error_mm"] = 1000 * e.head<3>().norm();
    rec["open_loop_final_orientation_error_deg"] = e.tail<3>().norm() / sh.s.rotation_scale * 180 / kPi;
  }
  if (keep_trajectory) {
    const Mat x = pose_matrix(ep.trajectory, sh.R_star, sh.chart, sh.s.rotation_scale);
    json t = json::array(), xs = json::array();
    for (int k = 0; k < x.cols(); k += 5) {
      t.push_back(ep.trajectory.time[k]);
      xs.push_back(std::vector<double>(x.col(k).data(), x.col(k).data() + 6));
    }
    rec["trajectory"] = {{"t", t}, {"x", xs}};
  }
  return rec;
}

std::vector<double> column(const std::vector<json>& recs, const std::string& method, const std::string& set,
                           const std::string& key) {
  std::vector<double> v;
  for (const auto& r : recs)
    if (r.at("method") == method && r.at("set") == set) {
      const double x = r.at(key).get<double>();
      v.push_back(x < 0 ? std::numeric_limits<double>::infinity() : x);  // -1 time: never converged
    }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Pouring with particles: 6-D pose ANDP vs BC, % of spheres in the bowl"};
  andp::bench::DriverOptions options;
  Settings cli;
  int particles = 0, replicates = -1, sweep = -1, epochs = 0;
  double require_fraction = -1;
  bool require_converged = false, no_video = false;
  app.add_option("--particles", particles, "Spheres in the cup (default 20, quick 12)");
  app.add_option("--replicates", replicates, "Protocol replicates (default 10, quick 2)");
  app.add_option("--sweep", sweep, "Wide-start sweep replicates (default 50, quick 0)");
  app.add_option("--epochs", epochs, "Adam epochs (default 2000, quick 150)");
  app.add_option("--chart", cli.chart, "Orientation coordinates: rotation_vector or euler_xyz")
      ->capture_default_str();
  double converge_mm = 0;
  app.add_option("--converge-mm", converge_mm, "Position tolerance of 'converged' (default 5 mm)");
  app.add_flag("--no-video", no_video, "Skip the video of replicate 0");
  app.add_option(
      "--require-fraction", require_fraction,
      "Exit 1 unless every ANDP protocol replicate puts at least this fraction in the bowl (tests)");
  app.add_flag("--require-converged", require_converged,
               "Exit 1 unless every ANDP rollout converges (tests)");

  std::unique_ptr<Shared> shared;
  std::once_flag once;
  bool checks_ok = true;
  std::string out_dir;
  Settings settings;
  auto get = [&]() -> Shared& {
    std::call_once(once, [&] { shared = build_shared(settings, out_dir); });
    return *shared;
  };
  const int rc = andp::bench::run_driver(argc, argv, app, options, [&](const andp::bench::DriverOptions& o) {
    Settings s = cli;
    s.quick = o.quick;
    s.seed = o.seed;
    if (o.quick) {
      s.particles = 12;
      s.replicates = 2;
      s.sweep = 0;
      s.epochs = 400;
    }
    if (particles > 0) s.particles = particles;
    if (replicates >= 0) s.replicates = replicates;
    if (sweep >= 0) s.sweep = sweep;
    if (epochs > 0) s.epochs = epochs;
    if (converge_mm > 0) s.converge_position = converge_mm / 1000;
    andp::orientation_chart_from_string(s.chart);  // validate early
    out_dir = o.out_dir.empty() ? std::string(ANDP_SOURCE_DIR) + "/results/pouring" : o.out_dir;
    settings = s;
    andp::bench::DriverSpec spec;
    spec.name = "pouring";
    spec.title = "Pouring with particles: 6-D pose ANDP (simulated Panda, MuJoCo 2.2.2)";
    spec.config = to_json(s);
    const int R = s.replicates, S = s.sweep;
    spec.num_jobs = 2 * R + 2 * S;
    spec.run_job = [&, R, S](int k) {
      Shared& sh = get();
      if (k < R) return run_replicate(sh, true, false, k, true);
      if (k < 2 * R) return run_replicate(sh, false, false, k - R, true);
      if (k < 2 * R + S) return run_replicate(sh, true, true, k - 2 * R, false);
      return run_replicate(sh, false, true, k - 2 * R - S, false);
    };
    spec.summarize = [&, s, R, S](const std::vector<json>& recs, andp::bench::Report& report) {
      Shared& sh = get();
      // Demonstrations and training.
      Table demos("Demonstrations (scripted expert, recorded at 100 Hz, motionless head/tail trimmed)",
                  {"demo", "start", "duration_s", "samples", "percent_in_bowl"});
      for (size_t d = 0; d < sh.demos.demos.size(); ++d)
        demos.add_row({static_cast<long long>(d + 1), std::string("demo start ") + std::to_string(d + 1),
                       sh.demos.demos[d].t(sh.demos.demos[d].samples() - 1) - sh.demos.demos[d].t(0),
                       static_cast<long long>(sh.demos.demos[d].samples()), 100 * sh.demo_fraction[d]});
      report.add_table(demos);
      Table train("Training (AdamW, paper sizes 6-128-64-32, N = 4 for ANDP)",
                  {"method", "params", "epochs", "train_loss", "validation_loss", "seconds"});
      train.add_row({std::string("ANDP"), static_cast<long long>(sh.andp_model->num_params()),
                     static_cast<long long>(sh.andp_result.epochs), sh.andp_result.train_loss,
                     sh.andp_result.validation_loss, sh.andp_result.seconds});
      train.add_row({std::string("BC"), static_cast<long long>(sh.bc_model->num_params()),
                     static_cast<long long>(sh.bc_result.epochs), sh.bc_result.train_loss,
                     sh.bc_result.validation_loss, sh.bc_result.seconds});
      report.add_table(train);

      // Per-replicate protocol table beside the paper's.
      Table per("Protocol replicates: % of spheres in the bowl (paper: real robot, plastic objects)",
                {"replicate", "paper_percent", "andp_percent", "bc_percent", "andp_pos_err_mm",
                 "andp_rot_err_deg", "andp_t_converge_s", "andp_open_loop_pos_err_mm",
                 "andp_open_loop_rot_err_deg", "bc_pos_err_mm", "bc_rot_err_deg"});
      const auto andp_ope = column(recs, "ANDP", "protocol", "open_loop_final_position_error_mm");
      const auto andp_ore = column(recs, "ANDP", "protocol", "open_loop_final_orientation_error_deg");
      const auto andp_p = column(recs, "ANDP", "protocol", "percent_in_bowl");
      const auto bc_p = column(recs, "BC", "protocol", "percent_in_bowl");
      const auto andp_pe = column(recs, "ANDP", "protocol", "final_position_error_mm");
      const auto andp_re = column(recs, "ANDP", "protocol", "final_orientation_error_deg");
      const auto andp_tc = column(recs, "ANDP", "protocol", "time_to_converge_s");
      const auto bc_pe = column(recs, "BC", "protocol", "final_position_error_mm");
      const auto bc_re = column(recs, "BC", "protocol", "final_orientation_error_deg");
      for (int j = 0; j < R; ++j)
        per.add_row({static_cast<long long>(j + 1),
                     j < static_cast<int>(kPaperReplicates.size()) ? andp::bench::Cell(kPaperReplicates[j])
                                                                   : andp::bench::Cell(std::string("-")),
                     andp_p[j], bc_p[j], andp_pe[j], andp_re[j], andp_tc[j], andp_ope[j], andp_ore[j],
                     bc_pe[j], bc_re[j]});
      report.add_table(per);

      Table pct("Percentiles (numpy-linear) of % in the bowl, final pose error, time to converge",
                {"method", "set", "n", "p25", "median", "p75", "mean", "min", "below_50", "converged",
                 "median_pos_err_mm", "median_rot_err_deg", "median_t_converge_s"});
      auto add = [&](const std::string& method, const std::string& set, const std::vector<double>& v,
                     const std::vector<json>* rs) {
        if (v.empty()) return;
        const andp::Summary sm = andp::summarize(v);
        long long below = 0;
        for (double x : v) below += x < 50;
        if (!rs) {
          pct.add_row({method, set, static_cast<long long>(v.size()), sm.p25, sm.median, sm.p75, sm.mean,
                       sm.min, below, std::string("-"), std::string("-"), std::string("-"),
                       std::string("-")});
          return;
        }
        long long conv = 0;
        for (const auto& r : *rs)
          if (r.at("method") == method && r.at("set") == set) conv += r.at("converged").get<bool>();
        pct.add_row({method, set, static_cast<long long>(v.size()), sm.p25, sm.median, sm.p75, sm.mean,
                     sm.min, below, conv,
                     andp::percentile(column(recs, method, set, "final_position_error_mm"), 50),
                     andp::percentile(column(recs, method, set, "final_orientation_error_deg"), 50),
                     andp::percentile(column(recs, method, set, "time_to_converge_s"), 50)});
      };
      add("paper (real robot)", "protocol", kPaperReplicates, nullptr);
      for (const std::string set : {"protocol", "sweep"})
        for (const std::string method : {"ANDP", "BC"})
          add(method, set, column(recs, method, set, "percent_in_bowl"), &recs);
      report.add_table(pct);

      // Goals (not loosened): median 100 %, p25 >= 90 %, no replicate below 50 %, every ANDP rollout
      // converges.
      Table goals("Goals (ANDP, protocol replicates)", {"goal", "measured", "met"});
      const andp::Summary sa = andp::summarize(andp_p);
      long long all_conv = 0, n_andp = 0;
      for (const auto& r : recs)
        if (r.at("method") == "ANDP") {
          ++n_andp;
          all_conv += r.at("converged").get<bool>();
        }
      goals.add_row({std::string("median = 100 %"), sa.median, std::string(sa.median >= 100 ? "yes" : "no")});
      goals.add_row(
          {std::string("25th percentile >= 90 %"), sa.p25, std::string(sa.p25 >= 90 ? "yes" : "no")});
      goals.add_row(
          {std::string("no replicate below 50 %"), sa.min, std::string(sa.min >= 50 ? "yes" : "no")});
      goals.add_row({std::string("every ANDP rollout (protocol + sweep) converges"),
                     std::to_string(all_conv) + " / " + std::to_string(n_andp),
                     std::string(all_conv == n_andp ? "yes" : "no")});
      report.add_table(goals);
      std::ostringstream note;
      note << "Converged: final TCP within " << 1000 * s.converge_position << " mm and " << s.converge_angle
           << " deg of the attractor pose after " << s.duration
           << " s; time to converge = from the last sample outside that tolerance (inf: never). "
           << "Attractor = mean final demo position, chordal mean final orientation; orientation chart "
           << s.chart << ". Starts: demo start (round robin) + U(+-" << s.protocol_noise
           << ") rad per joint (protocol), U(+-" << s.sweep_noise << ") (sweep). " << s.particles
           << " spheres (r 6 mm, 1 g) per run, counted after a 1 s drain.";
      report.add_note(note.str());

      // Figure: demos and protocol rollouts over time.
      std::vector<andp::plot::Series> series;
      for (size_t d = 0; d < sh.demos.demos.size(); ++d) {
        const auto& dm = sh.demos.demos[d];
        series.push_back(
            {(dm.t.array() - dm.t(0)).matrix(), dm.x, d == 0 ? "demos" : "", andp::plot::kDemoColour, false});
      }
      for (const auto& r : recs) {
        if (!r.contains("trajectory")) continue;
        const auto& tr = r.at("trajectory");
        const int n = static_cast<int>(tr.at("t").size());
        Vec t(n);
        Mat x(6, n);
        for (int k = 0; k < n; ++k) {
          t[k] = tr.at("t")[k].get<double>();
          for (int i = 0; i < 6; ++i) x(i, k) = tr.at("x")[k][i].get<double>();
        }
        const bool is_andp = r.at("method") == "ANDP";
        const bool first = r.at("replicate").get<int>() == 0;
        series.push_back({t, x, first ? (is_andp ? "ANDP rollouts" : "BC rollouts") : "",
                          is_andp ? andp::plot::kRolloutColour : cv::Scalar(44, 160, 44), !is_andp});
      }
      andp::plot::TimeSeriesPlotConfig pc;
      pc.dim_names = {"x [m]", "y [m]", "z [m]", "s r_x [m]", "s r_y [m]", "s r_z [m]"};
      pc.title = "Pouring: TCP pose (orientation relative to the attractor) - demos, ANDP and BC replicates";
      andp::plot::save_png(report.path("pouring_time_series.png"), andp::plot::plot_time_series(series, pc));
      report.add_figure("pouring_time_series.png", "TCP position and orientation coordinates over time");

      if (!no_video && R > 0) {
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
          sim::VideoWriter video(report.path("pouring_replicate1.mp4"), w, h, vwc);
          cv::Mat frame;
          run_replicate(sh, true, false, 0, false, [&](int step, const mjModel*, const mjData* d) {
            if (step % 4 == 0) {
              renderer.render_rgb(d, -1, frame);
              video.write(frame);
            }
          });
          video.close();
          const std::string file = std::filesystem::path(video.path()).filename().string();
          report.add_figure(file, "ANDP protocol replicate 1 (video, 25 fps, real time)");
        } catch (const std::exception& e) {
          report.add_note(std::string("Video skipped: ") + e.what());
        }
      }
      report.add_figure(
          "demos.csv",
          "The demonstrations (andp demo CSV: x y z [m], r_x r_y r_z [rad] rel. to the attractor)");

      if (require_fraction >= 0)
        for (double v : andp_p)
          if (v < 100 * require_fraction) checks_ok = false;
      if (require_converged && all_conv != n_andp) checks_ok = false;
    };
    return spec;
  });
  if (rc != 0) return rc;
  if (!checks_ok) {
    std::cerr << "driver_sim_pouring: required fraction / convergence not met (see " << out_dir
              << "/pouring.md)\n";
    return 1;
  }
  return 0;
}
