#pragma once
// The multi-task image experiments (benchmarks/driver_sim_multitask.cpp), split along their concepts:
//   setup.cpp        configuration, the training data (with the x_c-noise copies), models trained and cached
//   closed_loop.cpp  the simulated world, one closed-loop run, the stability certificate of a model
//   metrics.cpp      per-run metrics (final distance, DTW/N, task identification, pushes)
//   summary.cpp      percentile tables, goals, CI metrics and figures
// Units: metres, seconds, newtons.
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "andp/core/cnn.hpp"
#include "andp/data/image_augmentation.hpp"
#include "andp/io/model_io.hpp"
#include "andp/learn/image_learner.hpp"
#include "andp/learn/trainer.hpp"
#include "andp/methods/dmp/dmp.hpp"
#include "andp/methods/image_input.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/panda_sim.hpp"
#include "sim/perturbation.hpp"
#include "sim/scene.hpp"
#include "sim/sign_board.hpp"
#include "support/results.hpp"

namespace andp::bench::multitask {

// A view of a camera frame (CV_8UC1) for the image policies; throws std::invalid_argument otherwise.
inline andp::GreyImage grey_view(const cv::Mat& grey) {
  if (grey.empty() || grey.type() != CV_8UC1)
    throw std::invalid_argument("multitask: the camera frame is not an 8-bit grey picture");
  return {grey.ptr<std::uint8_t>(), grey.rows, grey.cols, static_cast<int>(grey.step)};
}

using andp::Mat;
using andp::Vec;
using nlohmann::json;
namespace sim = andp::sim;

struct Config {
  bool quick = false;
  // Training seeds (each trains its own models): a goal holds only if it holds for every seed. 6, not 5, so
  // that 2 or 3 shards split the seeds evenly (jobs are interleaved by seed) and none trains a model twice.
  int seeds = 6;
  int starts = 3;  // start poses per sign: 0 = the paper's, k > 0 = joint jitter
  // Start perturbations: N(0, start_jitter^2) added to each joint (start k > 0). 0.02 rad moves the TCP by
  // ~2-4 cm, the displacement of the paper's t = 0 push; the stress runs (not part of the goals, reported
  // beside them) use the same directions at 0.05 rad, 6-9 cm, half the sine's amplitude.
  double start_jitter = 0.02;   // rad, std per joint
  double stress_jitter = 0.05;  // rad
  // Added to the training seed where the jittered starts are drawn: another set of starts (same models), a
  // validation set apart from the protocol's (0) on which a recipe may be chosen.
  int start_seed_offset = 0;
  int stress_starts = 2;                 // per sign and seed (0 = none)
  int random_pushes = 2;                 // per sign, besides the paper's pair
  double push_min = 50, push_max = 150;  // N
  double push_duration = 0.2;            // s
  double run_seconds = 15;
  double camera_hz = 25;
  double switch_time = 1.0;
  std::vector<double> noise_percent = {1.0, 3.0};
  double goal_radius = 0.005;  // m: converged / final-distance goal
  double recover_radius =
      0.01;               // m: a push is recovered once the TCP is back within this of the unpushed path
  int image_size = 64;    // network input (the data set's 64x64 is area-downsampled in quick mode)
  int sample_stride = 2;  // training samples: every k-th 100 Hz sample
  andp::CnnConfig cnn;    // ANDP trunk + head
  std::vector<int> bc_fc = {512, 256, 128, 64, 32};
  int num_systems = 12;          // why 12: results/multitask/recipe_selection.md
  bool paper_cnn = false;        // --paper-cnn: the ANDP alone, with the paper's 64x64 network
  int certificate_starts = 300;  // random starts per sign image in the certificate's rollouts
  double eps_fraction = 0.1;
  std::string xc_scaling = "isotropic";  // of the network's x_c input: see andp::Cnn::XcScaling
  double network_xc_noise = 0.0;         // m, see andp::ImageLearnerConfig
  // ANDP recipe, see andp::ImageLearnerConfig (its defaults).
  bool learned_metric = andp::ImageLearnerConfig{}.learned_metric;
  int corrective_copies = andp::ImageLearnerConfig{}.corrective_copies;
  double direction_weight = andp::ImageLearnerConfig{}.direction_weight;
  // Shifted/turned copies of the training pictures (andp/data/image_augmentation.hpp), warped at the data
  // set's 64x64 before downsampling: the hand turns by up to ~6 deg (7 px) at a jittered start.
  andp::ImageAugmentationConfig augment;
  andp::TrainerConfig trainer;
  std::string data_dir;

