// The paper's image-conditioned multi-task experiments on the simulated Panda (MuJoCo), ANDP against the
// plain-CNN baseline (same trunk, velocity regressed directly), in four sub-experiments:
//   multitask  one model, each sign shown in turn, 15 s per run, from several start poses
//   switch     line sign shown, replaced by the sine sign at t = 1 s
//   push       pushes on the hand at t = 0 ([-50, -100, -80] N, 0.2 s) and t = 5 s ([0, 100, 100] N, 0.3 s),
//              plus random pushes (direction uniform on the sphere, magnitude and time uniform in ranges)
//   noise      Gaussian noise on the observed TCP position, std = 1 % and 3 % of the motion's extent (the
//              largest side of the demos' bounding box, ~0.40 m: 4 mm and 12 mm per axis)
// Models are trained once per seed on the multi-task data set (data/multitask, recorded by
// make_multitask_dataset when missing) and cached in build/multitask_cache.
//
// Closed loop: control 100 Hz; the hand camera (64x64 grey, rendered as in the data set) is rendered at
// camera_hz and fed to set_image(); the policy's DS part runs every control step on the (noisy) observed
// position; the TCP follows the commanded velocity through the task-space controller.
// Units: metres, seconds, newtons.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "andp/certificate.hpp"
#include "andp/demonstrations.hpp"
#include "andp/image_augmentation.hpp"
#include "andp/image_dataset.hpp"
#include "andp/image_learner.hpp"
#include "andp/metrics.hpp"
#include "andp/model_io.hpp"
#include "andp/plot.hpp"
#include "andp/run_info.hpp"
#include "andp/statistics.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/panda_sim.hpp"
#include "sim/perturbation.hpp"
#include "sim/scene.hpp"
#include "sim/sign_board.hpp"
#include "sim/video_writer.hpp"
#include "support/driver.hpp"
#include "tools/multitask_dataset.hpp"

namespace {

using andp::Mat;
using andp::Vec;
using nlohmann::json;
namespace sim = andp::sim;

struct Config {
  bool quick = false;
  int seeds = 2;
  int starts = 3;                        // start poses per sign: 0 = the paper's, k > 0 = joint jitter
  // Start perturbations: N(0, start_jitter^2) added to each joint (start k > 0). 0.02 rad moves the TCP by
  // ~2-4 cm, the displacement of the paper's t = 0 push; the stress runs (not part of the goals, reported
  // beside them) use the same directions at 0.05 rad, 6-9 cm, half the sine's amplitude.
  double start_jitter = 0.02;            // rad, std per joint
  double stress_jitter = 0.05;           // rad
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
  int num_systems = 8;
  bool paper_cnn = false;  // --paper-cnn: the ANDP alone, with the paper's 64x64 network
  int certificate_starts = 300;  // random starts per sign image in the certificate's rollouts
  double eps_fraction = 0.1;
  std::string xc_scaling = "isotropic";  // of the network's x_c input: see andp::Cnn::XcScaling
  double network_xc_noise = 0.0;         // m, see andp::ImageLearnerConfig
  // Shifted/turned copies of the training pictures (andp/image_augmentation.hpp), warped at the data set's
  // 64x64 before downsampling: the hand turns by up to ~6 deg (7 px) at a jittered start.
  andp::ImageAugmentationConfig augment;
  andp::TrainerConfig trainer;
  std::string data_dir;

