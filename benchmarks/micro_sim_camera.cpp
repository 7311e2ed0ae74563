// Physics + task-space controller + the 64x64 grey hand camera on models/multitask_scene.xml: the loop of the
// image task. 100 Hz control (1 ms implicit physics); the camera renders every `stride` control steps
// (stride 5 = 20 Hz, the goal case; stride 1 = 100 Hz, the data-set recorder's rate; 0 = no camera), with the
// scene's multisampling (offsamples 4, MuJoCo's default) or none (offsamples 0: ~3x cheaper frames here).
// Counters: real_time_factor (simulated s per wall s, one core; goal >= 15 at 20 Hz), render_ms (mean wall
// time per hand-camera frame: scene update + render + readback + grey), frames_per_s. Mesa llvmpipe (EGL
// surfaceless, set when EGL_PLATFORM is unset; LP_NUM_THREADS=1 when unset) on a CPU machine, the NVIDIA EGL
// driver on a GPU machine.
//   build/bin/micro_sim_camera --benchmark_out=results/micro/micro_sim_camera.json
//   --benchmark_out_format=json
#include <cmath>
#include <cstdlib>
#include <memory>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "sim/offscreen_renderer.hpp"
#include "sim/panda_sim.hpp"
#include "sim/sign_board.hpp"

namespace {

using andp::sim::OffscreenRenderer;
using andp::sim::PandaSim;
using andp::sim::Scene;

const bool kEnvSet = [] {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);
  return true;
}();

void BM_SimWithHandCamera(benchmark::State& state) {
  const int stride = static_cast<int>(state.range(0));
  Scene scene(std::string(ANDP_SOURCE_DIR) + "/models/multitask_scene.xml");
  if (state.range(1) >= 0) scene.model()->vis.quality.offsamples = static_cast<int>(state.range(1));
  andp::sim::SignBoard(scene).set_sign(andp::sim::Sign::kSine);
  PandaSim sim(scene);
  std::unique_ptr<OffscreenRenderer> camera;
  if (stride > 0) camera = std::make_unique<OffscreenRenderer>(scene.model(), 64, 64);
  const int cam = scene.camera_id("hand_cam");
  cv::Mat image(64, 64, CV_8UC1);
  long control_steps = 0, frames = 0;
  double render_ms = 0;
  for (auto _ : state) {
    // A 0.1 m circle at 0.16 m/s; restart from the start pose every 4 s of simulated time.
    if (sim.time() > 4.0) sim.reset();
    if (stride > 0 && control_steps % stride == 0) {
      sim.observe();  // the image shows the state the command below is computed from
      camera->render_grey(sim.data(), cam, image);
      render_ms += camera->last_render_ms();
      ++frames;
      benchmark::DoNotOptimize(image.data[0]);
    }
    const double t = sim.time(), w = 1.6;
    sim.control_step_linear(Eigen::Vector3d(-0.16 * std::sin(w * t), 0.16 * std::cos(w * t), 0));
    benchmark::DoNotOptimize(sim.data()->qpos[0]);
    ++control_steps;
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(control_steps * sim.config().control_dt, benchmark::Counter::kIsRate);
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["render_ms"] = frames ? render_ms / frames : 0.0;
  if (camera) state.SetLabel(camera->gl_context().gl_renderer());
}
// offsamples -1 = the scene's (MuJoCo's default 4: MSAA); 0 = no multisampling.
BENCHMARK(BM_SimWithHandCamera)
    ->ArgNames({"stride", "offsamples"})
    ->Args({0, -1})
    ->Args({5, -1})
    ->Args({1, -1})
    ->Args({5, 0})
    ->Args({1, 0})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
