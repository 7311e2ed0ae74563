#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>

#include "andp/data/demo_csv.hpp"
#include "andp/data/pose_demos.hpp"
#include "andp/data/prepare.hpp"
#include "andp/io/model_io.hpp"
#include "common/eigen_json.hpp"
#include "pouring/pouring.hpp"

namespace andp::bench::pouring {

const std::vector<double> kPaperReplicates = {90, 100, 50, 60, 100, 100, 100, 30, 100, 100};

const std::vector<sim::JointArray> kReplicateStarts = {{0.0, 0.0, 0.0, -kPi / 2, 0.0, kPi / 2, kPi / 4},
                                                       {-0.35, 0.15, 0.0, -2.0, 0.0, 2.15, kPi / 4},
                                                       {0.3, -0.2, 0.0, -1.75, 0.0, 1.55, kPi / 4}};

const std::vector<sim::JointArray> kDemoStarts = [] {
  std::vector<sim::JointArray> starts = kReplicateStarts;
  starts.push_back({-0.25, 0.3, 0.0, -2.05, 0.25, 2.25, kPi / 4});
  return starts;
}();

json to_json(const Settings& s) {
  return {{"quick", s.quick},
          {"train_seeds", s.train_seeds},
          {"start_seed", s.start_seed == 0 ? s.seed : s.start_seed},
          {"demos", s.demos},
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
          {"corrective_copies", s.corrective_copies},
          {"corrective_noise", s.corrective_noise},
          {"converge_position_m", s.converge_position},
          {"converge_angle_deg", s.converge_angle},
          {"control_hz", 100},
          {"physics_dt_s", 0.002},
          {"sim", json(sim::pouring_sim_config())}};  // the controller's gains, leash and keep-out box
}

Mat pose_matrix(const sim::PoseTrajectory& tr, const Mat3& R_star, andp::OrientationChart chart,
                double scale) {
  return andp::pose_states(tr.position, tr.rotation, andp::PoseChart{chart, R_star, scale});
}

namespace {

// The demonstrations: the expert with per-demo variation from the first s.demos starts, recorded at the
// control rate.
void record_demos(Shared& sh, const Settings& s) {
  std::mt19937_64 rng(s.seed * 7919 + 17);
  sim::PouringExpertConfig base;
  if (s.demos < 1 || s.demos > static_cast<int>(kDemoStarts.size()))
    throw std::invalid_argument("pouring: demos = " + std::to_string(s.demos) + " (expected 1 to " +
                                std::to_string(kDemoStarts.size()) + ")");
  for (int d = 0; d < s.demos; ++d) {
    const sim::PouringExpertConfig ec = sim::vary_expert(base, rng);
    sim::PouringEpisodeConfig epc;
    epc.start = kDemoStarts[d];
    epc.duration = sim::expert_duration(ec) + ec.hold_time;
    sh.sim->reset(epc.start);
    const sim::PosePolicy expert =
        sim::make_expert_policy(ec, sh.sim->tcp_position(), sh.sim->tcp_rotation());
    const sim::PouringEpisode ep = sim::run_pouring_episode(*sh.scene, *sh.sim, expert, epc);
    sh.demo_poses.push_back(ep.trajectory);
    sh.demo_fraction.push_back(ep.fraction_in_bowl);
  }
}

// Attractor: mean final position and chordal mean final orientation of the recorded (untrimmed) demos.
void set_attractor(Shared& sh) {
  std::vector<Mat3> final_rotations;
  sh.p_star.setZero();
  for (const auto& tr : sh.demo_poses) {
    final_rotations.push_back(tr.rotation.back());
    sh.p_star += tr.position.back();
  }
  sh.p_star /= sh.demo_poses.size();
  sh.R_star = andp::chordal_mean(final_rotations);
  sh.attractor = Vec::Zero(6);
  sh.attractor.head<3>() = sh.p_star;
}

// The demos as pose states, saved to the demo CSV (s.demo_csv, default out_dir/demos.csv) and read back for
// training, as a user of the CSV would.
andp::PreparedData save_and_prepare_demos(Shared& sh, const Settings& s, const std::string& out_dir) {
  andp::DemoSet set;
  set.state_names = {"x", "y", "z", "r_x", "r_y", "r_z"};
  set.source = "pouring expert";
  for (size_t d = 0; d < sh.demo_poses.size(); ++d) {
    andp::Demonstration demo;
    demo.id = static_cast<int>(d) + 1;
    demo.t = Eigen::Map<const Vec>(sh.demo_poses[d].time.data(), sh.demo_poses[d].size());
    demo.x = pose_matrix(sh.demo_poses[d], sh.R_star, sh.chart, s.rotation_scale);
    set.demos.push_back(demo);
  }
  // Trim the motionless head/tail before saving, so the file holds no stationary samples.
  andp::VelocityConfig vc;
  vc.trim_motionless = true;
  andp::estimate_velocities(set, 6, vc);
  const std::string csv = s.demo_csv.empty() ? out_dir + "/demos.csv" : s.demo_csv;
  std::filesystem::create_directories(std::filesystem::path(csv).parent_path());
  andp::save_demo_csv(csv, set);
  // Already trimmed; the attractor is the pose above.
  vc.trim_motionless = false;
  andp::PreparedData data = andp::prepare(andp::load_demo_csv(csv), 6, vc, sh.attractor);
  sh.demos = data.demos;
  sh.velocity = vc;
  sh.train_x = data.x;
  return data;
}

// How ANDP and BC are trained (training seed index 0's seed; each seed's models set their own).
void set_training_configs(Shared& sh, const Settings& s) {
  andp::LearnerConfig& lc = sh.learner;
  lc.hidden = s.hidden;
  lc.num_systems = s.num_systems;
  lc.seed = train_seed(s, 0);
  lc.eps_fraction = s.eps_fraction;
  lc.corrective_copies = s.corrective_copies;
  lc.corrective_noise = s.corrective_noise;
  // Pouring's recipe was chosen on its own validation starts before the rollout loss existed; its models
  // train on stacked samples (no per-sample times), so the rollout term stays off here.
  lc.rollout_weight = 0.0;
  andp::TrainerConfig& tc = sh.trainer;
  tc.optimizer = "adam";
  tc.epochs = s.epochs;
  tc.batch_size = s.batch;
  tc.learning_rate = s.learning_rate;
  tc.weight_decay = s.weight_decay;
  tc.patience = 0;
  tc.validation_fraction = 0.1;
  tc.seed = lc.seed;
  tc.checkpoint_every = 0;
}

// ANDP and BC of each training seed index in `seed_indices` not trained yet.
void train_models(Shared& sh, const andp::PreparedData& data, const std::vector<int>& seed_indices) {
  andp::LearnerConfig lc = sh.learner;
  andp::TrainerConfig tc = sh.trainer;
  sh.models.resize(sh.s.train_seeds);
  for (const int t : seed_indices) {
    SeedModels& m = sh.models.at(t);
    if (m.andp_model) continue;
    m.seed = train_seed(sh.s, t);
    lc.seed = tc.seed = m.seed;
    auto a = andp::train_andp(data.x, data.xdot, sh.attractor, lc, tc, nullptr);
    m.andp_model = a.model;
    m.andp_result = a.result;
    auto b = andp::train_bc(data.x, data.xdot, sh.attractor, lc, tc, nullptr);
    m.bc_model = b.model;
    m.bc_result = b.result;
  }
}

}  // namespace

std::unique_ptr<Shared> build_shared(const Settings& s, const std::string& out_dir,
                                     const std::vector<int>& seed_indices) {
  auto sh = std::make_unique<Shared>();
  sh->s = s;
  sh->chart = andp::orientation_chart_from_string(s.chart);
  sim::PouringSceneConfig sc;
  sc.num_particles = s.particles;
  sh->scene = std::make_unique<sim::PouringScene>(sc);
  sh->sim = std::make_unique<sim::PandaSim>(sh->scene->scene(), sim::pouring_sim_config());
  record_demos(*sh, s);
  set_attractor(*sh);
  const andp::PreparedData data = save_and_prepare_demos(*sh, s, out_dir);
  set_training_configs(*sh, s);
  train_models(*sh, data, seed_indices);
  return sh;
}

std::string handoff_model_path(const std::string& out_dir, const std::string& method, int t) {
  return out_dir + "/shards/pouring_" + method + "_seed_index" + std::to_string(t) + ".model.json";
}

std::unique_ptr<Shared> shared_for_video(const Settings& s, const std::string& out_dir, int t) {
  const std::string andp_file = handoff_model_path(out_dir, "andp", t);
  const std::string bc_file = handoff_model_path(out_dir, "bc", t);
  if (!std::filesystem::exists(andp_file) || !std::filesystem::exists(bc_file))
    return build_shared(s, out_dir, {t});
  const andp::ModelFile a = andp::load_model(andp_file), b = andp::load_model(bc_file);
  // A file left by a run of another configuration (a reused shard folder) is not used.
  if (a.training.value("driver_config", json()) != to_json(s) ||
      b.training.value("driver_config", json()) != to_json(s))
    return build_shared(s, out_dir, {t});
  auto sh = build_shared(s, out_dir, {});
  SeedModels& m = sh->models.at(t);
  m.seed = train_seed(s, t);
  m.andp_model = a.andp();
  m.bc_model = b.as<andp::BcModel>();
  if (!m.bc_model) throw std::runtime_error(bc_file + ": not a bc model");
  return sh;
}

json training_record(long long params, const andp::TrainResult& r) {
  return json{{"params", params},
              {"epochs", r.epochs},
              {"train_loss", r.train_loss},
              {"validation_loss", r.validation_loss},
              {"seconds", r.seconds}};
}

json setup_record(const Shared& sh) {
  json demos = json::array();
  for (size_t d = 0; d < sh.demos.demos.size(); ++d) {
    const andp::Demonstration& dm = sh.demos.demos[d];
    // One row of the 6 pose entries per sample.
    const andp::Mat x = dm.x.topRows(6).transpose();
    demos.push_back({{"t", dm.t}, {"x", x}, {"fraction_in_bowl", sh.demo_fraction[d]}});
  }
  return {{"demos", demos}};
}

}  // namespace andp::bench::pouring
