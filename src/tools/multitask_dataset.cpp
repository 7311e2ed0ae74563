#include "tools/multitask_dataset.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/image_dataset.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"
#include "sim/demonstrators.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/panda_sim.hpp"
#include "sim/scene.hpp"
#include "sim/sign_board.hpp"
#include "sim/video_writer.hpp"

namespace andp::tools {
namespace fs = std::filesystem;

namespace {

int sign_index(const std::string& task) {
  for (int i = 0; i < sim::kNumSigns; ++i)
    if (task == sim::sign_name(static_cast<sim::Sign>(i))) return i;
  throw std::invalid_argument("MultitaskRecorderConfig.tasks: unknown task '" + task +
                              "' (expected sine, line or curve)");
}

void validate(const MultitaskRecorderConfig& c) {
  const std::string where = "MultitaskRecorderConfig: ";
  if (c.image_size <= 0) throw std::invalid_argument(where + "image_size must be > 0");
  if (c.steps < 2) throw std::invalid_argument(where + "steps must be >= 2 (a demo needs 2 samples)");
  if (!(c.start_jitter >= 0) || !std::isfinite(c.start_jitter))
    throw std::invalid_argument(where + "start_jitter must be finite and >= 0");
  if (c.offsamples < -1 || c.offsamples > 16)
    throw std::invalid_argument(where + "offsamples must be -1 .. 16");
  if (c.tasks.empty()) throw std::invalid_argument(where + "tasks is empty");
  for (const auto& t : c.tasks) sign_index(t);
  if (!c.video_path.empty() && (c.video_width <= 0 || c.video_height <= 0 || c.video_stride <= 0))
    throw std::invalid_argument(where + "video size and stride must be > 0");
}

std::uintmax_t folder_bytes(const fs::path& dir) {
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) bytes += e.file_size();
  return bytes;
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::mean(diff)[0];
}

// The data set folder of `out_dir`: "dir/" is "dir", so that "dir.tmp" and "dir.lock" are its siblings.
fs::path dataset_folder(const std::string& out_dir) {
  fs::path out(out_dir);
  return out.has_filename() ? out : out.parent_path();
}

// Moves the finished folder onto `out`, keeping the old data set until the new one is in place.
void replace_folder(const fs::path& tmp, const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out)) {
    fs::rename(tmp, out, ec);
    if (ec)
      throw std::runtime_error(out.string() + ": cannot rename " + tmp.string() +
                               " onto it: " + ec.message());
    return;
  }
  const fs::path old = out.string() + ".old";
  fs::remove_all(old);
  fs::rename(out, old, ec);
  if (ec)
    throw std::runtime_error(out.string() + ": cannot move the previous data set aside: " + ec.message());
  fs::rename(tmp, out, ec);
  if (ec) {
    std::error_code ec2;
    fs::rename(old, out, ec2);  // put the good one back
    throw std::runtime_error(out.string() + ": cannot rename " + tmp.string() + " onto it: " + ec.message());
  }
  fs::remove_all(old, ec);
}

}  // namespace

std::string image_relative_path(int demo_id, int step) {
  char name[32];
  std::snprintf(name, sizeof(name), "%04d.png", step);
  return "images/" + std::to_string(demo_id) + "/" + name;
}

namespace {

// A data set in `out` that this code (git `revision`) would record with `config`: the same recorder settings
// and the same revision (a data set recorded by older code must never stand in for the current one's;
// recording takes seconds). Without a revision (no git) none is current.
bool dataset_is_current(const fs::path& out, const MultitaskRecorderConfig& config,
                        const std::string& revision) {
  if (revision == "unknown" || !fs::exists(out / "dataset.json")) return false;
  nlohmann::json info;
  try {
    info = read_json_file((out / "dataset.json").string());
  } catch (const std::exception&) {
    return false;  // unreadable: recorded anew (record_multitask_dataset replaces it)
  }
  return info.contains("config") && info["config"].is_object() &&
         info["config"].value("recorder", nlohmann::json()) == nlohmann::json(config) &&
         info.contains("run_info") && info["run_info"].is_object() &&
         info["run_info"].value("git_revision", std::string()) == revision;
}

}  // namespace

