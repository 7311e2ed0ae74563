#include "sim/offscreen_renderer.hpp"

#include <chrono>
#include <stdexcept>
#include <string>

namespace andp::sim {

FreeCamera FreeCamera::whole_model(const mjModel* m) {
  if (m == nullptr) throw std::runtime_error("FreeCamera::whole_model: model is null");
  mjvCamera cam;
  mjv_defaultFreeCamera(m, &cam);
  FreeCamera fc;
  for (int i = 0; i < 3; ++i) fc.lookat[i] = cam.lookat[i];
  fc.distance = cam.distance;
  fc.azimuth = cam.azimuth;
  fc.elevation = cam.elevation;
  return fc;
}

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height,
                                     const OffscreenRendererConfig& config)
    : model_(m), width_(width), height_(height), config_(config) {
  if (m == nullptr) throw std::runtime_error("OffscreenRenderer: model is null");
  if (width <= 0 || height <= 0) {
    throw std::runtime_error("OffscreenRenderer: image size " + std::to_string(width) + "x" +
                             std::to_string(height) + " is not positive");
  }
  const int offw = m->vis.global.offwidth, offh = m->vis.global.offheight;
  if (width > offw || height > offh) {
    throw std::runtime_error(
        "OffscreenRenderer: image size " + std::to_string(width) + "x" + std::to_string(height) +
        " exceeds the model's offscreen buffer " + std::to_string(offw) + "x" + std::to_string(offh) +
        "; raise <visual><global offwidth=\"..\" offheight=\"..\"/></visual> in the model");
  }
  if (config.max_geoms <= 0) throw std::runtime_error("OffscreenRenderer: config max_geoms must be positive");

  gl_ = std::make_unique<EglContext>();

  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  mjv_makeScene(m, &scene_, config.max_geoms);
  mjr_makeContext(m, &context_, mjFONTSCALE_50);
  scene_.flags[mjRND_SHADOW] = config.shadows ? 1 : 0;
  scene_.flags[mjRND_REFLECTION] = config.reflections ? 1 : 0;
  scene_.flags[mjRND_SKYBOX] = config.skybox ? 1 : 0;

  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offFBO == 0) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw std::runtime_error("OffscreenRenderer: MuJoCo could not create its offscreen framebuffer on " +
                             gl_->platform() + " (" + gl_->gl_renderer() + ", GL " + gl_->gl_version() + ")");
  }
  rgb_.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
}

OffscreenRenderer::~OffscreenRenderer() {
  try {
    gl_->make_current();
  } catch (...) {
    // The GL objects die with the context anyway; free the CPU side regardless.
  }
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

void OffscreenRenderer::render_raw(const mjData* d, int camera_id) {
  if (d == nullptr) throw std::runtime_error("OffscreenRenderer: mjData is null");
  if (camera_id < -1 || camera_id >= model_->ncam) {
    throw std::runtime_error("OffscreenRenderer: camera id " + std::to_string(camera_id) +
                             " out of range [-1, " + std::to_string(model_->ncam) + ")");
  }
  gl_->make_current();
  if (camera_id >= 0) {
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = camera_id;
  } else {
    const FreeCamera& fc = config_.free_camera;
    camera_.type = mjCAMERA_FREE;
    camera_.fixedcamid = -1;
    for (int i = 0; i < 3; ++i) camera_.lookat[i] = fc.lookat[i];
    camera_.distance = fc.distance;
    camera_.azimuth = fc.azimuth;
    camera_.elevation = fc.elevation;
  }
  // mjv_updateScene takes a non-const mjData only for its scratch stack, which it restores.
  mjv_updateScene(model_, const_cast<mjData*>(d), &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  const mjrRect viewport{0, 0, width_, height_};
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(rgb_.data(), nullptr, viewport, &context_);
}

void OffscreenRenderer::render_grey(const mjData* d, int camera_id, cv::Mat& out) {
  const auto t0 = std::chrono::steady_clock::now();
  render_raw(d, camera_id);
  out.create(height_, width_, CV_8UC1);
  for (int r = 0; r < height_; ++r) {
    const unsigned char* src = rgb_.data() + static_cast<size_t>(height_ - 1 - r) * width_ * 3;
    unsigned char* dst = out.ptr<unsigned char>(r);
    for (int c = 0; c < width_; ++c, src += 3) {
      // 0.299, 0.587, 0.114 in 14-bit fixed point (sum 16384), rounded.
      dst[c] = static_cast<unsigned char>((4899u * src[0] + 9617u * src[1] + 1868u * src[2] + 8192u) >> 14);
    }
  }
  last_render_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void OffscreenRenderer::render_rgb(const mjData* d, int camera_id, cv::Mat& out) {
  const auto t0 = std::chrono::steady_clock::now();
  render_raw(d, camera_id);
  out.create(height_, width_, CV_8UC3);
  for (int r = 0; r < height_; ++r) {
    const unsigned char* src = rgb_.data() + static_cast<size_t>(height_ - 1 - r) * width_ * 3;
    unsigned char* dst = out.ptr<unsigned char>(r);
    for (int c = 0; c < width_; ++c, src += 3, dst += 3) {
      dst[0] = src[2];
      dst[1] = src[1];
      dst[2] = src[0];
    }
  }
  last_render_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void OffscreenRenderer::upload_texture(int texid) {
  if (texid < 0 || texid >= model_->ntex) {
    throw std::runtime_error("OffscreenRenderer: texture id " + std::to_string(texid) + " out of range [0, " +
                             std::to_string(model_->ntex) + ")");
  }
  gl_->make_current();
  mjr_uploadTexture(model_, &context_, texid);
}

}  // namespace andp::sim
