#pragma once
// Offscreen MuJoCo camera images through a headless EGL context (sim/egl_context.hpp).
//
// Images are top-down (row 0 is the top of the picture; mjr_readPixels is bottom-up and is flipped here).
// Grey = 0.299 R + 0.587 G + 0.114 B, rounded (OpenCV's fixed-point weights). Colour images are BGR, the
// order cv::imwrite and cv::VideoWriter expect. The size given to the constructor must fit the model's
// offscreen buffer (<visual><global offwidth=".." offheight=".."/></visual>, default 640x480).
//
// After the first call, render_grey / render_rgb do not allocate on the C++ side when `out` already has the
// right size and type (cv::Mat::create is a no-op then), so they can run inside a control loop.
//
// Threading: a renderer owns its own GL context and makes it current on the calling thread at each call; use
// one renderer per thread (the mjModel may be shared). mjv_updateScene briefly uses the mjData's stack, so do
// not render one mjData from two threads at once.
#include <array>
#include <memory>
#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "common/config_json.hpp"
#include "sim/egl_context.hpp"

namespace andp::sim {

// The free (third-person) camera used when camera_id == -1: an orbit around `lookat`.
struct FreeCamera {
  std::array<double, 3> lookat = {0.4, 0.0, 0.35};  // world point looked at (m)
  double distance = 1.8;                            // from lookat (m)
  double azimuth = 150.0;                           // about world z (deg); 90 looks along +y
  double elevation = -25.0;                         // (deg); negative looks down

  // MuJoCo's default view of the whole model (mjv_defaultFreeCamera: stat.center, 1.5 x stat.extent, and the
  // <visual><global azimuth elevation> angles).
  static FreeCamera whole_model(const mjModel* m);
};
ANDP_CONFIG_JSON(FreeCamera, lookat, distance, azimuth, elevation)

struct OffscreenRendererConfig {
  FreeCamera free_camera;
  int max_geoms = 2000;      // capacity of the abstract scene (mjv_makeScene)
  bool shadows = false;      // shadows cost ~10x on llvmpipe (measured 43-54 fps vs 480-1200 at 64x64)
  bool reflections = false;  // reflective materials render the scene twice
  bool skybox = true;
};
ANDP_CONFIG_JSON(OffscreenRendererConfig, free_camera, max_geoms, shadows, reflections, skybox)

class OffscreenRenderer {
 public:
  // `m` must outlive the renderer. Throws std::runtime_error when width/height are not positive, exceed the
  // model's offscreen buffer, or when no EGL context can be created.
  OffscreenRenderer(const mjModel* m, int width, int height, const OffscreenRendererConfig& config = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // camera_id: a model camera (0 .. ncam-1, see mj_name2id(m, mjOBJ_CAMERA, name)) or -1 for the free camera.
  // `d` must belong to the model given to the constructor and be up to date (mj_forward / mj_step).
  void render_grey(const mjData* d, int camera_id, cv::Mat& out);  // CV_8UC1, height x width
  void render_rgb(const mjData* d, int camera_id, cv::Mat& out);   // CV_8UC3 BGR, height x width

  // Wall time of the last render_* call: scene update + GL render + readback + conversion (ms).
  double last_render_ms() const { return last_render_ms_; }
  int width() const { return width_; }
  int height() const { return height_; }

  FreeCamera& free_camera() { return config_.free_camera; }
  void set_free_camera(const FreeCamera& camera) { config_.free_camera = camera; }

  // Re-uploads texture `texid` to the GPU after its pixels in m->tex_rgb were changed (e.g. a sign swap done
  // by editing pixels). Changing a geom's material (m->geom_matid) needs no upload.
  void upload_texture(int texid);

  // Hands the GL context over: call on the thread that used the renderer last before using it on another one.
  void release_context() { gl_->release(); }

  const EglContext& gl_context() const { return *gl_; }

 private:
  void render_raw(const mjData* d, int camera_id);

  const mjModel* model_;
  int width_, height_;
  OffscreenRendererConfig config_;
  std::unique_ptr<EglContext> gl_;  // declared before the MuJoCo GL state: destroyed after it
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  std::vector<unsigned char> rgb_;  // bottom-up RGB from mjr_readPixels
  double last_render_ms_ = 0.0;
};

}  // namespace andp::sim
