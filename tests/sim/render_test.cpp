// Offscreen rendering, sign textures, texture-file checks and video writing, on a small scene of our own:
// a sign box (texture copied from models/textures) under a camera on a slide joint.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <sys/stat.h>
#include <unistd.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "sim/egl_context.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/sign_textures.hpp"
#include "sim/texture_files.hpp"
#include "sim/video_writer.hpp"

namespace andp::sim {
namespace {

// Before the first EGL call: Mesa's surfaceless platform on a CPU machine; one llvmpipe thread is as fast at
// 64x64 and leaves the other core to the parallel test runner.
const bool kEnvSet = [] {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);
  return true;
}();

bool file_exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

// A fresh folder under the test temp dir, removed with everything in it at destruction.
struct TempDir {
  std::string path;
  TempDir() {
    std::string tmpl = ::testing::TempDir() + "andp_render_XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + tmpl);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

void copy_file(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + from);
  std::ofstream out(to, std::ios::binary);
  out << in.rdbuf();
}

// The sign (0.2 m square, thin axis z) exactly fills the camera's 45 deg view from 0.2464 m above its centre:
// 0.1 / tan(22.5 deg) = 0.2414 m to the top face at z = 0.005.
std::string scene_xml(const std::string& texture_file, int offsize) {
  const std::string off = std::to_string(offsize);
  return R"(<mujoco model="render_test">
  <option gravity="0 0 0"/>
  <visual><global offwidth=")" +
         off + R"(" offheight=")" + off + R"("/></visual>
  <asset>
    <texture name="sign" type="2d" file=")" +
         texture_file + R"("/>
    <material name="sign" texture="sign"/>
  </asset>
  <worldbody>
    <light pos="0 0 1" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="sign" type="box" size="0.1 0.1 0.005" material="sign"/>
    <body name="rig" pos="0 0 0.2464">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.001" mass="0.1" contype="0" conaffinity="0" group="3"/>
      <camera name="top" xyaxes="1 0 0 0 1 0" fovy="45"/>
    </body>
  </worldbody>
</mujoco>
)";
}

// A loaded scene with one sign; owns the model, data and temp dir.
struct Scene {
  TempDir tmp;
  std::string dir = tmp.path;
  mjModel* m = nullptr;
  mjData* d = nullptr;

  explicit Scene(const std::string& kind, int offsize = 640) {
    copy_file(std::string(ANDP_SOURCE_DIR) + "/models/textures/sign_" + kind + ".png", dir + "/sign.png");
    const std::string xml = dir + "/scene.xml";
    std::ofstream(xml) << scene_xml("sign.png", offsize);
    check_texture_files(xml);
    char err[1000] = "";
    m = mj_loadXML(xml.c_str(), nullptr, err, sizeof(err));
    if (m == nullptr) throw std::runtime_error("mj_loadXML " + xml + ": " + err);
    d = mj_makeData(m);
    mj_forward(m, d);
  }
  ~Scene() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  int camera() const { return mj_name2id(m, mjOBJ_CAMERA, "top"); }
};

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::mean(diff)[0];
}

// Pearson correlation of two equal-size grey images.
double correlation(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat r;
  cv::matchTemplate(a, b, r, cv::TM_CCOEFF_NORMED);
  return r.at<float>(0, 0);
}

// Without any EGL vendor library the error says what to install and set. Runs in a re-executed child
// ("threadsafe" death test) so that no EGL display of this process was initialised before.
TEST(EglContext, MissingEglGivesActionableError) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/egl_vendor.json", 1);
        try {
          EglContext ctx;
        } catch (const std::runtime_error& e) {
          std::cerr << e.what() << std::endl;
          std::exit(3);
        }
        std::exit(0);
      },
      ::testing::ExitedWithCode(3), "libegl1 libegl-mesa0 libgl1-mesa-dri.*EGL_PLATFORM=surfaceless");
}

TEST(EglContext, ReportsTheRendererAndIsCurrent) {
  EglContext ctx;
  EXPECT_TRUE(ctx.is_current());
  EXPECT_FALSE(ctx.platform().empty());
  EXPECT_NE(ctx.gl_version(), "?");
  std::cout << ctx.platform() << ": " << ctx.gl_renderer() << ", GL " << ctx.gl_version() << "\n";
}