  json to_json() const {
    return {{"quick", quick},
            {"seeds", seeds},
            {"starts", starts},
            {"start_jitter_rad", start_jitter},
            {"stress_jitter_rad", stress_jitter},
            {"start_seed_offset", start_seed_offset},
            {"stress_starts", stress_starts},
            {"random_pushes", random_pushes},
            {"push_range_N", {push_min, push_max}},
            {"push_duration_s", push_duration},
            {"run_seconds", run_seconds},
            {"camera_hz", camera_hz},
            {"switch_time_s", switch_time},
            {"noise_percent", noise_percent},
            {"goal_radius_m", goal_radius},
            {"recover_radius_m", recover_radius},
            {"image_size", image_size},
            {"sample_stride", sample_stride},
            {"cnn", json(cnn)},
            {"bc_fc", bc_fc},
            {"num_systems", num_systems},
            {"certificate_starts", certificate_starts},
            {"paper_cnn", paper_cnn},
            {"eps_fraction", eps_fraction},
            {"xc_scaling", xc_scaling},
            {"network_xc_noise_m", network_xc_noise},
            {"learned_metric", learned_metric},
            {"corrective_copies", corrective_copies},
            {"direction_weight", direction_weight},
            {"augment",
             {{"copies", augment.copies},
              {"max_shift_px", augment.max_shift},
              {"max_rotation_deg", augment.max_rotation_deg},
              {"seed", augment.seed}}},
            {"trainer", json(trainer)}};
  }
};

Config make_config(bool quick);

struct Data {
  std::vector<std::string> tasks;  // per demo
  std::vector<Mat> demo_paths;     // 3 x T recorded positions per demo (untrimmed)
  std::vector<Vec> demo_times;
  // The time-indexed baseline: one DMP per demo (sign), fitted to its trimmed positions and velocities
  // (andp::DmpConfig's defaults); it is given the sign, it does not see it.
  std::vector<std::shared_ptr<const andp::DmpModel>> dmps;
  Mat xc, xdot, pixels;  // training arrays (subsampled)
  Vec attractor;
  double extent = 0;  // largest side of the demos' bounding box (m)
};

// Loads data/multitask (recording it when missing) and builds the training arrays.
Data load_data(const Config& cfg);

// The model of `kind` ("andp" or "cnn_bc") for `seed`: from build/multitask_cache, trained there when
// missing.
andp::ModelFile train_or_load(const Config& cfg, const Data& data, const std::string& kind, int seed);

struct World {
  sim::Scene scene;
  sim::PandaSim sim;
  sim::SignBoard board;
  sim::OffscreenRenderer camera;
  int cam;
  std::unique_ptr<sim::OffscreenRenderer> video_cam;
  // The hand orientation the demos hold (the start pose's); a jittered start turns back to it.
  Eigen::Matrix3d demo_orientation;
  explicit World(const std::string& xml)
      : scene(xml),
        sim(scene),
        board(scene),
        camera(scene.model(), 64, 64),
        cam(scene.camera_id("hand_cam")) {
    sim.reset(sim::kStartPose);
    sim.observe();
    demo_orientation = sim.tcp_rotation();
  }
};

// What the closed loop asks of a policy: the camera picture when a frame arrives, and each control step
// (dt apart) the velocity command at the observed position. Allocation-free after construction.
class ClosedLoopPolicy {
 public:
  virtual ~ClosedLoopPolicy() = default;
  virtual void reset() {}  // a run begins (simulate calls it)
  virtual void see(const cv::Mat& grey) = 0;
  virtual void command(const Vec& x, double dt, Vec& v) = 0;
};

// An image policy (ANDP, CNN): the picture through set_image, the command its field at x.
class ImagePolicyLoop final : public ClosedLoopPolicy {
 public:
  explicit ImagePolicyLoop(andp::ImageVelocityField& policy) : policy_(policy) {}
  void see(const cv::Mat& grey) override { policy_.set_image(grey_view(grey)); }
  void command(const Vec& x, double, Vec& v) override { policy_.evaluate(x, v); }