  json to_json() const {
    return {{"quick", quick},
            {"seeds", seeds},
            {"starts", starts},
            {"start_jitter_rad", start_jitter},
            {"stress_jitter_rad", stress_jitter},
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
            {"cnn", andp::to_json(cnn)},
            {"bc_fc", bc_fc},
            {"num_systems", num_systems},
            {"certificate_starts", certificate_starts},
            {"paper_cnn", paper_cnn},
            {"eps_fraction", eps_fraction},
            {"xc_scaling", xc_scaling},
            {"network_xc_noise_m", network_xc_noise},
            {"augment",
             {{"copies", augment.copies},
              {"max_shift_px", augment.max_shift},
              {"max_rotation_deg", augment.max_rotation_deg},
              {"seed", augment.seed}}},
            {"trainer", andp::to_json(trainer)}};
  }
};

Config make_config(bool quick) {
  Config c;
  c.quick = quick;
  c.trainer.optimizer = "adam";
  c.trainer.batch_size = 64;
  c.trainer.learning_rate = 1e-3;
  c.trainer.weight_decay = 1e-2;
  c.trainer.validation_fraction = 0.1;
  c.trainer.patience = 0;
  c.trainer.log_every = 10;
  // Images are area-downsampled from the data set's 64x64 to 16x16 (16 -> 14 -> 7 -> 5 -> 2: 8 x 2 x 2 = 32
  // features). Measured: the paper-sized 64x64 network (1.04 M parameters) did not learn within a 150 s
  // budget on this 2-core machine (99 Adam epochs, loss 2.17, worse than predicting zero), while this one
  // trains a thousand epochs in seconds.
  c.image_size = 16;
  c.cnn = andp::CnnConfig{};
  c.cnn.height = c.cnn.width = 16;
  c.cnn.channels = {4, 8};
  c.cnn.kernel = 3;
  c.trainer.learning_rate = 3e-3;
  c.trainer.weight_decay = 1e-4;
  // Four copies of every sample, each with its own draw of noise on the network's x_c (2 cm per axis).
  // Measured (full run, 2 seeds, starts jittered by 0.05 rad): multi-task identification 10/12 with it,
  // 9/12 without (switch 4/4 both) -- a small effect, kept because it costs only training time. Warping
  // the copies' pictures as well (6 px, 4 deg) made things worse (switch 0/4, identification 9/12, one
  // push not recovered): the sign's place in the picture is a useful cue of where the hand is, so the
  // pictures stay as recorded (max_shift 0).
  c.augment.copies = 3;
  c.augment.max_shift = 0.0;
  c.augment.max_rotation_deg = 0.0;
  c.network_xc_noise = 0.02;
  c.cnn.fc_hidden = {128, 64};
  c.bc_fc = {128, 64, 32};
  c.trainer.max_seconds = 90;
  if (quick) {  // the CI's regression run: the full recipe on one seed, fewer epochs and runs
    c.seeds = 1;
    c.starts = 2;
    c.stress_starts = 0;
    c.random_pushes = 1;
    c.noise_percent = {3.0};
    c.bc_fc = {32, 32};
    c.trainer.epochs = 300;
    c.certificate_starts = 100;
  } else {
    c.starts = 3;
    c.trainer.epochs = 500;  // x4 samples with the copies
  }
  return c;
}

// ---- data ------------------------------------------------------------------------------------------

struct Data {
  std::vector<std::string> tasks;  // per demo
  std::vector<Mat> demo_paths;     // 3 x T recorded positions per demo (untrimmed)
  std::vector<Vec> demo_times;
  Mat xc, xdot, pixels;  // training arrays (subsampled)
  Vec attractor;
  double extent = 0;  // largest side of the demos' bounding box (m)
};

Data load_data(const Config& cfg) {
  if (!std::filesystem::exists(cfg.data_dir + "/dataset.json")) {
    std::cerr << "[multitask] recording the data set into " << cfg.data_dir << "\n";
    andp::tools::record_multitask_dataset(cfg.data_dir, andp::tools::MultitaskRecorderConfig{});
  }
  andp::MultitaskDataset ds = andp::load_multitask_dataset(cfg.data_dir);
  Data d;
  d.tasks = ds.task_names;
  d.attractor = andp::mean_final_point(ds.demos, 3);  // the recorded ends, before trimming
  Vec lo = Vec::Constant(3, 1e9), hi = Vec::Constant(3, -1e9);
  for (const auto& demo : ds.demos.demos) {
    d.demo_paths.push_back(demo.x);
    d.demo_times.push_back(demo.t);
    lo = lo.cwiseMin(demo.x.rowwise().minCoeff());
    hi = hi.cwiseMax(demo.x.rowwise().maxCoeff());
  }
  d.extent = (hi - lo).maxCoeff();
  andp::DemoSet set = ds.demos;
  andp::estimate_velocities(set, 3, andp::VelocityConfig{});  // drops the motionless tails (and their images)
  const andp::ImageMatrix im = andp::load_images(set);        // re-read after trimming: columns match stack()
  const andp::TrainingData td = andp::stack(set, 3);
  std::vector<int> keep;
  for (int s = 0; s < td.x.cols(); s += cfg.sample_stride) keep.push_back(s);
  const int n = static_cast<int>(keep.size()), px = cfg.image_size * cfg.image_size;
  andp::validate(cfg.augment);
  const int total = n * (1 + cfg.augment.copies);  // originals first, then copy 1 of every sample, ...
  d.xc.resize(3, total);
  d.xdot.resize(3, total);
  d.pixels.resize(px, total);
  std::mt19937_64 rng(cfg.augment.seed);
  cv::Mat f, small, warped;
  Vec col;
  for (int k = 0; k < n; ++k) {
    const int s = keep[k];
    // Back to 8 bits (the stored values are exactly v / 255) so training and run time share one path.
    cv::Mat grey(im.height, im.width, CV_8UC1);
    for (int r = 0; r < im.height; ++r)
      for (int c = 0; c < im.width; ++c)
        grey.at<unsigned char>(r, c) =
            static_cast<unsigned char>(std::lround(im.pixels(r * im.width + c, s) * 255.0));
    for (int copy = 0; copy <= cfg.augment.copies; ++copy) {
      const int j = copy * n + k;
      d.xc.col(j) = td.x.col(s).head(3);
      d.xdot.col(j) = td.xdot.col(s);
      if (copy == 0 || (cfg.augment.max_shift == 0 && cfg.augment.max_rotation_deg == 0)) {
        andp::network_pixels(grey, cfg.image_size, cfg.image_size, f, small, col);
      } else {
        andp::random_rigid_warp(grey, cfg.augment, rng, warped);
        andp::network_pixels(warped, cfg.image_size, cfg.image_size, f, small, col);
      }
      d.pixels.col(j) = col;
    }
  }
  return d;
}

// ---- models (trained once per seed, cached) --------------------------------------------------------

struct Models {
  andp::ModelFile andp, bc;
  json training;
};

std::string cache_path(const Config& cfg, const std::string& kind, int seed) {
  const std::size_t h = std::hash<std::string>{}(cfg.to_json().dump());
  std::ostringstream os;
  os << ANDP_SOURCE_DIR << "/build/multitask_cache/" << kind << "_seed" << seed << "_" << std::hex << h
     << ".json";
  return os.str();
}

andp::ModelFile train_or_load(const Config& cfg, const Data& data, const std::string& kind, int seed) {
  const std::string path = cache_path(cfg, kind, seed);
  if (std::filesystem::exists(path)) return andp::load_model(path);
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  andp::ImageLearnerConfig lc;
  lc.cnn = cfg.cnn;
  lc.num_systems = cfg.num_systems;
  lc.eps_fraction = cfg.eps_fraction;
  lc.xc_scaling = cfg.xc_scaling;
  lc.network_xc_noise = cfg.network_xc_noise;
  lc.seed = static_cast<uint64_t>(seed);
  andp::TrainerConfig tc = cfg.trainer;
  tc.seed = static_cast<uint64_t>(seed);
  andp::ModelFile file;
  andp::TrainResult result;
  if (kind == "andp") {
    auto learned =
        andp::train_image_andp(data.xc, data.pixels, data.xdot, data.attractor, lc, tc, &std::cerr);
    file.kind = "andp";
    file.andp = learned.model;
    result = learned.result;
  } else {
    lc.cnn.fc_hidden = cfg.bc_fc;
    auto learned = andp::train_image_bc(data.xc, data.pixels, data.xdot, data.attractor, lc, tc, &std::cerr);
    file.kind = "cnn_bc";
    file.cnn_bc = learned.model;
    result = learned.result;
  }
  file.state_names = {"x", "y", "z"};
  const Vec lo = data.xc.rowwise().minCoeff(), hi = data.xc.rowwise().maxCoeff();
  file.training = {{"data",
                    {{"source", cfg.data_dir},
                     {"box_lo", std::vector<double>(lo.data(), lo.data() + lo.size())},
                     {"box_hi", std::vector<double>(hi.data(), hi.data() + hi.size())}}},
                   {"learner", andp::to_json(lc)},
                   {"trainer", andp::to_json(tc)},
                   {"samples", data.xc.cols()},
                   {"result",
                    {{"train_loss", result.train_loss},
                     {"validation_loss", result.validation_loss},
                     {"epochs", result.epochs},
                     {"seconds", result.seconds},
                     {"stop_reason", result.stop_reason}}}};
  andp::save_model(path, file);
  return file;
}

// ---- the simulated world ---------------------------------------------------------------------------

struct World {
  sim::Scene scene;
  sim::PandaSim sim;
  sim::SignBoard board;
  sim::OffscreenRenderer camera;
  int cam;
  std::unique_ptr<sim::OffscreenRenderer> video_cam;
  explicit World(const std::string& xml)
      : scene(xml),
        sim(scene),
        board(scene),
        camera(scene.model(), 64, 64),
        cam(scene.camera_id("hand_cam")) {}
};

// Sign index (sim::Sign) of a task name: the sign shown for a task is the one of the same name.
int sign_index(const std::string& task) {
  for (int k = 0; k < sim::kNumSigns; ++k)
    if (task == sim::sign_name(static_cast<sim::Sign>(k))) return k;
  throw std::runtime_error("multitask: no sign for task '" + task + "'");
}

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
  Mat p;  // 3 x T true TCP positions
  Mat q;  // 7 x T joint positions (diagnosis: --verbose 2 dumps them)
  Vec s_min;  // smallest singular value of the TCP Jacobian per step
  bool finite = true;
};