bool record_multitask_dataset_once(const std::string& out_dir, const MultitaskRecorderConfig& config) {
  const fs::path out = dataset_folder(out_dir);
  const std::string revision = collect_run_info().git_revision;
  if (dataset_is_current(out, config, revision)) return false;
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  const std::string lock_path = out.string() + ".lock";
  const int fd = ::open(lock_path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(lock_path + ": cannot open the lock file: " + std::strerror(errno));
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }  // closing releases the lock
  } unlock{fd};
  if (::flock(fd, LOCK_EX) != 0)
    throw std::runtime_error(lock_path + ": cannot lock: " + std::string(std::strerror(errno)));
  if (dataset_is_current(out, config, revision)) return false;  // recorded while this one waited
  record_multitask_dataset(out.string(), config);
  return true;
}

namespace {

MultitaskRecordSummary record_into(const fs::path& tmp, const fs::path& out,
                                   const MultitaskRecorderConfig& config);

}  // namespace

MultitaskRecordSummary record_multitask_dataset(const std::string& out_dir,
                                                const MultitaskRecorderConfig& config) {
  validate(config);
  if (out_dir.empty()) throw std::invalid_argument("record_multitask_dataset: empty output folder");
  const fs::path out = dataset_folder(out_dir);
  if (fs::exists(out) && !(fs::is_directory(out) && fs::exists(out / "dataset.json")))
    throw std::runtime_error(out.string() +
                             ": exists and is not a multi-task data set (no dataset.json); "
                             "refusing to replace it");
  const fs::path tmp = out.string() + ".tmp";
  fs::remove_all(tmp);  // left over from an interrupted run
  fs::create_directories(tmp / "images");
  try {
    return record_into(tmp, out, config);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);  // the previous data set (if any) is untouched
    throw;
  }
}

namespace {

// The image size must fit the scene's offscreen buffer, which the hand camera renders into.
void check_image_size(const MultitaskRecorderConfig& config, const mjModel* m) {
  const int S = config.image_size;
  if (S > m->vis.global.offwidth || S > m->vis.global.offheight)
    throw std::invalid_argument("MultitaskRecorderConfig.image_size " + std::to_string(S) +
                                " exceeds the offscreen buffer of " + config.scene + " (" +
                                std::to_string(m->vis.global.offwidth) + "x" +
                                std::to_string(m->vis.global.offheight) + ")");
}

// The third-person video of all demos (nothing without config.video_path).
struct DemoVideo {
  std::unique_ptr<sim::OffscreenRenderer> cam;
  std::unique_ptr<sim::VideoWriter> writer;
  cv::Mat frame;
};

DemoVideo open_video(const MultitaskRecorderConfig& config, const mjModel* m, double control_dt) {
  DemoVideo video;
  if (config.video_path.empty()) return video;
  video.cam = std::make_unique<sim::OffscreenRenderer>(m, config.video_width, config.video_height);
  sim::FreeCamera fc;  // behind and to the right of the robot, looking at it and the sign
  fc.lookat[0] = 1.5;
  fc.lookat[1] = 0.3;
  fc.lookat[2] = 0.6;
  fc.distance = 4.3;
  fc.azimuth = 30;
  fc.elevation = -20;
  video.cam->set_free_camera(fc);
  sim::VideoWriterConfig vc;
  vc.fps = 1.0 / (control_dt * config.video_stride);
  video.writer =
      std::make_unique<sim::VideoWriter>(config.video_path, config.video_width, config.video_height, vc);
  return video;
}

// Runs the demos one after the other in the scene's world and keeps what the data set holds of them: the
// states (demos.csv), the joint states (joint_states.csv), the images (written into tmp as they are done)
// and the demos' entries of dataset.json.
class DemoRecorder {
 public:
  DemoRecorder(const MultitaskRecorderConfig& config, const fs::path& tmp, sim::PandaSim& sim,
               sim::SignBoard& board, sim::OffscreenRenderer& camera, int cam, DemoVideo& video, int nq)
      : config_(config),
        tmp_(tmp),
        sim_(sim),
        board_(board),
        camera_(camera),
        cam_(cam),
        video_(video),
        nq_(nq) {
    // Per-demo buffers, allocated once: the callback only renders into them.
    const int S = config.image_size, T = config.steps;
    frames_.create(T * S, S, CV_8UC1);
    frame_.resize(static_cast<size_t>(T));
    for (int k = 0; k < T; ++k) frame_[static_cast<size_t>(k)] = frames_.rowRange(k * S, (k + 1) * S);
    qpos_.resize(nq, T);
    demos.state_names = {"x", "y", "z"};
    demos.has_image_column = true;
    demos.source = (tmp / "demos.csv").string();
    for (int i = 0; i < nq; ++i) joints.state_names.push_back("qpos" + std::to_string(i));
    joints.source = (tmp / "joint_states.csv").string();
    demonstrator.steps = T;
  }