TEST(OffscreenRenderer, ImagesHaveTheRequestedSizeAndType) {
  Scene s("sine");
  OffscreenRenderer r(s.m, 96, 64);
  cv::Mat grey, rgb;
  r.render_grey(s.d, s.camera(), grey);
  EXPECT_EQ(grey.cols, 96);
  EXPECT_EQ(grey.rows, 64);
  EXPECT_EQ(grey.type(), CV_8UC1);
  r.render_rgb(s.d, s.camera(), rgb);
  EXPECT_EQ(rgb.cols, 96);
  EXPECT_EQ(rgb.rows, 64);
  EXPECT_EQ(rgb.type(), CV_8UC3);
  EXPECT_GT(r.last_render_ms(), 0.0);
  // The sign (light background, dark ink) is in view, not a blank frame.
  double lo = 0, hi = 0;
  cv::minMaxLoc(grey, &lo, &hi);
  EXPECT_LT(lo, 80);
  EXPECT_GT(hi, 150);
}

TEST(OffscreenRenderer, GreyIsTheWeightedSumOfTheColourImage) {
  Scene s("curve");
  OffscreenRenderer r(s.m, 64, 64);
  cv::Mat grey, bgr, expected;
  r.render_grey(s.d, s.camera(), grey);
  r.render_rgb(s.d, s.camera(), bgr);
  cv::cvtColor(bgr, expected, cv::COLOR_BGR2GRAY);  // 0.299 R + 0.587 G + 0.114 B
  EXPECT_LE(cv::norm(grey, expected, cv::NORM_INF), 1.0);
}