// Start k > 0 of a seed: the same random direction for any jitter (the stress starts are the protocol's
// scaled up).
sim::JointArray start_pose(int seed, int start, double jitter) {
  sim::JointArray q = sim::kStartPose;
  if (start == 0) return q;
  std::mt19937_64 rng(1000003ULL * seed + start);
  std::normal_distribution<double> n(0.0, 1.0);
  for (double& v : q) v += jitter * n(rng);
  return q;
}

RunResult simulate(World& w, const Config& cfg, andp::ImageVelocityField& policy, const RunSpec& spec,
                   const std::vector<std::string>& tasks, int seed) {
  sim::PerturbationConfig pc;
  pc.pushes = spec.pushes;
  pc.position_noise_std = spec.noise_std;
  pc.seed = 7919ULL * seed + 31ULL * spec.start + spec.sign;
  sim::Perturbation pert(pc);
  w.board.set_sign(sign_index(tasks[spec.sign]));
  // The demos hold the start pose's hand orientation (kPosition mode); a jittered start turns back to it,
  // so that the task (and the camera's view direction) stays the demonstrated one.
  w.sim.reset(sim::kStartPose);
  w.sim.observe();
  const Eigen::Matrix3d demo_orientation = w.sim.tcp_rotation();
  w.sim.reset(start_pose(seed, spec.start, spec.jitter));
  w.sim.set_orientation_reference(demo_orientation);
  w.sim.set_perturbation(&pert);
  const double dt = w.sim.config().control_dt;
  const int steps = static_cast<int>(std::lround(cfg.run_seconds / dt));
  const int camera_every = std::max(1, static_cast<int>(std::lround(1.0 / (cfg.camera_hz * dt))));
  std::unique_ptr<sim::VideoWriter> video;
  cv::Mat frame, hand, hand_big;
  if (!spec.video.empty()) {
    if (!w.video_cam) {
      w.video_cam = std::make_unique<sim::OffscreenRenderer>(w.scene.model(), 320, 240);
      w.video_cam->set_free_camera(sim::FreeCamera{{0.6, 0.2, 0.45}, 1.6, 200.0, -20.0});
    }
    video = std::make_unique<sim::VideoWriter>(spec.video, 320, 240, sim::VideoWriterConfig{25.0, true});
  }
  RunResult r;
  r.t.resize(steps);
  r.p.resize(3, steps);
  r.q.resize(7, steps);
  r.s_min.resize(steps);
  cv::Mat grey, f, small;
  Vec pix, v(3);
  for (int k = 0; k < steps; ++k) {
    w.sim.observe();
    const double t = w.sim.time();
    if (spec.switch_to >= 0 && t >= cfg.switch_time - 1e-9 &&
        w.board.sign() != sign_index(tasks[spec.switch_to]))
      w.board.set_sign(sign_index(tasks[spec.switch_to]));
    if (k % camera_every == 0) {
      w.camera.render_grey(w.sim.data(), w.cam, grey);
      andp::network_pixels(grey, cfg.image_size, cfg.image_size, f, small, pix);
      policy.set_image_pixels(pix);
    }
    const Eigen::Vector3d p = w.sim.tcp_position();
    const Eigen::Vector3d obs = pert.observe_position(p);
    r.t[k] = t;
    r.p.col(k) = p;
    r.q.col(k) = w.sim.joint_positions();
    r.s_min[k] = w.sim.controller().last_min_singular_value();
    policy.evaluate(Vec(obs), v);
    if (!v.allFinite()) {
      r.finite = false;
      v.setZero();
    }
    if (video && k % 4 == 0) {
      w.video_cam->render_rgb(w.sim.data(), -1, frame);
      cv::cvtColor(grey, hand, cv::COLOR_GRAY2BGR);
      cv::resize(hand, hand_big, cv::Size(96, 96), 0, 0, cv::INTER_NEAREST);
      hand_big.copyTo(frame(cv::Rect(frame.cols - 100, 4, 96, 96)));
      cv::putText(
          frame, spec.experiment + "  sign: " + sim::sign_name(static_cast<sim::Sign>(w.board.sign())),
          cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      cv::putText(frame, "t = " + andp::bench::format_number(t, 3) + " s", cv::Point(6, 36),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      video->write(frame);
    }
    w.sim.control_step_linear(v);
  }
  w.sim.set_perturbation(nullptr);
  if (video) video->close();
  return r;
}

// The stability certificate of a trained image ANDP: the matrix part (every A_i + A_i^T positive definite,
// which holds whatever the network outputs) and, for each sign, rollouts of the DS from random starts in
// 3x the training box with the network seeing that sign's picture from the start pose.
json certificate_record(World& w, const Config& cfg, const Data& data, const andp::ModelFile& mf, int seed) {
  auto policy = mf.make_image_policy();
  json per_sign = json::array();
  bool passed = true;
  cv::Mat grey, f, small;
  Vec pix;
  andp::StabilityCheckConfig sc;
  sc.starts = cfg.certificate_starts;
  sc.seed = static_cast<uint64_t>(seed);
  for (size_t k = 0; k < data.tasks.size(); ++k) {
    w.board.set_sign(sign_index(data.tasks[k]));
    w.sim.reset(sim::kStartPose);
    w.sim.observe();
    w.camera.render_grey(w.sim.data(), w.cam, grey);
    andp::network_pixels(grey, cfg.image_size, cfg.image_size, f, small, pix);
    andp::FixedImageField field(*policy, pix);
    const andp::Certificate c = andp::certify(*mf.andp, field, data.xc, sc);
    passed &= c.passed;
    json one = andp::to_json(c);
    one["sign"] = data.tasks[k];
    per_sign.push_back(one);
  }
  return {{"passed", passed}, {"per_sign", per_sign}};
}

// ---- metrics -----------------------------------------------------------------------------------------

Mat every(const Mat& a, int k) {
  Mat out(a.rows(), (a.cols() + k - 1) / k);
  for (int j = 0; j < out.cols(); ++j) out.col(j) = a.col(j * k);
  return out;
}

// Distance of each point of `p` to the polyline vertices of `path` (dense 100 Hz: vertex distance suffices).
Vec distance_to_path(const Mat& p, const Mat& path) {
  Vec d(p.cols());
  for (int k = 0; k < p.cols(); ++k) d[k] = (path.colwise() - p.col(k)).colwise().norm().minCoeff();
  return d;
}

json run_metrics(const Config& cfg, const Data& data, const RunResult& r, int shown) {
  json m;
  const double inf = std::numeric_limits<double>::infinity();
  m["finite"] = r.finite;
  m["final_distance"] = (r.p.col(r.p.cols() - 1) - data.attractor).norm();
  m["time_to_converge"] = andp::metrics::time_to_converge(r.t, r.p, data.attractor, cfg.goal_radius);
  std::vector<double> dtw;
  for (const auto& demo : data.demo_paths)
    dtw.push_back(andp::metrics::dtw_per_point(every(r.p, 2), every(demo, 2)));
  m["dtw_per_point"] = dtw[shown];
  m["dtw_all"] = dtw;
  m["identified"] = std::min_element(dtw.begin(), dtw.end()) - dtw.begin() == shown;
  if (!std::isfinite(m["time_to_converge"].get<double>())) m["time_to_converge"] = inf;
  return m;
}

// The switch: does the motion after the new sign appears follow the new sign's demo? The part of the run
// from switch_time on is matched by open-begin DTW/N against each demo (it may join a demo anywhere, both
// end at the attractor); identified = the new sign's demo is the closest.
void add_after_switch_metrics(const Config& cfg, const Data& data, const RunResult& r, int shown, json& m) {
  int k0 = 0;
  while (k0 < r.t.size() && r.t[k0] < cfg.switch_time - 1e-9) ++k0;
  const Mat after = every(r.p.rightCols(r.p.cols() - k0), 2);
  std::vector<double> dtw;
  for (const auto& demo : data.demo_paths)
    dtw.push_back(andp::metrics::dtw_open_begin_per_point(after, every(demo, 2)));
  m["whole_run_identified"] = m["identified"];
  m["after_switch_dtw_all"] = dtw;
  m["dtw_per_point"] = dtw[shown];
  m["identified"] = std::min_element(dtw.begin(), dtw.end()) - dtw.begin() == shown;
}

json push_metrics(const Config& cfg, const RunResult& pushed, const RunResult& nominal,
                  const std::vector<sim::Push>& pushes) {
  const Vec dev = distance_to_path(pushed.p, nominal.p);
  json out = json::array();
  for (size_t j = 0; j < pushes.size(); ++j) {
    const double t0 = pushes[j].start, t1 = pushes[j].end;
    const double t_next = j + 1 < pushes.size() ? pushes[j + 1].start : 1e9;
    double peak = 0, recovered_at = -1;
    for (int k = 0; k < dev.size(); ++k) {
      const double t = pushed.t[k];
      if (t < t0 || t >= t_next) continue;
      peak = std::max(peak, dev[k]);
      if (t >= t1 && recovered_at < 0 && dev[k] < cfg.recover_radius) recovered_at = t;
      if (recovered_at >= 0 && dev[k] >= cfg.recover_radius) recovered_at = -1;  // must stay recovered
    }
    out.push_back({{"start", t0},
                   {"force", {pushes[j].force.x(), pushes[j].force.y(), pushes[j].force.z()}},
                   {"peak_deviation", peak},
                   {"recovered", recovered_at >= 0},
                   {"recovery_time", recovered_at >= 0 ? std::max(0.0, recovered_at - t1)
                                                       : std::numeric_limits<double>::infinity()}});
  }
  return out;
}

json trajectory_json(const RunResult& r) {
  const Mat p = every(r.p, 5);
  std::vector<double> t, x, y, z;
  for (int k = 0; k < p.cols(); ++k) {
    t.push_back(r.t[k * 5]);
    x.push_back(p(0, k));
    y.push_back(p(1, k));
    z.push_back(p(2, k));
  }
  return {{"t", t}, {"x", x}, {"y", y}, {"z", z}};
}

// --verbose 2: every run's TCP path as CSV (t, x, y, z) for diagnosis; not part of the results.
void dump_trajectory(const std::string& dir, const std::string& name, const RunResult& r) {
  std::filesystem::create_directories(dir);
  std::ostringstream os;
  os << "t,x,y,z,q1,q2,q3,q4,q5,q6,q7,s_min\n";
  for (int k = 0; k < r.t.size(); k += 5) {
    os << r.t[k] << "," << r.p(0, k) << "," << r.p(1, k) << "," << r.p(2, k);
    for (int j = 0; j < 7; ++j) os << "," << r.q(j, k);
    os << "," << r.s_min[k] << "\n";
  }
  std::string file = name;
  std::replace(file.begin(), file.end(), ' ', '_');
  andp::write_file_atomic(dir + "/" + file + ".csv", os.str());
}

// ---- jobs --------------------------------------------------------------------------------------------

struct Job {
  int seed;
  std::string model;       // "andp" or "cnn_bc"
  std::string experiment;  // multitask, switch, push, noise
  int sign = 0, start = 0;
  double noise_percent = 0;
};

// Jobs of the seeds interleaved (seed 1 job 0, seed 2 job 0, seed 1 job 1, ...): every seed has the same
// jobs, so `--shard i/n` with n = seeds gives each shard one seed and it trains only that seed's models
// (scripts/bench.sh runs one shard per core).
std::vector<Job> make_jobs(const Config& cfg, uint64_t base_seed) {
  std::vector<std::vector<Job>> per_seed(cfg.seeds);
  for (int s = 0; s < cfg.seeds; ++s)
    for (const std::string model : {"andp", "cnn_bc"}) {
      if (cfg.paper_cnn && model == "cnn_bc") continue;
      const int seed = static_cast<int>(base_seed) + s;
      auto& jobs = per_seed[s];
      for (int sign = 0; sign < 3; ++sign)
        for (int st = 0; st < cfg.starts; ++st) jobs.push_back({seed, model, "multitask", sign, st});
      for (int sign = 0; sign < 3; ++sign)
        for (int st = 1; st <= cfg.stress_starts; ++st) jobs.push_back({seed, model, "stress", sign, st});
      for (int st = 0; st < cfg.starts; ++st) jobs.push_back({seed, model, "switch", 1, st});
      for (int sign = 0; sign < 3; ++sign) jobs.push_back({seed, model, "push", sign, 0});
      for (double pct : cfg.noise_percent)
        for (int sign = 0; sign < 3; ++sign) jobs.push_back({seed, model, "noise", sign, 0, pct});
      if (model == "andp") jobs.push_back({seed, model, "certificate"});
    }
  std::vector<Job> jobs;
  for (size_t k = 0; cfg.seeds > 0 && k < per_seed[0].size(); ++k)
    for (const auto& seed_jobs : per_seed) jobs.push_back(seed_jobs[k]);
  return jobs;
}

std::string job_name(const Job& j) {
  std::ostringstream os;
  os << j.experiment << " " << j.model << " seed " << j.seed << " sign " << j.sign << " start " << j.start;
  if (j.noise_percent > 0) os << " noise " << j.noise_percent << "%";
  return os.str();
}

// ---- summary -----------------------------------------------------------------------------------------

std::string pct3(const std::vector<double>& v, double scale, int digits = 3) {
  if (v.empty()) return "-";
  const auto p = andp::bench::percentiles_of(v);
  auto f = [&](double x) { return andp::bench::format_number(x * scale, digits); };
  return f(p.p25) + " / " + f(p.median) + " / " + f(p.p75);
}

struct Collected {
  std::vector<double> final_d, ttc, dtw;
  int ident = 0, within = 0, n = 0;
  void add(const json& m, double goal) {
    final_d.push_back(m["final_distance"].get<double>());
    const auto& t = m["time_to_converge"];
    ttc.push_back(t.is_number() ? t.get<double>() : std::numeric_limits<double>::infinity());
    dtw.push_back(m["dtw_per_point"].get<double>());
    ident += m["identified"].get<bool>();
    within += final_d.back() <= goal;
    ++n;
  }
};

andp::plot::Series series_of(const json& tr, const std::string& label, const cv::Scalar& colour,
                             bool dashed) {
  andp::plot::Series s;
  const auto t = tr["t"].get<std::vector<double>>();
  s.t = Eigen::Map<const Vec>(t.data(), t.size());
  s.x.resize(3, t.size());
  const char* names[] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const auto v = tr[names[d]].get<std::vector<double>>();
    s.x.row(d) = Eigen::Map<const Eigen::RowVectorXd>(v.data(), v.size());
  }
  s.label = label;
  s.colour = colour;
  s.dashed = dashed;
  return s;
}

// Every closed-loop run, one row each (the percentile tables above are computed from these).
andp::bench::Table per_run_table(const std::vector<json>& records) {
  andp::bench::Table t("Every run",
                       {"experiment", "model", "seed", "sign", "start", "noise [%]", "pushes",
                        "final distance [mm]", "time to converge [s]", "DTW/N [mm]", "identified"});
  auto row = [&](const json& r, const json& m, const std::string& pushes) {
    const auto& ttc = m["time_to_converge"];
    t.add_row({r["experiment"].get<std::string>(), r["model"].get<std::string>(),
               static_cast<long long>(r["seed"].get<int>()), r["sign"].get<std::string>(),
               static_cast<long long>(r["start"].get<int>()), r.value("noise_percent", 0.0), pushes,
               1000 * m["final_distance"].get<double>(),
               ttc.is_number() ? ttc.get<double>() : std::numeric_limits<double>::infinity(),
               1000 * m["dtw_per_point"].get<double>(), m["identified"].get<bool>() ? "yes" : "no"});
  };
  for (const auto& r : records) {
    if (!r.contains("metrics")) continue;  // the certificate records
    row(r, r["metrics"], "none");
    if (r.contains("pushed_runs"))
      for (const auto& run : r["pushed_runs"]) row(r, run["metrics"], run["kind"].get<std::string>());
  }
  return t;
}

void summarize_multitask(const Config& cfg, const std::vector<json>& records, andp::bench::Report& report) {
  using andp::bench::Table;
  const double goal = cfg.goal_radius;
  // Demos for the figures (positions only: cheap).
  const andp::DemoSet demos = andp::load_demo_csv(cfg.data_dir + "/demos.csv");
  const andp::MultitaskDataset info_only{};  // (tasks come from the records)
  (void)info_only;
  std::map<std::string, Mat> demo_of;
  std::map<std::string, Vec> demo_t;
  const std::vector<std::string> order = {"sine", "line", "curve"};
  for (size_t i = 0; i < demos.demos.size() && i < order.size(); ++i) {
    demo_of[order[i]] = demos.demos[i].x;
    demo_t[order[i]] = demos.demos[i].t;
  }

  Table main("Closed-loop runs: percentiles (25th / median / 75th) over seeds, starts and signs",
             {"experiment", "model", "runs", "final distance [mm]", "within 5 mm", "time to converge [s]",
              "DTW/N to shown sign's demo [mm]", "task identified"});
  Table push("Pushes: deviation from the unpushed run's path, recovery = back within 1 cm of it and staying",
             {"push", "model", "pushes", "peak deviation [mm]", "recovery time [s]", "recovered",
              "final within 5 mm"});
  std::map<std::string, std::map<std::string, Collected>> by;  // experiment -> model -> runs
  struct PushStats {
    std::vector<double> peak, rec;
    int recovered = 0, n = 0, within = 0, runs = 0;
  };
  std::map<std::string, std::map<std::string, PushStats>> pushes;
  // ANDP goal counters (numerator, denominator): the CI regression reads their fractions.
  struct Count {
    int hit = 0, n = 0;
    void add(bool ok) { hit += ok, ++n; }
    bool all() const { return hit == n; }
    double fraction() const { return n ? static_cast<double>(hit) / n : 0.0; }
  };
  Count within, ident, recovered, follows, stress_within, stress_ident, mt_within, mt_ident;
  andp::bench::Table cert("Stability certificate of each trained ANDP: lambda_min(A_i + A_i^T) > 0 for every "
                          "i, and DS rollouts from random starts (3x the data box) with the network seeing "
                          "each sign from the start pose",
                          {"seed", "sign", "min lambda_min(A+A^T) [1/s]", "Euler bound [s]", "converged",
                           "V monotone", "worst final distance [mm]", "passed"});
  Count cert_passed;
  for (const auto& r : records) {
    if (r["experiment"] != "certificate") continue;
    for (const auto& c : r["certificate"]["per_sign"]) {
      const auto lam = c["matrices"]["lambda_min_sym"].get<std::vector<double>>();
      const auto& e = c["empirical"];
      cert.add_row({static_cast<long long>(r["seed"].get<int>()), c["sign"].get<std::string>(),
                    *std::min_element(lam.begin(), lam.end()), c["matrices"]["euler_step_bound"].get<double>(),
                    std::to_string(e["converged"].get<int>()) + "/" + std::to_string(e["starts"].get<int>()),
                    std::to_string(e["monotone"].get<int>()) + "/" + std::to_string(e["starts"].get<int>()),
                    1000 * e["worst_final_distance"].get<double>(), c["passed"].get<bool>() ? "yes" : "NO"});
      cert_passed.add(c["passed"].get<bool>());
    }
  }
  for (const auto& r : records) {
    if (!r.contains("metrics")) continue;
    const std::string model = r["model"], exp = r["experiment"];
    std::string key = exp;
    if (exp == "noise")
      key = "noise " + andp::bench::format_number(r["noise_percent"].get<double>(), 2) + " %";
    if (exp == "push") key = "push: unpushed reference";
    by[key][model].add(r["metrics"], goal);
    if (model == "andp" && exp == "stress") {
      stress_within.add(r["metrics"]["final_distance"].get<double>() <= goal);
      stress_ident.add(r["metrics"]["identified"].get<bool>());
    } else if (model == "andp") {
      within.add(r["metrics"]["final_distance"].get<double>() <= goal);
      ident.add(r["metrics"]["identified"].get<bool>());
      if (exp == "switch") follows.add(r["metrics"]["identified"].get<bool>());
      if (exp == "multitask") {  // every sign from every start: what the CI regression holds to
        mt_within.add(r["metrics"]["final_distance"].get<double>() <= goal);
        mt_ident.add(r["metrics"]["identified"].get<bool>());
      }
    }
    if (exp == "push")
      for (const auto& run : r["pushed_runs"]) {
        const std::string kind = run["kind"];
        auto& m = run["metrics"];
        if (model == "andp") {
          within.add(m["final_distance"].get<double>() <= goal);
          ident.add(m["identified"].get<bool>());
        }
        int idx = 0;
        for (const auto& p : run["pushes"]) {
          const std::string name =
              kind == "paper" ? (idx == 0 ? "paper t = 0 s" : "paper t = 5 s") : "random";
          auto& st = pushes[name][model];
          st.peak.push_back(p["peak_deviation"].get<double>());
          const auto& rt = p["recovery_time"];
          st.rec.push_back(rt.is_number() ? rt.get<double>() : std::numeric_limits<double>::infinity());
          st.recovered += p["recovered"].get<bool>();
          ++st.n;
          ++st.runs;  // the run this push belongs to
          st.within += m["final_distance"].get<double>() <= goal;
          if (model == "andp") recovered.add(p["recovered"].get<bool>());
          ++idx;
        }
        by["push: pushed runs"][model].add(m, goal);
      }
  }
  for (const auto& [exp, models] : by)
    for (const auto& [model, c] : models)
      main.add_row({exp, model, static_cast<long long>(c.n), pct3(c.final_d, 1000),
                    std::to_string(c.within) + "/" + std::to_string(c.n), pct3(c.ttc, 1), pct3(c.dtw, 1000),
                    andp::bench::format_number(100.0 * c.ident / std::max(1, c.n), 3) + " %"});
  for (const auto& [name, models] : pushes)
    for (const auto& [model, st] : models)
      push.add_row({name, model, static_cast<long long>(st.n), pct3(st.peak, 1000), pct3(st.rec, 1),
                    std::to_string(st.recovered) + "/" + std::to_string(st.n),
                    std::to_string(st.within) + "/" + std::to_string(st.runs)});
  report.add_table(main);
  report.add_table(push);
  report.add_table(cert);
  report.add_table(per_run_table(records));
  report.add_metric("andp.certificate_passed_fraction", cert_passed.fraction());
  report.add_metric("andp.within_goal_fraction", within.fraction());
  report.add_metric("andp.task_identified_fraction", ident.fraction());
  report.add_metric("andp.switch_follows_fraction", follows.fraction());
  report.add_metric("andp.pushes_recovered_fraction", recovered.fraction());
  report.add_metric("andp.multitask_within_goal_fraction", mt_within.fraction());
  report.add_metric("andp.multitask_identified_fraction", mt_ident.fraction());

  auto verdict = [](const Count& c) {
    return std::string(c.all() ? "met" : "NOT met") + " (" + std::to_string(c.hit) + "/" + std::to_string(c.n) +
           ")";
  };
  std::ostringstream goals;
  goals << "**Goals (ANDP)**: stability certificate for every model and sign: " << verdict(cert_passed)
        << "; every run ends within 5 mm of the attractor: " << verdict(within)
        << "; task identification 100 %: " << verdict(ident)
        << "; after the switch the motion follows the sine (closest demo by open-begin DTW/N is the sine's): "
        << verdict(follows) << "; every push recovered: " << verdict(recovered)
        << ". The baseline's numbers are in the same tables (model `cnn_bc`).";
  if (stress_within.n > 0)
    goals << " Outside the goals, the stress starts (" << andp::bench::format_number(cfg.stress_jitter, 2)
          << " rad per joint, 6-9 cm off): within 5 mm " << stress_within.hit << "/" << stress_within.n
          << ", task identified " << stress_ident.hit << "/" << stress_ident.n << ".";
  report.add_note(goals.str());
  report.add_note(
      "Definitions: final distance = |p(15 s) - x*| (true TCP position, x* = mean of the demos' recorded end "
      "points); "
      "time to converge = first time after which the TCP stays within 5 mm of x* (inf: never); DTW/N = "
      "dynamic time "
      "warping distance / warping-path length between the run and the shown sign's recorded demo (both at 50 "
      "Hz); "
      "task identified = the run is closer by DTW/N to the shown sign's demo than to the other two; switch: "
      "the part of the run from t = " + andp::bench::format_number(cfg.switch_time, 3) +
      " s on is closer to the sine's demo by open-begin DTW/N (it may join each demo anywhere; the DTW/N "
      "column is this distance). "
      "Starts: 0 = the paper's pose, others add N(0, " +
      andp::bench::format_number(cfg.start_jitter, 2) + " rad) to each joint (stress: the same directions at " +
      andp::bench::format_number(cfg.stress_jitter, 2) +
      " rad); the hand turns back to the demos' orientation. Noise: N(0, s^2) per axis on the observed position, s = percent x " +
      "the largest side of the demos' bounding box. Pushes act on the hand body (world frame). Camera " +
      andp::bench::format_number(cfg.camera_hz, 3) + " Hz, control 100 Hz.");

  // Figures: first seed, start 0, ANDP vs CNN vs the demo.
  const int first_seed = records.empty() ? 0 : records.front()["seed"].get<int>();
  auto figure = [&](const std::string& exp, const std::string& sign, const std::string& demo_sign,
                    const std::string& file, const std::string& caption, double noise = -1) {
    std::vector<andp::plot::Series> ss;
    if (demo_of.count(demo_sign)) {
      andp::plot::Series s;
      s.t = demo_t[demo_sign];
      s.x = demo_of[demo_sign];
      s.label = "demo (" + demo_sign + ")";
      s.colour = andp::plot::kDemoColour;
      s.dashed = true;
      ss.push_back(s);
    }
    for (const auto& r : records) {
      if (r["seed"].get<int>() != first_seed || r["experiment"] != exp || r["start"].get<int>() != 0 ||
          r["sign"] != sign)
        continue;
      if (noise >= 0 && r.value("noise_percent", 0.0) != noise) continue;
      const json* tr = exp == "push" ? &r["pushed_runs"][0]["trajectory"] : &r["trajectory"];
      if (tr->is_null()) continue;
      const bool is_andp = r["model"] == "andp";
      ss.push_back(series_of(*tr, is_andp ? "ANDP" : "plain CNN",
                             is_andp ? andp::plot::kRolloutColour : cv::Scalar(44, 160, 44), false));
    }
    if (ss.size() < 2) return;
    andp::plot::TimeSeriesPlotConfig pc;
    pc.width = 900;
    pc.height = 600;
    pc.dim_names = {"x [m]", "y [m]", "z [m]"};
    pc.title = caption;
    andp::plot::save_png(report.path(file), andp::plot::plot_time_series(ss, pc));
    report.add_figure(file, caption);
  };
  for (const std::string s : {"sine", "line", "curve"})
    figure("multitask", s, s, "multitask_" + s + ".png", "Multi-task: " + s + " sign shown");
  figure("switch", "line->sine", "sine", "switch.png", "Image switch: line sign, sine sign from t = 1 s");
  figure("push", "curve", "curve", "push.png", "Pushes at t = 0 and 5 s (curve sign)");
  figure("noise", "curve", "curve", "noise.png",
         "Position noise " + andp::bench::format_number(cfg.noise_percent.back(), 2) + " % (curve sign)",
         cfg.noise_percent.back());
  for (const auto& r : records)
    if (r.contains("video"))
      report.add_note("Video (" + r["experiment"].get<std::string>() + ", ANDP): [" +
                      r["video"].get<std::string>() + "](" + r["video"].get<std::string>() + ")");
  // Training summary of the cached models.
  Table train("Training (cached per seed in build/multitask_cache)",
              {"model", "seed", "samples", "epochs", "seconds", "train loss", "validation loss"});
  std::set<std::string> seen;
  for (const auto& r : records) {
    const std::string key = r["model"].get<std::string>() + std::to_string(r["seed"].get<int>());
    if (seen.count(key) || !r.contains("training")) continue;
    seen.insert(key);
    const auto& t = r["training"];
    train.add_row({r["model"].get<std::string>(), static_cast<long long>(r["seed"].get<int>()),
                   static_cast<long long>(t["samples"].get<int>()),
                   static_cast<long long>(t["result"]["epochs"].get<int>()),
                   t["result"]["seconds"].get<double>(), t["result"]["train_loss"].get<double>(),
                   t["result"]["validation_loss"].get<double>()});
  }
  report.add_table(train);
}

}  // namespace

