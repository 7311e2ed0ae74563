#pragma once
// The pouring experiment (benchmarks/driver_sim_pouring.cpp), split along its concepts:
//   setup.cpp     configuration, the scene, the scripted demonstrations, ANDP and BC trained on them
//   rollouts.cpp  one replicate (closed loop on the simulated Panda, plus the field open loop), the video
//   summary.cpp   tables, goals and the figure
// Units: metres, seconds, radians (degrees where a name says so).
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/data/demonstrations.hpp"
#include "andp/data/orientation.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "sim/pouring.hpp"
#include "support/results.hpp"

namespace andp::bench::pouring {

using andp::Mat;
using andp::Mat3;
using andp::Vec;
using andp::Vec3;
using nlohmann::json;
namespace sim = andp::sim;

constexpr double kPi = 3.14159265358979323846;
// The paper's 10 replicates (% of objects in the bowl).
extern const std::vector<double> kPaperReplicates;
// The replicate starts' centres (hand down, cup upright): the experiment's start pose and two others to its
// left/right, nearer/farther. The protocol's and the sweep's starts are drawn around these, round robin.
extern const std::vector<sim::JointArray> kReplicateStarts;
// The demonstration start configurations: the three replicate centres, then a low start (shoulder and
// elbow bent further, turned 0.25 rad at joints 1 and 5). Settings::demos takes the first N.
extern const std::vector<sim::JointArray> kDemoStarts;

struct Settings {
  bool quick = false;
  // Records the demonstrations and draws the replicate starts; training seed t (0-based) is seed + t, so
  // every training seed meets the same demos and the same starts and only the models differ.
  uint64_t seed = 1;
  int train_seeds = 5;  // ANDP and BC trained once per training seed, each run from every start
  // Draws the replicate starts instead of `seed` (0: seed): a validation set of starts apart from the
  // protocol's, with the same demos and models, on which a recipe may be chosen.
  uint64_t start_seed = 0;
  // Demonstrations recorded (the first `demos` of kDemoStarts). The paper's text says three demonstrations,
  // its authors' data file holds four. Chosen on the validation sweep (--start-seed 1001, training seeds 3
  // and 4, results/pouring/recipe_selection.md): with three, 49/50 runs of each seed converged, the two
  // misses rested the hand on a bowl wall after coming in from a low start the demos never visited; with the
  // fourth, from such a start, 50/50 each. The three-demo form is the ablation pouring_3_demos.
  int demos = 4;
  // Of the paper-like 20-50; physics + controller run at 2.5x real time with 30 (micro_sim).
  int particles = 30;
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
  // The learner's corrective copies (andp::LearnerConfig): displaced copies of the samples, each pulled back
  // onto its sample. Chosen on a validation sweep (starts of --start-seed 1001, never the protocol's or the
  // sweep's; training seeds 1-2; 100 runs each, results/pouring/recipe_selection.md): converged 92/100 with
  // the learner's default (2 copies at 0.1 std), 97 (2, 0.3), 99 (4, 0.3), 96 (4, 0.6). Farther copies
  // teach the field to rejoin the demos (which pass above the bowl) from starts the demos never visited.
  int corrective_copies = 4;
  double corrective_noise = 0.3;
  double converge_position = 0.005;  // m
  double converge_angle = 2.0;       // deg
  bool video = true;                 // a video of the worst ANDP protocol replicate (made by the summary)
  std::string demo_csv;              // written by the driver (in the results folder); empty: out/demos.csv
};

json to_json(const Settings& s);

// The training seed of seed index t (0-based): the learners' and trainers' seed.
inline uint64_t train_seed(const Settings& s, int t) { return s.seed + static_cast<uint64_t>(t); }

// Job layout: one block per training seed, [ANDP protocol R, BC protocol R, ANDP sweep S, BC sweep S].
struct JobLayout {
  int replicates = 0, sweep = 0, train_seeds = 0;
  int per_seed() const { return 2 * replicates + 2 * sweep; }
  int replicate_jobs() const { return per_seed() * train_seeds; }
  int seed_index(int k) const { return k / per_seed(); }
};

// The models of one training seed (null until trained: a shard trains only the seeds of its jobs).
struct SeedModels {
  uint64_t seed = 0;
  std::shared_ptr<andp::AndpModel> andp_model;
  std::shared_ptr<andp::BcModel> bc_model;
  andp::TrainResult andp_result, bc_result;
};

// Everything the replicates share: built once per process (the harness's setup), deterministic, so the
// shards of a job array agree.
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
  std::vector<SeedModels> models;  // by training seed index
  // How both were trained (their model files' training section): configs, states, velocity estimation; the
  // seeds in them are training seed index 0's (SeedModels::seed names the others').
  andp::LearnerConfig learner;
  andp::TrainerConfig trainer;
  andp::VelocityConfig velocity;
  Mat train_x;
};

// The pose trajectory as states: x = [p; scale * r], r the orientation coordinates relative to R_star.
Mat pose_matrix(const sim::PoseTrajectory& tr, const Mat3& R_star, andp::OrientationChart chart,
                double scale);

// Records the demonstrations (saved to the demo CSV in out_dir unless s.demo_csv names one) and trains
// ANDP and BC from that file for each training seed index in `seed_indices`.
std::unique_ptr<Shared> build_shared(const Settings& s, const std::string& out_dir,
                                     const std::vector<int>& seed_indices);

// Where a shard leaves the models of training seed index t (method "andp" or "bc") for the merge, which
// films the worst replicate with them: <out>/shards/, removed with the shard files.
std::string handoff_model_path(const std::string& out_dir, const std::string& method, int t);

// The shared state for filming a replicate of seed index t after the jobs ran: the demos recorded again and
// seed t's models read from the shards' hand-off files, or trained again when those are missing.
std::unique_ptr<Shared> shared_for_video(const Settings& s, const std::string& out_dir, int t);

// What the summary needs of the shared state (the demos and their outcome): the harness keeps it in shard
// files, so a merge needs no retraining. The training results travel in the replicate records.
json setup_record(const Shared& sh);

// One model's training summary (params, epochs, losses, seconds).
json training_record(long long params, const andp::TrainResult& r);

// One replicate of a set (sweep or protocol) with training seed index t's ANDP or BC policy; the record of
// its outcome (with "train_seed"; replicate 0 of each set also carries its model's "training").
json run_replicate(Shared& sh, int t, bool andp_policy, bool sweep, int j, bool keep_trajectory,
                   const sim::EpisodeObserver& observer = {});

// The worst ANDP protocol replicate of `records` (fewest spheres in the bowl, then the largest final
// position error, then the first in job order): {"train_seed_index", "replicate", "record"}. Throws if there
// is none.
json worst_protocol_replicate(const Settings& s, const std::vector<json>& records);

// Renders training seed index t's ANDP protocol replicate j into out_dir/pouring_worst_replicate.mp4 (the
// rollout is deterministic, so it is the run the tables report; the record says how many spheres it put in
// the bowl this time); the record names the file, or says why there is none.
json record_video(Shared& sh, const std::string& out_dir, int t, int j);

// Tables, goals, figures. `records`: the replicates in job order (JobLayout); `video`: record_video's
// record (null: none made). Goals hold only when they hold for every training seed. Returns whether the
// ANDP protocol replicates all put at least require_fraction in the bowl (if >= 0) and, if
// require_converged, every ANDP rollout converged.
bool summarize_pouring(const Settings& s, const json& setup, const std::vector<json>& records,
                       const json& video, double require_fraction, bool require_converged,
                       andp::bench::Report& report);

}  // namespace andp::bench::pouring
