#pragma once
// A headless OpenGL context through EGL: no window, no X server, no pbuffer surface. MuJoCo renders into its
// own offscreen framebuffer object, so a context made current with EGL_NO_SURFACE is all it needs.
//
// Display selection, first that initialises wins:
//   1. MUJOCO_EGL_DEVICE_ID=<n> set: only EGL device n (EGL_EXT_platform_device), as dm_control does.
//   2. EGL devices (EGL_EXT_device_enumeration): the NVIDIA driver on a GPU machine; Mesa's software device.
//   3. The Mesa surfaceless platform (EGL_MESA_platform_surfaceless): llvmpipe on a CPU machine.
//   4. eglGetDisplay(EGL_DEFAULT_DISPLAY), which honours EGL_PLATFORM (e.g. EGL_PLATFORM=surfaceless).
// The EGLDisplay is initialised once per process and never terminated (eglTerminate would destroy every other
// context on it; the NVIDIA driver is known to crash in eglTerminate at exit).
//
// A context is current on one thread at a time: create one EglContext per rendering thread, or call
// make_current() on the thread that is about to render.
#include <string>

#include "common/config_json.hpp"

namespace andp::sim {

struct EglContextConfig {
  // GL compatibility profile version requested; MuJoCo 2.2 needs >= 1.5 with framebuffer objects. 0 = the
  // driver's default (a compatibility context, which is what MuJoCo's fixed-function renderer uses).
  int gl_major = 0;
  int gl_minor = 0;
};
ANDP_CONFIG_JSON(EglContextConfig, gl_major, gl_minor)

class EglContext {
 public:
  // Creates the context and makes it current on the calling thread. Throws std::runtime_error that names the
  // packages and environment variables needed when no EGL display can be initialised.
  explicit EglContext(const EglContextConfig& config = {});
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Makes this context current on the calling thread (also binds EGL_OPENGL_API, which is per thread).
  void make_current();
  bool is_current() const;
  // Detaches the context from the calling thread so another thread can make it current.
  void release();

  // Which display was used, e.g. "EGL device 0", "Mesa surfaceless platform".
  const std::string& platform() const { return platform_; }
  // GL_VENDOR / GL_RENDERER / GL_VERSION strings, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& gl_vendor() const { return gl_vendor_; }
  const std::string& gl_renderer() const { return gl_renderer_; }
  const std::string& gl_version() const { return gl_version_; }

 private:
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string platform_, gl_vendor_, gl_renderer_, gl_version_;
};

// The text of the error thrown when headless GL cannot be set up (also used by tests to skip cleanly).
extern const char* const kEglHelp;

}  // namespace andp::sim
