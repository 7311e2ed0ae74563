// Records the multi-task image data set (docs/multitask_dataset.md): three scripted Panda demos (sine, line,
// curve) with the matching sign in view, 100 Hz TCP positions and 64x64 grey hand-camera images.
//   make_multitask_dataset [--out DIR] [--scene XML] [--image-size N] [--seed S] [--steps N]
//                          [--start-jitter RAD] [--video FILE.mp4]
// On a CPU machine EGL_PLATFORM=surfaceless is set when unset (Mesa llvmpipe); LP_NUM_THREADS=1 likewise.
#include <cstdlib>
#include <exception>
#include <iomanip>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "tools/multitask_dataset.hpp"

int main(int argc, char** argv) {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);  // as fast at 64x64, and leaves the other cores alone
  CLI::App app{"Record the ANDP multi-task image data set (three scripted demos on the simulated Panda)"};
  andp::tools::MultitaskRecorderConfig cfg;
  std::string out = "data/multitask";
  app.add_option("--out", out, "data set folder (written as DIR.tmp, then renamed)")->capture_default_str();
  app.add_option("--scene", cfg.scene, "MJCF scene with the Panda, hand_cam and the sign")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  app.add_option("--image-size", cfg.image_size, "hand-camera image side (pixels)")
      ->capture_default_str()
      ->check(CLI::Range(1, 480));
  app.add_option("--offsamples", cfg.offsamples, "MSAA samples of the camera (-1 = the scene's)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 16));
  app.add_option("--seed", cfg.seed, "random seed (start-pose jitter)")->capture_default_str();
  app.add_option("--steps", cfg.steps, "control steps per demo (100 Hz)")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000000));
  app.add_option("--start-jitter", cfg.start_jitter, "std of Gaussian noise on the start joint angles (rad)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--task", cfg.tasks, "tasks in demo order (sine, line, curve)");
  app.add_option("--video", cfg.video_path, "also write a third-person video of the demos (MP4)");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto s = andp::tools::record_multitask_dataset(out, cfg);
    std::cout << std::fixed << std::setprecision(2) << "wrote " << s.dir << ": " << s.demos << " demos, "
              << s.samples << " samples, " << s.bytes / 1024.0 / 1024.0 << " MiB, " << s.wall_s << " s wall, "
              << std::setprecision(3) << s.render_ms_mean << " ms per hand-camera frame\n";
    std::cout << std::setprecision(1) << "mean |difference| of the demos' first images (grey levels):";
    for (double d : s.first_image_mean_abs_diff) std::cout << " " << d;
    std::cout << "\n";
    if (!s.video_path.empty()) std::cout << "video: " << s.video_path << "\n";
  } catch (const std::exception& e) {
    std::cerr << "make_multitask_dataset: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
