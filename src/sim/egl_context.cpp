#include "sim/egl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace andp::sim {

const char* const kEglHelp =
    "headless rendering needs EGL with desktop OpenGL: on a CPU machine install the Debian packages libegl1 "
    "libegl-mesa0 libgl1-mesa-dri and set EGL_PLATFORM=surfaceless; on a GPU machine install the NVIDIA EGL "
    "driver and set MUJOCO_GL=egl (optionally MUJOCO_EGL_DEVICE_ID=<n>)";

namespace {

std::string hex(EGLint code) {
  std::ostringstream s;
  s << "0x" << std::hex << code;
  return s.str();
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool start_ok = p == list || p[-1] == ' ';
    const bool end_ok = p[n] == '\0' || p[n] == ' ';
    if (start_ok && end_ok) return true;
  }
  return false;
}

// The one process-wide display, chosen and initialised on first use.
struct DisplayState {
  std::mutex mutex;
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string platform;
};

DisplayState& display_state() {
  static DisplayState state;
  return state;
}

bool try_initialise(EGLDisplay dpy, const std::string& what, std::vector<std::string>& log) {
  if (dpy == EGL_NO_DISPLAY) {
    log.push_back(what + ": no display (" + hex(eglGetError()) + ")");
    return false;
  }
  EGLint major = 0, minor = 0;
  if (eglInitialize(dpy, &major, &minor) != EGL_TRUE) {
    log.push_back(what + ": eglInitialize failed (" + hex(eglGetError()) + ")");
    return false;
  }
  // MuJoCo needs desktop GL and a context without a surface.
  const char* ext = eglQueryString(dpy, EGL_EXTENSIONS);
  const char* apis = eglQueryString(dpy, EGL_CLIENT_APIS);
  if (!has_extension(apis, "OpenGL")) {
    log.push_back(what + ": no desktop OpenGL (client APIs: " + std::string(apis ? apis : "?") + ")");
    eglTerminate(dpy);
    return false;
  }
  if (!has_extension(ext, "EGL_KHR_surfaceless_context")) {
    log.push_back(what + ": no EGL_KHR_surfaceless_context");
    eglTerminate(dpy);
    return false;
  }
  return true;
}

// Picks and initialises the display; the caller holds the mutex. Returns EGL_NO_DISPLAY and fills `log`.
EGLDisplay choose_display(std::string& platform, std::vector<std::string>& log) {
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_ext == nullptr) {
    log.push_back("no EGL client extensions (libEGL missing or too old, " + hex(eglGetError()) + ")");
  }
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  const bool device_ok = get_platform_display != nullptr && query_devices != nullptr &&
                         has_extension(client_ext, "EGL_EXT_platform_device");

  // 1 and 2: EGL devices.
  const char* device_env = std::getenv("MUJOCO_EGL_DEVICE_ID");
  if (device_ok) {
    EGLint count = 0;
    std::vector<EGLDeviceEXT> devices;
    if (query_devices(0, nullptr, &count) == EGL_TRUE && count > 0) {
      devices.resize(static_cast<size_t>(count));
      query_devices(count, devices.data(), &count);
      devices.resize(static_cast<size_t>(count));
    }
    int first = 0, last = static_cast<int>(devices.size()) - 1;
    if (device_env != nullptr && *device_env != '\0') {
      char* end = nullptr;
      const long id = std::strtol(device_env, &end, 10);
      if (*end != '\0' || id < 0 || id >= static_cast<long>(devices.size())) {
        throw std::runtime_error("EGL: MUJOCO_EGL_DEVICE_ID='" + std::string(device_env) +
                                 "' is not a device index in [0, " + std::to_string(devices.size()) + ")");
      }
      first = last = static_cast<int>(id);
    }
    for (int i = first; i <= last; ++i) {
      const std::string what = "EGL device " + std::to_string(i);
      EGLDisplay dpy =
          get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<size_t>(i)], nullptr);
      if (try_initialise(dpy, what, log)) {
        platform = what;
        return dpy;
      }
    }
    if (devices.empty()) log.push_back("EGL device platform: no devices");
    if (device_env != nullptr && *device_env != '\0') return EGL_NO_DISPLAY;  // the user asked for that one
  } else {
    log.push_back("EGL device platform: not supported by this libEGL");
  }

  // 3: Mesa surfaceless.
  if (get_platform_display != nullptr && has_extension(client_ext, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay dpy = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (try_initialise(dpy, "Mesa surfaceless platform", log)) {
      platform = "Mesa surfaceless platform";
      return dpy;
    }
  } else {
    log.push_back("Mesa surfaceless platform: not supported by this libEGL");
  }

  // 4: the default display (EGL_PLATFORM picks the platform).
  EGLDisplay dpy = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (try_initialise(dpy, "default display", log)) {
    platform = "default display";
    return dpy;
  }
  return EGL_NO_DISPLAY;
}

