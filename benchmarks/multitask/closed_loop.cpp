#include "multitask/multitask.hpp"

#include <random>

#include <opencv2/imgproc.hpp>

#include "andp/eval/certificate.hpp"
#include "sim/video_writer.hpp"
#include "support/driver.hpp"

namespace andp::bench::multitask {
namespace {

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

}  // namespace

DmpLoop::DmpLoop(const std::shared_ptr<const andp::DmpModel>& dmp)
    : system_(dmp), state_(system_.state_dim()), rate_(system_.controlled_dim()) {}

void DmpLoop::command(const Vec& x, double dt, Vec& v) {
  const int d = system_.demo_dim();
  if (!started_) system_.lift(x, state_);
  started_ = true;
  state_.head(d) = x;
  system_.evaluate(state_, rate_);
  v = rate_.head(d);
  state_.head(rate_.size()) += dt * rate_;
}

// Sign index (sim::Sign) of a task name: the sign shown for a task is the one of the same name.
int sign_index(const std::string& task) {
  for (int k = 0; k < sim::kNumSigns; ++k)
    if (task == sim::sign_name(static_cast<sim::Sign>(k))) return k;
  throw std::runtime_error("multitask: no sign for task '" + task + "'");
}

RunResult simulate(World& w, const Config& cfg, ClosedLoopPolicy& policy, const RunSpec& spec,
                   const std::vector<std::string>& tasks, int seed) {
  sim::PerturbationConfig pc;
  pc.pushes = spec.pushes;
  pc.position_noise_std = spec.noise_std;
  pc.seed = 7919ULL * seed + 31ULL * spec.start + spec.sign;
  sim::Perturbation pert(pc);
  policy.reset();
  w.board.set_sign(sign_index(tasks[spec.sign]));
  // The demos hold the start pose's hand orientation (kPosition mode); a jittered start turns back to it,
  // so that the task (and the camera's view direction) stays the demonstrated one.
  w.sim.reset(start_pose(seed + cfg.start_seed_offset, spec.start, spec.jitter));
  w.sim.set_orientation_reference(w.demo_orientation);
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
  cv::Mat grey;
  Vec x(3), v(3);  // allocated here, not per step
  for (int k = 0; k < steps; ++k) {
    w.sim.observe();
    const double t = w.sim.time();
    if (spec.switch_to >= 0 && t >= cfg.switch_time - 1e-9 &&
        w.board.sign() != sign_index(tasks[spec.switch_to]))
      w.board.set_sign(sign_index(tasks[spec.switch_to]));
    if (k % camera_every == 0) {
      w.camera.render_grey(w.sim.data(), w.cam, grey);
      policy.see(grey);
    }
    const Eigen::Vector3d p = w.sim.tcp_position();
    const Eigen::Vector3d obs = pert.observe_position(p);
    r.t[k] = t;
    r.p.col(k) = p;
    r.q.col(k) = w.sim.joint_positions();
    r.s_min[k] = w.sim.controller().last_min_singular_value();
    x = obs;
    policy.command(x, dt, v);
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
  cv::Mat grey;
  andp::StabilityCheckConfig sc;
  sc.starts = cfg.certificate_starts;
  sc.seed = static_cast<uint64_t>(seed);
  for (size_t k = 0; k < data.tasks.size(); ++k) {
    w.board.set_sign(sign_index(data.tasks[k]));
    w.sim.reset(sim::kStartPose);
    w.sim.observe();
    w.camera.render_grey(w.sim.data(), w.cam, grey);
    andp::FixedImageField field(
        *policy, andp::network_pixels(grey_view(grey), policy->image_height(), policy->image_width()));
    const andp::Certificate c = andp::certify(*mf.andp(), field, data.xc, sc);
    passed &= c.passed;
    json one = andp::to_json(c);
    one["sign"] = data.tasks[k];
    per_sign.push_back(one);
  }
  return {{"passed", passed}, {"per_sign", per_sign}};
}

}  // namespace andp::bench::multitask
