// Offscreen render + readback cost: the 64x64 grey hand-camera image (per control step of the image task) and
// a 640x480 colour snapshot, at offsamples 0 and 4 (MSAA). Runs on a CPU machine through Mesa llvmpipe (EGL
// surfaceless, set here when EGL_PLATFORM is unset) or on the NVIDIA EGL driver. LP_NUM_THREADS (llvmpipe
// threads) is left to the caller: 1 is as fast at 64x64.
//   build/bin/micro_render --benchmark_out=results/micro_render.json --benchmark_out_format=json
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include "sim/offscreen_renderer.hpp"

namespace {

// A sign on a table with a dozen other geoms and a checker floor, roughly the multi-task scene's load.
std::string bench_scene_xml() {
  std::string clutter;
  for (int i = 0; i < 12; ++i) {
    clutter += "<geom type=\"capsule\" size=\"0.04 0.12\" pos=\"" + std::to_string(-0.3 + 0.05 * i) +
               " -0.3 0.5\" rgba=\"0.8 0.8 0.8 1\"/>\n";
  }
  return R"(<mujoco model="micro_render">
  <option gravity="0 0 0"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>
    <texture name="sign" type="2d" file=")" +
         std::string(ANDP_SOURCE_DIR) + R"(/models/textures/sign_sine.png"/>
    <material name="sign" texture="sign"/>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256" rgb1=".2 .3 .4" rgb2=".3 .4 .5"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom type="plane" size="2 2 0.1" material="grid"/>
    <geom type="box" size="0.4 0.4 0.2" pos="0 0 0.2" rgba="0.6 0.5 0.4 1"/>
    <geom type="box" size="0.1 0.1 0.005" pos="0 0 0.405" material="sign"/>
    )" + clutter +
         R"(<body pos="0 0 0.65">
      <joint type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.01" mass="0.1" contype="0" conaffinity="0" group="3"/>
      <camera name="hand" xyaxes="1 0 0 0 1 0" fovy="45"/>
    </body>
  </worldbody>
</mujoco>
)";
}

struct BenchScene {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  explicit BenchScene(int offsamples) {
    const std::string path = "/tmp/andp_micro_render_" + std::to_string(::getpid()) + ".xml";
    std::ofstream(path) << bench_scene_xml();
    char err[1000] = "";
    m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
    std::remove(path.c_str());
    if (m == nullptr) throw std::runtime_error("micro_render: scene did not load: " + std::string(err));
    m->vis.quality.offsamples = offsamples;
    d = mj_makeData(m);
    mj_forward(m, d);
  }
  ~BenchScene() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
};

void run(benchmark::State& state, int width, int height, bool grey) {
  BenchScene scene(static_cast<int>(state.range(0)));
  andp::sim::OffscreenRenderer renderer(scene.m, width, height);
  const int cam = mj_name2id(scene.m, mjOBJ_CAMERA, "hand");
  cv::Mat img;
  // Warm-up: first frame compiles shaders and uploads textures.
  grey ? renderer.render_grey(scene.d, cam, img) : renderer.render_rgb(scene.d, cam, img);
  for (auto _ : state) {
    grey ? renderer.render_grey(scene.d, cam, img) : renderer.render_rgb(scene.d, cam, img);
    benchmark::DoNotOptimize(img.data);
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(renderer.gl_context().gl_renderer());
}

void BM_RenderGrey64(benchmark::State& state) { run(state, 64, 64, true); }
void BM_RenderRgb640x480(benchmark::State& state) { run(state, 640, 480, false); }

BENCHMARK(BM_RenderGrey64)
    ->ArgName("offsamples")
    ->Arg(0)
    ->Arg(4)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_RenderRgb640x480)
    ->ArgName("offsamples")
    ->Arg(0)
    ->Arg(4)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