int main(int argc, char** argv) {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);
  CLI::App app{
      "Image-conditioned ANDP vs plain CNN on the simulated Panda: multi-task, switch, pushes, noise"};
  andp::bench::DriverOptions options;
  std::string data_dir = std::string(ANDP_SOURCE_DIR) + "/data/multitask";
  app.add_option("--data", data_dir, "Multi-task data set folder (recorded there when missing)");
  std::string xc_scaling;
  double eps_fraction = -1;
  app.add_option("--xc-scaling", xc_scaling, "Ablation: isotropic | per_dimension (default: isotropic)");
  app.add_option("--eps-fraction", eps_fraction, "Ablation: ANDP eps floor fraction (default: 0.1)");
  bool paper_cnn = false;
  app.add_flag("--paper-cnn", paper_cnn,
               "The paper's network on the full 64x64 picture (conv 1-5-10 k5, fc 512-256-128-64) instead of "
               "the 16x16 one; ANDP only");
  std::vector<std::string> only_experiments, only_models;
  int num_systems = -1, epochs = -1;
  app.add_option("--experiments", only_experiments, "Run only these experiments (multitask, stress, switch, "
                 "push, noise, certificate)")->delimiter(',');
  app.add_option("--models", only_models, "Run only these models (andp, cnn_bc)")->delimiter(',');
  app.add_option("--num-systems", num_systems, "Ablation: N of the ANDP");
  app.add_option("--epochs", epochs, "Ablation: training epochs");
  double learning_rate = -1;
  app.add_option("--learning-rate", learning_rate, "Ablation: Adam learning rate of both models");
  double xc_noise = -1, aug_shift = -1;
  int aug_copies = -1;
  app.add_option("--network-xc-noise", xc_noise, "Ablation: std [m] of the noise on the network's x_c copy");
  app.add_option("--augment-copies", aug_copies, "Ablation: augmented picture copies per sample");
  app.add_option("--augment-shift", aug_shift, "Ablation: max picture shift [px] (rotation scales with it)");
  // State shared by the jobs of one process: data, models per seed, the simulated world.
  auto cfg = std::make_shared<Config>();
  auto data = std::make_shared<std::unique_ptr<Data>>();
  auto models = std::make_shared<std::map<std::string, andp::ModelFile>>();
  auto world = std::make_shared<std::unique_ptr<World>>();
  auto jobs = std::make_shared<std::vector<Job>>();
  return andp::bench::run_driver(argc, argv, app, options, [&](const andp::bench::DriverOptions& o) {
    *cfg = make_config(o.quick);
    if (!xc_scaling.empty()) cfg->xc_scaling = xc_scaling;
    if (eps_fraction > 0) cfg->eps_fraction = eps_fraction;
    if (paper_cnn) {
      cfg->image_size = 64;
      cfg->cnn = andp::CnnConfig{};  // the paper's sizes are the defaults
      cfg->paper_cnn = true;
      // 2 x 968 samples (one extra x_c-noise copy), a fixed 150 epochs (~1 s each on one core: inside the
      // issue's 3 minutes) so that the result does not depend on the machine's speed; max_seconds is only a
      // guard. Learning rate: at 1e-3 the deep ReLU head stalled at the best constant mixture (loss 2.2 after
      // 50 epochs, as at 3e-3 before); at 2e-4 it learns (0.39 after 120 epochs, still falling).
      cfg->augment.copies = 1;
      cfg->trainer.learning_rate = 2e-4;
      cfg->trainer.epochs = 150;
      cfg->trainer.max_seconds = 400;
    }
    if (learning_rate > 0) cfg->trainer.learning_rate = learning_rate;
    if (num_systems > 0) cfg->num_systems = num_systems;
    if (epochs > 0) cfg->trainer.epochs = epochs;
    if (xc_noise >= 0) cfg->network_xc_noise = xc_noise;
    if (aug_copies >= 0) cfg->augment.copies = aug_copies;
    if (aug_shift >= 0) {
      cfg->augment.max_rotation_deg *= cfg->augment.max_shift > 0 ? aug_shift / cfg->augment.max_shift : 0.0;
      cfg->augment.max_shift = aug_shift;
    }
    cfg->data_dir = data_dir;
    *jobs = make_jobs(*cfg, o.seed);
    auto listed = [](const std::vector<std::string>& list, const std::string& x) {
      return list.empty() || std::find(list.begin(), list.end(), x) != list.end();
    };
    jobs->erase(std::remove_if(jobs->begin(), jobs->end(),
                               [&](const Job& j) {
                                 return !listed(only_experiments, j.experiment) || !listed(only_models, j.model);
                               }),
                jobs->end());
    andp::bench::DriverSpec spec;
    spec.name = "multitask";
    spec.title = "Image-conditioned multi-task ANDP vs plain CNN (simulated Panda)";
    spec.config = cfg->to_json();
    spec.num_jobs = static_cast<int>(jobs->size());
    spec.run_job = [=, &options](int k) -> json {
      const Job job = jobs->at(k);
      if (!*data) *data = std::make_unique<Data>(load_data(*cfg));
      const Data& d = **data;
      const std::string key = job.model + std::to_string(job.seed);
      if (!models->count(key)) models->emplace(key, train_or_load(*cfg, d, job.model, job.seed));
      const andp::ModelFile& mf = models->at(key);
      if (!*world)
        *world = std::make_unique<World>(std::string(ANDP_SOURCE_DIR) + "/models/multitask_scene.xml");
      World& w = **world;
      auto policy = mf.make_image_policy();
      const bool video = !cfg->quick && job.model == "andp" && job.seed == static_cast<int>(options.seed) &&
                         job.start == 0 && job.sign == (job.experiment == "switch" ? 1 : 2) &&
                         (job.experiment != "noise" || job.noise_percent == cfg->noise_percent.back());
      RunSpec spec_run;
      spec_run.experiment = job.experiment;
      spec_run.sign = job.sign;
      spec_run.start = job.start;
      spec_run.jitter = job.experiment == "stress" ? cfg->stress_jitter : cfg->start_jitter;
      if (video) spec_run.video = options.out_dir + "/" + job.experiment + ".mp4";
      json rec = {{"seed", job.seed},
                  {"model", job.model},
                  {"experiment", job.experiment},
                  {"sign", d.tasks[job.sign]},
                  {"start", job.start}};
      if (job.experiment == "certificate") {
        rec["sign"] = "all";
        rec["certificate"] = certificate_record(w, *cfg, d, mf, job.seed);
        rec["training"] = mf.training;
        if (options.verbose)
          std::cerr << "[multitask] certificate seed " << job.seed << ": "
                    << (rec["certificate"]["passed"].get<bool>() ? "passed" : "FAILED") << "\n";
        return rec;
      }
      if (job.experiment == "multitask" || job.experiment == "noise" || job.experiment == "stress") {
        if (job.experiment == "noise") {
          spec_run.noise_std = job.noise_percent / 100.0 * d.extent;
          rec["noise_percent"] = job.noise_percent;
          rec["noise_std"] = spec_run.noise_std;
        }
        const RunResult r = simulate(w, *cfg, *policy, spec_run, d.tasks, job.seed);
        if (options.verbose >= 2) dump_trajectory(options.out_dir + "/trajectories", job_name(job), r);
        rec["metrics"] = run_metrics(*cfg, d, r, job.sign);
        if (job.start == 0) rec["trajectory"] = trajectory_json(r);
      } else if (job.experiment == "switch") {
        const int sine =
            static_cast<int>(std::find(d.tasks.begin(), d.tasks.end(), "sine") - d.tasks.begin());
        const int line =
            static_cast<int>(std::find(d.tasks.begin(), d.tasks.end(), "line") - d.tasks.begin());
        spec_run.sign = line;
        spec_run.switch_to = sine;
        const RunResult r = simulate(w, *cfg, *policy, spec_run, d.tasks, job.seed);
        if (options.verbose >= 2) dump_trajectory(options.out_dir + "/trajectories", job_name(job), r);
        rec["sign"] = "line->sine";
        rec["metrics"] = run_metrics(*cfg, d, r, sine);
        add_after_switch_metrics(*cfg, d, r, sine, rec["metrics"]);
        if (job.start == 0) rec["trajectory"] = trajectory_json(r);
      } else {  // push: the unpushed run is the reference path
        RunSpec nominal = spec_run;
        nominal.video.clear();
        const RunResult r0 = simulate(w, *cfg, *policy, nominal, d.tasks, job.seed);
        std::vector<std::vector<sim::Push>> sets;
        sets.push_back({sim::Push{0.0, 0.2, Eigen::Vector3d(-50, -100, -80)},
                        sim::Push{5.0, 5.3, Eigen::Vector3d(0, 100, 100)}});
        std::mt19937_64 rng(99991ULL * job.seed + job.sign);
        std::normal_distribution<double> nd(0.0, 1.0);
        std::uniform_real_distribution<double> mag(cfg->push_min, cfg->push_max), when(0.5, 6.0);
        for (int q = 0; q < cfg->random_pushes; ++q) {
          Eigen::Vector3d dir(nd(rng), nd(rng), nd(rng));
          dir.normalize();
          const double t0 = when(rng);
          sets.push_back({sim::Push{t0, t0 + cfg->push_duration, mag(rng) * dir}});
        }
        json runs = json::array();
        for (size_t q = 0; q < sets.size(); ++q) {
          RunSpec ps = spec_run;
          ps.pushes = sets[q];
          if (q > 0) ps.video.clear();
          const RunResult r = simulate(w, *cfg, *policy, ps, d.tasks, job.seed);
          json one = {{"kind", q == 0 ? "paper" : "random"},
                      {"metrics", run_metrics(*cfg, d, r, job.sign)},
                      {"pushes", push_metrics(*cfg, r, r0, ps.pushes)}};
          if (q == 0) one["trajectory"] = trajectory_json(r);
          runs.push_back(one);
        }
        rec["metrics"] = run_metrics(*cfg, d, r0, job.sign);
        rec["pushed_runs"] = runs;
      }
      rec["training"] = mf.training;
      if (video) rec["video"] = std::filesystem::path(spec_run.video).filename().string();
      if (options.verbose)
        std::cerr << "[multitask] " << job_name(job) << ": final " << rec["metrics"]["final_distance"]
                  << " m, identified " << rec["metrics"]["identified"] << "\n";
      return rec;
    };
    spec.summarize = [=](const std::vector<json>& records, andp::bench::Report& report) {
      summarize_multitask(*cfg, records, report);
    };
    return spec;
  });
}