  // Every task of the config, each with its sign shown, from the start pose (jittered: config.seed).
  void record_all() {
    std::mt19937_64 rng(config_.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (size_t di = 0; di < config_.tasks.size(); ++di) {
      const std::string& task = config_.tasks[di];
      const int id = static_cast<int>(di) + 1;
      const sim::DemoMotion motion = sim::motion_from_name(task);
      board_.set_sign(sign_index(task));
      demonstrator.start_pose = sim::kStartPose;
      if (config_.start_jitter > 0)
        for (auto& q : demonstrator.start_pose) q += config_.start_jitter * normal(rng);
      keep(id, task, motion, run(id, task, motion));
    }
  }

  DemoSet demos, joints;
  std::vector<cv::Mat> first_images;  // of each demo
  nlohmann::json demos_json = nlohmann::json::array();
  sim::DemonstratorConfig demonstrator;  // the last demo's
  double render_ms_sum = 0;
  long renders = 0;

 private:
  // One demo; every step renders the hand camera (and the video's frame) at the step's state.
  sim::DemoRun run(int id, const std::string& task, sim::DemoMotion motion) {
    const auto callback = [&](int k, const mjModel*, const mjData* d) {
      camera_.render_grey(d, cam_, frame_[static_cast<size_t>(k)]);
      render_ms_sum += camera_.last_render_ms();
      ++renders;
      for (int i = 0; i < nq_; ++i) qpos_(i, k) = d->qpos[i];
      if (video_.writer && k % config_.video_stride == 0) {
        video_.cam->render_rgb(d, -1, video_.frame);
        char label[64];
        std::snprintf(label, sizeof(label), "demo %d: %s   t = %5.2f s", id, task.c_str(), d->time);
        cv::putText(video_.frame, label, cv::Point(12, 30), cv::FONT_HERSHEY_SIMPLEX, 0.8,
                    cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
        video_.writer->write(video_.frame);
      }
    };
    const sim::DemoRun run = sim::run_demonstration(sim_, motion, demonstrator, callback);
    if (!run.position.allFinite())
      throw std::runtime_error("demo " + std::to_string(id) + " (" + task +
                               "): "
                               "the simulation produced non-finite positions");
    return run;
  }

  // Writes the demo's images and keeps its states, joint states and entry.
  void keep(int id, const std::string& task, sim::DemoMotion motion, const sim::DemoRun& run) {
    const int T = config_.steps;
    const fs::path image_dir = tmp_ / "images" / std::to_string(id);
    fs::create_directories(image_dir);
    Demonstration demo;
    demo.id = id;
    demo.t = run.time.transpose();
    demo.x = run.position;
    demo.images.resize(static_cast<size_t>(T));
    const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 6};
    for (int k = 0; k < T; ++k) {
      demo.images[static_cast<size_t>(k)] = image_relative_path(id, k);
      const std::string path = (tmp_ / demo.images[static_cast<size_t>(k)]).string();
      if (!cv::imwrite(path, frame_[static_cast<size_t>(k)], png))
        throw std::runtime_error(path + ": cannot write");
    }
    first_images.push_back(frame_[0].clone());
    demos.demos.push_back(demo);
    Demonstration jd;
    jd.id = id;
    jd.t = demo.t;
    jd.x = qpos_;
    joints.demos.push_back(std::move(jd));
    demos_json.push_back(
        {{"id", id},
         {"task", task},
         {"sign", task},
         {"motion", sim::motion_name(motion)},
         {"samples", T},
         {"start_pose", std::vector<double>(demonstrator.start_pose.begin(), demonstrator.start_pose.end())},
         {"final_position", {run.position(0, T - 1), run.position(1, T - 1), run.position(2, T - 1)}}});
  }

  const MultitaskRecorderConfig& config_;
  const fs::path& tmp_;
  sim::PandaSim& sim_;
  sim::SignBoard& board_;
  sim::OffscreenRenderer& camera_;
  int cam_;
  DemoVideo& video_;
  int nq_;
  cv::Mat frames_;
  std::vector<cv::Mat> frame_;  // views of frames_, one per step
  Mat qpos_;
};

// The name of each qpos entry: its joint's (with [i] for the entries of a free or ball joint).
std::vector<std::string> qpos_names(const mjModel* m) {
  std::vector<std::string> names(static_cast<size_t>(m->nq));
  for (int j = 0; j < m->njnt; ++j) {
    const char* name = mj_id2name(m, mjOBJ_JOINT, j);
    const int adr = m->jnt_qposadr[j];
    const int width = m->jnt_type[j] == mjJNT_FREE ? 7 : m->jnt_type[j] == mjJNT_BALL ? 4 : 1;
    for (int w = 0; w < width; ++w)
      names[static_cast<size_t>(adr + w)] = std::string(name ? name : "joint" + std::to_string(j)) +
                                            (width > 1 ? "[" + std::to_string(w) + "]" : "");
  }
  return names;
}

// What and how the recording is (dataset.json, without its wall time).
nlohmann::json dataset_info(const MultitaskRecorderConfig& config, const mjModel* m, int cam,
                            const sim::PandaSim& sim, const sim::OffscreenRenderer& camera,
                            const DemoRecorder& recorder, const MultitaskRecordSummary& summary,
                            const RunInfo& run_info) {
  const int S = config.image_size;
  return {
      {"format", kMultitaskFormat},
      {"version", kMultitaskFormatVersion},
      {"description",
       "ANDP multi-task demonstrations: TCP position and hand-camera image per 100 Hz control step, "
       "all of the same instant (docs/multitask_dataset.md)"},
      {"files",
       {{"states", "demos.csv"},
        {"joint_states", "joint_states.csv"},
        {"images", "images/<demo>/<step:04d>.png"}}},
      {"image",
       {{"width", S},
        {"height", S},
        {"channels", 1},
        {"camera", config.camera},
        {"fovy_deg", m->cam_fovy[cam]},
        {"offsamples", m->vis.quality.offsamples},
        {"grey", "0.299 R + 0.587 G + 0.114 B, 8 bit"},
        {"row0", "top"},
        {"instant", "rendered at the sample's state, before that step's command is applied"}}},
      {"units", {{"t", "s"}, {"x,y,z", "m, world frame, TCP site"}}},
      {"control_dt", sim.config().control_dt},
      {"physics_dt", m->opt.timestep},
      {"steps", config.steps},
      {"seed", config.seed},
      {"demos", recorder.demos_json},
      {"qpos_names", qpos_names(m)},
      {"first_image_mean_abs_diff_grey_levels", summary.first_image_mean_abs_diff},
      {"config",
       {{"recorder", nlohmann::json(config)},
        {"demonstrator", nlohmann::json(recorder.demonstrator)},
        {"sim", nlohmann::json(sim.config())},
        {"scene", config.scene}}},
      {"renderer",
       {{"gl_renderer", camera.gl_context().gl_renderer()},
        {"platform", camera.gl_context().platform()},
        {"render_ms_mean", summary.render_ms_mean}}},
      {"video", summary.video_path},
      {"run_info", to_json(run_info)},
  };
}

// Reads the data set in tmp back through the learner's reader before it may replace anything: a data set we
// cannot load is not a data set. The pixels must be exactly what was rendered. Returns the samples read.
long check_read_back(const fs::path& tmp, const MultitaskRecorderConfig& config,
                     const std::vector<cv::Mat>& first_images) {
  const int S = config.image_size, T = config.steps;
  const MultitaskDataset check = load_multitask_dataset(tmp.string());
  long col = 0;
  for (size_t di = 0; di < check.demos.demos.size(); ++di) col += check.demos.demos[di].samples();
  if (col != static_cast<long>(config.tasks.size()) * T || check.images.count != col)
    throw std::runtime_error(tmp.string() + ": read back " + std::to_string(check.images.count) +
                             " images, wrote " + std::to_string(config.tasks.size() * T));
  for (size_t di = 0; di < first_images.size(); ++di) {
    const cv::Mat& img = first_images[di];
    for (int r = 0; r < S; ++r)
      for (int c = 0; c < S; ++c)
        if (check.images.image(static_cast<int>(di) * T).data[r * S + c] != img.at<unsigned char>(r, c))
          throw std::runtime_error(tmp.string() + ": image of demo " + std::to_string(di + 1) +
                                   " step 0 reads back different pixels");
  }
  return col;
}

MultitaskRecordSummary record_into(const fs::path& tmp, const fs::path& out,
                                   const MultitaskRecorderConfig& config) {
  const auto t_start = std::chrono::steady_clock::now();
  const RunInfo run_info = collect_run_info();

  setenv("EGL_PLATFORM", "surfaceless", 0);
  sim::Scene scene(config.scene);
  if (config.offsamples >= 0) scene.model()->vis.quality.offsamples = config.offsamples;
  sim::PandaSim sim(scene);
  sim::SignBoard board(scene);
  const int cam = scene.camera_id(config.camera);
  const mjModel* m = scene.model();
  check_image_size(config, m);
  sim::OffscreenRenderer camera(m, config.image_size, config.image_size);
  DemoVideo video = open_video(config, m, sim.config().control_dt);

  DemoRecorder recorder(config, tmp, sim, board, camera, cam, video, m->nq);
  recorder.record_all();

  MultitaskRecordSummary summary;
  if (video.writer) {
    video.writer->close();
    summary.video_path = video.writer->path();
  }
  const std::vector<cv::Mat>& first_images = recorder.first_images;
  for (size_t a = 0; a < first_images.size(); ++a)
    for (size_t b = a + 1; b < first_images.size(); ++b)
      summary.first_image_mean_abs_diff.push_back(mean_abs_diff(first_images[a], first_images[b]));

  save_demo_csv(recorder.demos.source, recorder.demos);
  save_demo_csv(recorder.joints.source, recorder.joints);
  summary.render_ms_mean = recorder.renders ? recorder.render_ms_sum / recorder.renders : 0.0;
  nlohmann::json info = dataset_info(config, m, cam, sim, camera, recorder, summary, run_info);
  info["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  write_file_atomic((tmp / "dataset.json").string(), info.dump(2) + "\n");

  const long col = check_read_back(tmp, config, first_images);
  replace_folder(tmp, out);
  summary.dir = out.string();
  summary.demos = static_cast<int>(config.tasks.size());
  summary.samples = col;
  summary.bytes = folder_bytes(out);
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return summary;
}

}  // namespace
}  // namespace andp::tools