 private:
  andp::ImageVelocityField& policy_;
};

// A DMP coupled to the robot: its state [y; z; s; y0] starts at the first observed position (at rest, phase
// 1); each step y is the observed position, the command is ydot = z / tau, and z and s advance by one Euler
// step. The phase runs with time whatever happens to the hand: the time-indexed policy the paper argues
// against. The picture is ignored (the DMP of the shown sign is chosen beforehand).
class DmpLoop final : public ClosedLoopPolicy {
 public:
  explicit DmpLoop(const std::shared_ptr<const andp::DmpModel>& dmp);
  void reset() override { started_ = false; }
  void see(const cv::Mat&) override {}
  void command(const Vec& x, double dt, Vec& v) override;

 private:
  andp::DmpSystem system_;
  Vec state_, rate_;
  bool started_ = false;
};

// Sign index (sim::Sign) of a task name: the sign shown for a task is the one of the same name.
int sign_index(const std::string& task);

struct RunSpec {
  std::string experiment;
  int sign = 0;        // demo index shown first
  int switch_to = -1;  // demo index shown from switch_time on (-1: none)
  int start = 0;
  double jitter = 0;  // rad, of the start pose (start > 0)
  std::vector<sim::Push> pushes;
  double noise_std = 0;  // m
  std::string video;     // path, empty = none
};

struct RunResult {
  Vec t;
  Mat p;      // 3 x T true TCP positions
  Mat q;      // 7 x T joint positions (diagnosis: --verbose 2 dumps them)
  Vec s_min;  // smallest singular value of the TCP Jacobian per step
  bool finite = true;
};

// One closed-loop run of `policy` in the world.
RunResult simulate(World& w, const Config& cfg, ClosedLoopPolicy& policy, const RunSpec& spec,
                   const std::vector<std::string>& tasks, int seed);

// The stability certificate of a trained image ANDP: the matrix part (every A_i + A_i^T positive definite,
// which holds whatever the network outputs) and, for each sign, rollouts of the DS from random starts in
// 3x the training box with the network seeing that sign's picture from the start pose.
json certificate_record(World& w, const Config& cfg, const Data& data, const andp::ModelFile& mf, int seed);

json run_metrics(const Config& cfg, const Data& data, const RunResult& r, int shown);

// The switch: does the motion after the new sign appears follow the new sign's demo? The part of the run
// from switch_time on is matched by open-begin DTW/N against each demo (it may join a demo anywhere, both
// end at the attractor); identified = the new sign's demo is the closest.
void add_after_switch_metrics(const Config& cfg, const Data& data, const RunResult& r, int shown, json& m);

json push_metrics(const Config& cfg, const RunResult& pushed, const RunResult& nominal,
                  const std::vector<sim::Push>& pushes);

json trajectory_json(const RunResult& r);

// --verbose 2: every run's TCP path as CSV (t, x, y, z) for diagnosis; not part of the results.
void dump_trajectory(const std::string& dir, const std::string& name, const RunResult& r);

struct Job {
  int seed;
  std::string model;       // "andp", "cnn_bc" or "dmp" (push runs only)
  std::string experiment;  // multitask, switch, push, noise
  int sign = 0, start = 0;
  double noise_percent = 0;
};

// Jobs of the seeds interleaved (seed 1 job 0, seed 2 job 0, seed 1 job 1, ...), the order of the tables;
// `--shard i/n` regroups them by model and seed (the driver's job_cost), so a shard trains few models.
std::vector<Job> make_jobs(const Config& cfg, uint64_t base_seed);

std::string job_name(const Job& j);

void summarize_multitask(const Config& cfg, const std::vector<json>& records, andp::bench::Report& report);

}  // namespace andp::bench::multitask