TEST(OffscreenRenderer, SameStateGivesIdenticalImagesWithoutReallocation) {
  Scene s("line");
  OffscreenRenderer r(s.m, 64, 64);
  cv::Mat a, b;
  r.render_grey(s.d, s.camera(), a);
  r.render_grey(s.d, s.camera(), b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  const unsigned char* data = a.data;
  r.render_grey(s.d, s.camera(), a);  // same size: the output buffer is reused
  EXPECT_EQ(a.data, data);
}

TEST(OffscreenRenderer, SignAppearsUprightAndUnmirrored) {
  // With camera xyaxes "1 0 0 0 1 0" over the box, image right = box +x and image up = box +y, and the
  // texture's top row is at +y: the render is the texture itself (up to lighting).
  for (const auto& kind : sign_kinds()) {
    Scene s(kind);
    OffscreenRenderer r(s.m, 64, 64);
    cv::Mat img, tex, flipped;
    r.render_grey(s.d, s.camera(), img);
    cv::resize(cv::imread(std::string(ANDP_SOURCE_DIR) + "/models/textures/sign_" + kind + ".png",
                          cv::IMREAD_GRAYSCALE),
               tex, img.size(), 0, 0, cv::INTER_AREA);
    cv::flip(tex, flipped, 1);
    const double same = correlation(img, tex), mirrored = correlation(img, flipped);
    std::cout << kind << ": correlation with texture " << same << ", with mirrored texture " << mirrored
              << "\n";
    EXPECT_GT(same, 0.9) << kind;
    EXPECT_GT(same, mirrored + 0.2) << kind;
  }
}

// Measured at 64x64: sine/line 33.8, sine/curve 45.1, line/curve 30.7 grey levels, while two renders of one
// state differ by exactly 0 (test above). 20 leaves a 1.5x margin below the closest pair and is far above any
// rasterisation jitter (a few levels on stroke edges).
TEST(OffscreenRenderer, TheThreeSignsGiveClearlyDifferentImages) {
  std::vector<cv::Mat> images;
  for (const auto& kind : sign_kinds()) {
    Scene s(kind);
    OffscreenRenderer r(s.m, 64, 64);
    images.emplace_back();
    r.render_grey(s.d, s.camera(), images.back());
  }
  for (size_t i = 0; i < images.size(); ++i) {
    for (size_t j = i + 1; j < images.size(); ++j) {
      const double mad = mean_abs_diff(images[i], images[j]);
      std::cout << sign_kinds()[i] << " vs " << sign_kinds()[j] << ": mean abs diff " << mad
                << " grey levels\n";
      EXPECT_GT(mad, 20.0) << sign_kinds()[i] << " vs " << sign_kinds()[j];
    }
  }
}

TEST(OffscreenRenderer, MovingTheCameraChangesTheImage) {
  Scene s("sine");
  OffscreenRenderer r(s.m, 64, 64);
  cv::Mat before, after;
  r.render_grey(s.d, s.camera(), before);
  s.d->qpos[mj_name2id(s.m, mjOBJ_JOINT, "slide")] = 0.04;
  mj_forward(s.m, s.d);
  r.render_grey(s.d, s.camera(), after);
  // 4 cm is 13 pixels at 64x64: the stroke shifts and the dark background enters the view (measured 85).
  const double mad = mean_abs_diff(before, after);
  std::cout << "camera moved 4 cm: mean abs diff " << mad << " grey levels\n";
  EXPECT_GT(mad, 10.0);
}

TEST(OffscreenRenderer, FreeCameraFollowsItsSettings) {
  Scene s("sine");
  OffscreenRendererConfig cfg;
  cfg.free_camera.lookat[0] = cfg.free_camera.lookat[1] = cfg.free_camera.lookat[2] = 0.0;
  cfg.free_camera.distance = 0.5;
  cfg.free_camera.elevation = -60;
  OffscreenRenderer r(s.m, 160, 120, cfg);
  cv::Mat a, b;
  r.render_rgb(s.d, -1, a);
  EXPECT_GT(cv::mean(a)[1], 10.0);  // the lit sign is in view
  r.free_camera().azimuth += 90.0;
  r.render_rgb(s.d, -1, b);
  cv::Mat ga, gb;
  cv::cvtColor(a, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b, gb, cv::COLOR_BGR2GRAY);
  EXPECT_GT(mean_abs_diff(ga, gb), 5.0);
  // MuJoCo's whole-model view: centred on the model, so the lit sign is in the middle of the picture.
  r.set_free_camera(FreeCamera::whole_model(s.m));
  r.render_rgb(s.d, -1, a);
  EXPECT_GT(cv::mean(a(cv::Rect(60, 40, 40, 40)))[1], 60.0);
}

TEST(OffscreenRenderer, RejectsSizesBeyondTheOffscreenBufferAndBadCameras) {
  Scene s("line", 64);
  try {
    OffscreenRenderer r(s.m, 128, 64);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("offwidth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("64x64"), std::string::npos) << e.what();
  }
  EXPECT_THROW(OffscreenRenderer(s.m, 0, 64), std::runtime_error);
  OffscreenRenderer r(s.m, 64, 64);
  cv::Mat img;
  EXPECT_THROW(r.render_grey(s.d, 1, img), std::runtime_error);
  EXPECT_THROW(r.render_grey(s.d, -2, img), std::runtime_error);
  EXPECT_THROW(r.render_grey(nullptr, 0, img), std::runtime_error);
}

TEST(OffscreenRenderer, TwoRenderersInOneThreadKeepTheirOwnContexts) {
  Scene a("sine"), b("curve");
  OffscreenRenderer ra(a.m, 64, 64), rb(b.m, 64, 64);
  cv::Mat ia1, ib, ia2;
  ra.render_grey(a.d, a.camera(), ia1);
  rb.render_grey(b.d, b.camera(), ib);
  ra.render_grey(a.d, a.camera(), ia2);
  EXPECT_EQ(cv::norm(ia1, ia2, cv::NORM_INF), 0.0);
  EXPECT_GT(mean_abs_diff(ia1, ib), 20.0);
}

TEST(OffscreenRenderer, MovesToAnotherThreadAfterRelease) {
  Scene s("line");
  OffscreenRenderer r(s.m, 64, 64);
  cv::Mat here, there;
  r.render_grey(s.d, s.camera(), here);
  r.release_context();
  std::string error;
  std::thread worker([&] {
    try {
      r.render_grey(s.d, s.camera(), there);
      r.release_context();
    } catch (const std::exception& e) {
      error = e.what();
    }
  });
  worker.join();
  ASSERT_EQ(error, "");
  EXPECT_EQ(cv::norm(here, there, cv::NORM_INF), 0.0);
  r.render_grey(s.d, s.camera(), here);  // and back
  EXPECT_EQ(cv::norm(here, there, cv::NORM_INF), 0.0);
}

TEST(TextureFiles, MissingTextureErrorNamesTheFile) {
  const TempDir tmp;
  const std::string& dir = tmp.path;
  const std::string xml = dir + "/scene.xml";
  std::ofstream(xml) << scene_xml("no_such_sign.png", 64);
  try {
    check_texture_files(xml);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/no_such_sign.png"), std::string::npos) << e.what();
  }
  // MuJoCo itself refuses the model too (its message does not name the file, hence the check above).
  char err[1000] = "";
  mjModel* m = mj_loadXML(xml.c_str(), nullptr, err, sizeof(err));
  EXPECT_EQ(m, nullptr);
  if (m) mj_deleteModel(m);
}

TEST(TextureFiles, ResolvesThroughTexturedirAndIncludes) {
  const TempDir tmp;
  const std::string& dir = tmp.path;
  ::mkdir((dir + "/tex").c_str(), 0755);
  std::ofstream(dir + "/tex/a.png") << "x";
  std::ofstream(dir + "/assets.xml") << R"(<mujoco><asset>
    <!-- <texture file="commented_out.png"/> -->
    <texture name='a' type='2d' file='a.png'/>
    <texture name="b" type="skybox" builtin="gradient" width="8" height="8"/>
  </asset></mujoco>)";
  std::ofstream(dir + "/main.xml")
      << R"(<mujoco><compiler texturedir="tex"/><include file="assets.xml"/></mujoco>)";
  const auto refs = referenced_texture_files(dir + "/main.xml");
  ASSERT_EQ(refs.size(), 1u);
  EXPECT_EQ(refs[0].path, dir + "/tex/a.png");
  EXPECT_EQ(refs[0].xml_file, dir + "/assets.xml");
  EXPECT_NO_THROW(check_texture_files(dir + "/main.xml"));
  EXPECT_THROW(check_texture_files(dir + "/missing.xml"), std::runtime_error);
}

TEST(SignTextures, KindsDrawAndUnknownKindsFail) {
  ASSERT_EQ(sign_kinds().size(), 3u);
  const cv::Mat sine = draw_sign("sine", 64);
  EXPECT_EQ(sine.size(), cv::Size(64, 64));
  EXPECT_EQ(sine.type(), CV_8UC1);
  double lo = 0, hi = 0;
  cv::minMaxLoc(sine, &lo, &hi);
  EXPECT_LT(lo, 40);
  EXPECT_GT(hi, 220);
  try {
    draw_sign("spiral", 64);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("spiral"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("sine, line, curve"), std::string::npos) << e.what();
  }
  EXPECT_THROW(draw_sign("line", 8), std::runtime_error);
}

TEST(SignTextures, CommittedTexturesMatchTheGenerator) {
  // models/textures/*.png are generated files: they must be what make_sign_textures draws now.
  for (const auto& kind : sign_kinds()) {
    const std::string path = std::string(ANDP_SOURCE_DIR) + "/models/textures/sign_" + kind + ".png";
    const cv::Mat file = cv::imread(path, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(file.empty()) << path;
    EXPECT_EQ(file.type(), CV_8UC1) << path;
    EXPECT_EQ(cv::norm(file, draw_sign(kind, file.cols), cv::NORM_INF), 0.0)
        << path << ": rerun make_sign_textures";
  }
}

TEST(SignTextures, WriteErrorNamesThePath) {
  const TempDir tmp;
  const std::string& dir = tmp.path;
  write_sign_texture("curve", dir + "/c.png", 128);
  EXPECT_EQ(cv::imread(dir + "/c.png", cv::IMREAD_UNCHANGED).size(), cv::Size(128, 128));
  EXPECT_FALSE(file_exists(dir + "/c.png.tmp.png"));
  try {
    write_sign_texture("curve", dir + "/no_dir/c.png", 128);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/no_dir/c.png"), std::string::npos) << e.what();
  }
}

cv::Mat test_frame(int i) {
  cv::Mat f(120, 160, CV_8UC3, cv::Scalar(30, 60, 90));
  cv::circle(f, cv::Point(20 + 8 * i, 60), 12, cv::Scalar(240, 240, 240), -1);
  return f;
}

TEST(VideoWriter, WritesAReadableVideoAndRenamesOnClose) {
  const TempDir tmp;
  const std::string& dir = tmp.path;
  VideoWriter w(dir + "/run.mp4", 160, 120);
  for (int i = 0; i < 12; ++i) w.write(test_frame(i));
  EXPECT_FALSE(file_exists(w.path())) << "the final name appears only on close";
  w.close();
  std::cout << "video " << w.path() << " (" << w.fourcc() << ")\n";
  ASSERT_TRUE(file_exists(w.path()));
  cv::VideoCapture cap(w.path());
  ASSERT_TRUE(cap.isOpened()) << w.path();
  int frames = 0;
  cv::Mat f;
  while (cap.read(f)) {
    EXPECT_EQ(f.size(), cv::Size(160, 120));
    ++frames;
  }
  EXPECT_EQ(frames, 12);
  // Debian 12's OpenCV encodes H.264 through FFmpeg's libx264: the file must be H.264, not MPEG-4 part 2.
  EXPECT_EQ(w.fourcc(), "avc1");
  const int code = static_cast<int>(cap.get(cv::CAP_PROP_FOURCC));
  const std::string tag{static_cast<char>(code & 0xff), static_cast<char>((code >> 8) & 0xff),
                        static_cast<char>((code >> 16) & 0xff), static_cast<char>((code >> 24) & 0xff)};
  EXPECT_TRUE(tag == "avc1" || tag == "h264" || tag == "H264") << "stream fourcc '" << tag << "'";
  // An odd frame size cannot be H.264 in 4:2:0: MPEG-4 part 2 then.
  VideoWriter odd(dir + "/odd.mp4", 161, 121);
  EXPECT_EQ(odd.fourcc(), "mp4v");
}

TEST(VideoWriter, GreyFramesAviAndErrors) {
  const TempDir tmp;
  const std::string& dir = tmp.path;
  {
    VideoWriter w(dir + "/grey.avi", 64, 64, {10.0, true});
    EXPECT_EQ(w.fourcc(), "MJPG");
    cv::Mat g(64, 64, CV_8UC1, cv::Scalar(128));
    for (int i = 0; i < 3; ++i) w.write(g);
    try {
      w.write(cv::Mat(32, 64, CV_8UC3));
      FAIL() << "expected an error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(dir + "/grey.avi"), std::string::npos) << e.what();
    }
    w.close();
  }
  cv::VideoCapture cap(dir + "/grey.avi");
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), 3);
  {
    // Never closed (e.g. an exception): nothing replaces the good file.
    VideoWriter w(dir + "/grey.avi", 64, 64);
    w.write(cv::Mat(64, 64, CV_8UC3, cv::Scalar(0, 0, 0)));
  }
  cv::VideoCapture again(dir + "/grey.avi");
  EXPECT_EQ(static_cast<int>(again.get(cv::CAP_PROP_FRAME_COUNT)), 3);
  EXPECT_THROW(VideoWriter(dir + "/no_dir/x.mp4", 64, 64), std::runtime_error);
  VideoWriter other(dir + "/clip.mkv", 64, 64);  // not MP4: Motion-JPEG AVI under the .avi name
  EXPECT_EQ(other.path(), dir + "/clip.avi");
  VideoWriter empty(dir + "/empty.mp4", 64, 64);
  EXPECT_THROW(empty.close(), std::runtime_error);
  EXPECT_FALSE(file_exists(dir + "/empty.mp4"));
}

}  // namespace
}  // namespace andp::sim