EGLDisplay shared_display(std::string& platform) {
  DisplayState& state = display_state();
  std::lock_guard<std::mutex> lock(state.mutex);
  if (state.display == EGL_NO_DISPLAY) {
    std::vector<std::string> log;
    std::string chosen;
    EGLDisplay dpy = choose_display(chosen, log);
    if (dpy == EGL_NO_DISPLAY) {
      std::string msg = "EGL: no display could be initialised (";
      for (size_t i = 0; i < log.size(); ++i) msg += (i ? "; " : "") + log[i];
      throw std::runtime_error(msg + "): " + kEglHelp);
    }
    state.display = dpy;
    state.platform = chosen;
  }
  platform = state.platform;
  return state.display;
}

const char* gl_string(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "?";
}

}  // namespace

EglContext::EglContext(const EglContextConfig& config) {
  EGLDisplay dpy = shared_display(platform_);
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
    throw std::runtime_error("EGL: eglBindAPI(EGL_OPENGL_API) failed on " + platform_ + " (" +
                             hex(eglGetError()) + "): " + kEglHelp);
  }
  const EGLint config_attribs[] = {EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_ALPHA_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_STENCIL_SIZE,
                                   8,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_NONE};
  EGLConfig egl_config = nullptr;
  EGLint n_configs = 0;
  if (eglChooseConfig(dpy, config_attribs, &egl_config, 1, &n_configs) != EGL_TRUE || n_configs < 1) {
    // The offscreen FBO does not use the config's buffers; a config-less context is as good.
    if (!has_extension(eglQueryString(dpy, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
      throw std::runtime_error("EGL: no RGBA8/depth24 OpenGL config on " + platform_ + ": " + kEglHelp);
    }
    egl_config = EGL_NO_CONFIG_KHR;
  }
  std::vector<EGLint> ctx_attribs;
  if (config.gl_major > 0) {
    ctx_attribs = {EGL_CONTEXT_MAJOR_VERSION,       config.gl_major,
                   EGL_CONTEXT_MINOR_VERSION,       config.gl_minor,
                   EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT};
  }
  ctx_attribs.push_back(EGL_NONE);
  EGLContext ctx = eglCreateContext(dpy, egl_config, EGL_NO_CONTEXT, ctx_attribs.data());
  if (ctx == EGL_NO_CONTEXT) {
    throw std::runtime_error("EGL: eglCreateContext failed on " + platform_ + " (" + hex(eglGetError()) +
                             "): " + kEglHelp);
  }
  display_ = dpy;
  context_ = ctx;
  try {
    make_current();
  } catch (...) {
    eglDestroyContext(dpy, ctx);
    throw;
  }
  gl_vendor_ = gl_string(GL_VENDOR);
  gl_renderer_ = gl_string(GL_RENDERER);
  gl_version_ = gl_string(GL_VERSION);
}

EglContext::~EglContext() {
  if (context_ == nullptr) return;
  if (eglGetCurrentContext() == static_cast<EGLContext>(context_)) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  eglDestroyContext(display_, static_cast<EGLContext>(context_));
}

void EglContext::make_current() {
  if (is_current()) return;
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE ||
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, static_cast<EGLContext>(context_)) !=
          EGL_TRUE) {
    throw std::runtime_error("EGL: eglMakeCurrent without a surface failed on " + platform_ + " (" +
                             hex(eglGetError()) + "); the context may be current on another thread");
  }
}

void EglContext::release() {
  if (is_current()) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

bool EglContext::is_current() const { return eglGetCurrentContext() == static_cast<EGLContext>(context_); }

}  // namespace andp::sim
