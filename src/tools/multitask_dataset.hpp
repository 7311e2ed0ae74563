#pragma once
// Records the multi-task image data set (docs/multitask_dataset.md): the three scripted demonstrators (sine,
// line, curve) on models/multitask_scene.xml, each with its matching sign shown, recorded at the control rate
// (100 Hz): time, TCP position and the grey hand-camera image, all of the same instant (the image is rendered
// in the demonstrator's per-step callback, which runs before that step's command is applied), plus the full
// MuJoCo qpos of that instant so any image can be rendered again.
//
// This sits between the learner's data format (andp) and the simulation (andp::sim), so it lives with the
// tools (library andp_tools) and neither library depends on the other.
//
// EGL: set EGL_PLATFORM=surfaceless on a CPU machine (the tool does so when unset).
#include <cstdint>
#include <string>
#include <vector>

#include "common/config_json.hpp"

namespace andp::tools {

struct MultitaskRecorderConfig {
  std::string scene = std::string(ANDP_SOURCE_DIR) + "/models/multitask_scene.xml";
  std::string camera = "hand_cam";  // model camera of the images
  int image_size = 64;              // square, pixels; <= the scene's offscreen buffer (480)
  // MSAA samples of the offscreen buffer; -1 = the scene's (<visual><quality offsamples>, MuJoCo default 4).
  // Policies must see images rendered the same way at run time; 0 makes frames ~3x cheaper on llvmpipe.
  int offsamples = -1;
  int steps = 1300;           // control steps per demo (13 s at 100 Hz, the paper's)
  std::uint64_t seed = 1;     // drives start_jitter (std::mt19937_64 + std::normal_distribution)
  double start_jitter = 0.0;  // rad: std of Gaussian noise on the 7 start joint angles; 0 = paper's pose
  std::vector<std::string> tasks = {"sine", "line", "curve"};  // demo ids 1, 2, ... in this order
  // Third-person MP4 of all demos (free camera, task name drawn in); empty = none.
  std::string video_path;
  int video_width = 640;
  int video_height = 480;
  int video_stride = 4;  // control steps per video frame: 100 Hz / 4 = 25 fps = real time
};
ANDP_CONFIG_JSON(MultitaskRecorderConfig, scene, camera, image_size, offsamples, steps, seed, start_jitter,
                 tasks, video_path, video_width, video_height, video_stride)

struct MultitaskRecordSummary {
  std::string dir;
  std::string video_path;  // as written (may be the .avi fallback); empty without video
  int demos = 0;
  long samples = 0;
  double wall_s = 0;          // whole run, including writing and the validating read-back
  double render_ms_mean = 0;  // hand-camera frame (scene update + render + readback + grey)
  std::uintmax_t bytes = 0;   // size of the data set folder on disk (sum of file sizes)
  // Mean absolute difference (grey levels 0-255) between the first images of demos a and b, a < b, in
  // order (0,1), (0,2), (1,2), ...
  std::vector<double> first_image_mean_abs_diff;
};

// Runs the demos and writes the data set to `out_dir`. Everything is written to `<out_dir>.tmp` first,
// read back and validated with andp::load_multitask_dataset, and only then renamed onto `out_dir`, so a
// failed or interrupted run never replaces a good data set. An existing `out_dir` is replaced only if it is a
// data set itself (holds dataset.json); anything else is refused. Throws std::runtime_error naming the path
// or option on failure; std::invalid_argument for a bad config.
MultitaskRecordSummary record_multitask_dataset(const std::string& out_dir,
                                                const MultitaskRecorderConfig& config);

// Records the data set into `out_dir` unless one recorded with the same config by the same code (git
// revision) is there; returns whether it recorded. A data set of other settings or older code is replaced.
// Under an exclusive lock on `<out_dir>.lock`, so that processes started side by side (the shards of a first
// run on a fresh clone) record it once: the others wait, then find it. Two recorders writing one folder
// broke both (measured).
bool record_multitask_dataset_once(const std::string& out_dir, const MultitaskRecorderConfig& config);

// Relative image path of a sample inside the data set: images/<demo id>/<step, 4 digits>.png.
std::string image_relative_path(int demo_id, int step);

}  // namespace andp::tools
