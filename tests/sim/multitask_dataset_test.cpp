// The multi-task data set recorder (src/tools/multitask_dataset) and its reader
// (andp::load_multitask_dataset) on a reduced run: 3 demos x 60 steps, recorded once per test binary.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "andp/data/image_dataset.hpp"
#include "sim/demonstrators.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/panda_sim.hpp"
#include "sim/sign_board.hpp"
#include "sim_test_support.hpp"
#include "tools/multitask_dataset.hpp"

namespace andp::sim {
namespace {

namespace fs = std::filesystem;

const bool kEnvSet = [] {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);
  return true;
}();

constexpr int kSteps = 60;

tools::MultitaskRecorderConfig reduced_config(std::uint64_t seed) {
  tools::MultitaskRecorderConfig cfg;
  cfg.scene = test::model_path("multitask_scene.xml");
  cfg.steps = kSteps;
  cfg.seed = seed;
  cfg.start_jitter = 0.02;  // so the seed matters
  return cfg;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The 8-bit image of data set column m.
cv::Mat image_of(const MultitaskDataset& ds, long m) {
  const andp::GreyImage v = ds.images.image(static_cast<int>(m));
  return cv::Mat(v.height, v.width, CV_8UC1, const_cast<std::uint8_t*>(v.data), v.stride).clone();
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  return cv::mean(d)[0];
}

class MultitaskDatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!test::textures_present()) return;
    tmp_ = std::make_unique<test::TempDir>();
    try {
      summary_ = tools::record_multitask_dataset((tmp_->path / "a").string(), reduced_config(7));
    } catch (const std::exception& e) {
      if (std::string(e.what()).find("EGL") != std::string::npos) {
        egl_error_ = e.what();
        return;
      }
      throw;
    }
    ds_ = std::make_unique<MultitaskDataset>(load_multitask_dataset((tmp_->path / "a").string()));
  }
  static void TearDownTestSuite() {
    ds_.reset();
    tmp_.reset();
  }
  void SetUp() override {
    if (!test::textures_present()) GTEST_SKIP() << "sign textures not present";
    if (!egl_error_.empty()) GTEST_SKIP() << egl_error_;
    ASSERT_TRUE(ds_);
  }

  static std::unique_ptr<test::TempDir> tmp_;
  static std::unique_ptr<MultitaskDataset> ds_;
  static tools::MultitaskRecordSummary summary_;
  static std::string egl_error_;
};
std::unique_ptr<test::TempDir> MultitaskDatasetTest::tmp_;
std::unique_ptr<MultitaskDataset> MultitaskDatasetTest::ds_;
tools::MultitaskRecordSummary MultitaskDatasetTest::summary_;
std::string MultitaskDatasetTest::egl_error_;

TEST_F(MultitaskDatasetTest, HasTheRecordedDimensionsAndTasks) {
  const MultitaskDataset& ds = *ds_;
  ASSERT_EQ(ds.demos.demos.size(), 3u);
  EXPECT_EQ(ds.task_names, (std::vector<std::string>{"sine", "line", "curve"}));
  EXPECT_EQ(ds.demos.state_names, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(ds.images.width, 64);
  EXPECT_EQ(ds.images.height, 64);
  EXPECT_EQ(ds.images.grey.size(), 64u * 64u * 3u * kSteps);
  EXPECT_EQ(ds.images.count, 3 * kSteps);
  EXPECT_EQ(summary_.samples, 3 * kSteps);
  EXPECT_GT(summary_.bytes, 0u);
  for (int i = 0; i < 3; ++i) {
    const auto& demo = ds.demos.demos[static_cast<size_t>(i)];
    EXPECT_EQ(demo.id, i + 1);
    ASSERT_EQ(demo.samples(), kSteps);
    for (int k = 0; k < kSteps; ++k) {
      EXPECT_NEAR(demo.t[k], 0.01 * k, 1e-9);
      EXPECT_EQ(demo.images[static_cast<size_t>(k)], tools::image_relative_path(i + 1, k));
    }
    EXPECT_TRUE(fs::exists(fs::path(ds.dir) / "images" / std::to_string(i + 1) / "0059.png"));
  }
  const Scene scene(test::model_path("multitask_scene.xml"));
  EXPECT_EQ(ds.joint_states.state_dim(), scene.model()->nq);  // the full qpos
  EXPECT_EQ(ds.info["qpos_names"].size(), static_cast<size_t>(scene.model()->nq));
  EXPECT_EQ(ds.info["seed"].get<int>(), 7);
  EXPECT_FALSE(ds.info["run_info"]["git_revision"].get<std::string>().empty());
  EXPECT_FALSE(fs::exists(tmp_->path / "a.tmp"));
}

// Sample k's image is the rendering of sample k's state: re-render every stored qpos and compare exactly;
// the stored TCP position is the forward kinematics of that qpos and the position an independent run of the
// same demonstrator (the controller's own log) reports at step k.
TEST_F(MultitaskDatasetTest, ImageAndStateOfASampleBelongToTheSameInstant) {
  const MultitaskDataset& ds = *ds_;
  Scene scene(test::model_path("multitask_scene.xml"));
  SignBoard board(scene);
  OffscreenRenderer renderer(scene.model(), 64, 64);
  const int cam = scene.camera_id("hand_cam");
  const int tcp = scene.site_id("tcp");
  mjModel* m = scene.model();
  mjData* d = scene.data();
  long col = 0;
  int later_differs = 0;
  cv::Mat img;
  for (int i = 0; i < 3; ++i) {
    const auto& demo = ds.demos.demos[static_cast<size_t>(i)];
    const auto& q = ds.joint_states.demos[static_cast<size_t>(i)].x;
    board.set_sign(ds.task_names[static_cast<size_t>(i)] == "sine"   ? 0
                   : ds.task_names[static_cast<size_t>(i)] == "line" ? 1
                                                                     : 2);
    for (int k = 0; k < demo.samples(); ++k, ++col) {
      mj_resetData(m, d);
      for (int j = 0; j < m->nq; ++j) d->qpos[j] = q(j, k);
      mj_forward(m, d);
      for (int a = 0; a < 3; ++a)
        ASSERT_NEAR(d->site_xpos[3 * tcp + a], demo.x(a, k), 1e-12) << i << " " << k;
      renderer.render_grey(d, cam, img);
      ASSERT_EQ(cv::norm(img, image_of(ds, col), cv::NORM_INF), 0.0) << "demo " << i + 1 << " step " << k;
      if (k + 1 < demo.samples() && cv::norm(img, image_of(ds, col + 1), cv::NORM_INF) > 0) ++later_differs;
    }
  }
  // The check can tell a one-step shift: most next-step images differ from this step's rendering.
  EXPECT_GT(later_differs, 3 * (kSteps - 1) / 2);

  // An independent run of each demonstrator from the recorded start pose reproduces the positions exactly.
  PandaSim sim(scene);
  for (int i = 0; i < 3; ++i) {
    DemonstratorConfig dc;
    dc.steps = kSteps;
    const auto start = ds.info["demos"][i]["start_pose"].get<std::vector<double>>();
    ASSERT_EQ(start.size(), 7u);
    for (int j = 0; j < 7; ++j) dc.start_pose[static_cast<size_t>(j)] = start[static_cast<size_t>(j)];
    const auto run = run_demonstration(sim, motion_from_name(ds.task_names[static_cast<size_t>(i)]), dc);
    EXPECT_EQ((run.position - ds.demos.demos[static_cast<size_t>(i)].x).cwiseAbs().maxCoeff(), 0.0) << i;
  }
}

TEST_F(MultitaskDatasetTest, TheThreeSignsFirstImagesClearlyDiffer) {
  const cv::Mat a = image_of(*ds_, 0), b = image_of(*ds_, kSteps), c = image_of(*ds_, 2 * kSteps);
  EXPECT_GT(mean_abs_diff(a, b), 10.0);
  EXPECT_GT(mean_abs_diff(a, c), 10.0);
  EXPECT_GT(mean_abs_diff(b, c), 10.0);
  ASSERT_EQ(summary_.first_image_mean_abs_diff.size(), 3u);
  EXPECT_NEAR(summary_.first_image_mean_abs_diff[0], mean_abs_diff(a, b), 1e-9);
  // Not blank frames: the sign's texture is in view.
  double lo, hi;
  cv::minMaxLoc(a, &lo, &hi);
  EXPECT_GT(hi - lo, 50);
}

TEST_F(MultitaskDatasetTest, SameSeedIsBitIdenticalOtherSeedIsNot) {
  const fs::path a = tmp_->path / "a", b = tmp_->path / "b", c = tmp_->path / "c";
  tools::record_multitask_dataset(b.string(), reduced_config(7));
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file() || e.path().filename() == "dataset.json") continue;  // json holds wall times
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    ASSERT_EQ(read_bytes(e.path()), read_bytes(b / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 2 + 3 * kSteps);
  auto cfg = reduced_config(8);
  cfg.steps = 5;
  tools::record_multitask_dataset(c.string(), cfg);
  EXPECT_NE(read_bytes(a / "joint_states.csv").substr(0, 300),
            read_bytes(c / "joint_states.csv").substr(0, 300));
}

TEST_F(MultitaskDatasetTest, AFailedRunLeavesTheExistingDataSetAndOtherFoldersAlone) {
  const fs::path good = tmp_->path / "good";
  auto cfg = reduced_config(3);
  cfg.steps = 3;
  tools::record_multitask_dataset(good.string(), cfg);
  const std::string before = read_bytes(good / "demos.csv");
  auto bad = cfg;
  bad.camera = "no_such_camera";
  EXPECT_THROW(tools::record_multitask_dataset(good.string(), bad), std::runtime_error);
  EXPECT_EQ(read_bytes(good / "demos.csv"), before);
  EXPECT_FALSE(fs::exists(tmp_->path / "good.tmp"));
  // Replacing a data set with a new one works (and leaves no .old behind).
  cfg.steps = 4;
  tools::record_multitask_dataset(good.string(), cfg);
  EXPECT_EQ(load_multitask_dataset(good.string()).demos.demos[0].samples(), 4);
  EXPECT_FALSE(fs::exists(tmp_->path / "good.old"));
  // A folder that is not a data set is never replaced.
  const fs::path other = tmp_->path / "other";
  fs::create_directories(other);
  std::ofstream(other / "notes.txt") << "keep me";
  try {
    tools::record_multitask_dataset(other.string(), cfg);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("refusing"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_bytes(other / "notes.txt"), "keep me");
  auto wrong = cfg;
  wrong.tasks = {"sine", "spiral"};
  EXPECT_THROW(tools::record_multitask_dataset((tmp_->path / "w").string(), wrong), std::invalid_argument);
  wrong = cfg;
  wrong.image_size = 1000;
  EXPECT_THROW(tools::record_multitask_dataset((tmp_->path / "w").string(), wrong), std::invalid_argument);
  EXPECT_FALSE(fs::exists(tmp_->path / "w"));
}

// Shards started side by side on a fresh clone: exactly one records, the other waits and finds its data set
// (two recorders in one folder broke both before the lock).
TEST_F(MultitaskDatasetTest, RecordOnceRecordsOnceForRecordersSideBySide) {
  const fs::path out = tmp_->path / "shared" / "multitask";
  auto cfg = reduced_config(3);
  cfg.steps = 20;
  int recorded[2] = {0, 0};
  std::string errors[2];
  auto worker = [&](int k) {
    try {
      recorded[k] = tools::record_multitask_dataset_once(out.string(), cfg) ? 1 : 0;
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
  };
  std::thread a(worker, 0), b(worker, 1);
  a.join();
  b.join();
  EXPECT_EQ(errors[0], "");
  EXPECT_EQ(errors[1], "");
  EXPECT_EQ(recorded[0] + recorded[1], 1);
  EXPECT_EQ(load_multitask_dataset(out.string()).demos.demos[0].samples(), 20);
  EXPECT_FALSE(tools::record_multitask_dataset_once(out.string(), cfg));  // there: nothing to do
}

// A data set recorded with other settings or by other code (another git revision) never stands in: it is
// recorded anew.
TEST_F(MultitaskDatasetTest, RecordOnceReplacesADataSetOfOtherSettingsOrOlderCode) {
  const fs::path out = tmp_->path / "stale" / "multitask";
  auto cfg = reduced_config(3);
  cfg.steps = 20;
  ASSERT_TRUE(tools::record_multitask_dataset_once(out.string(), cfg));
  auto longer = cfg;
  longer.steps = 25;
  EXPECT_TRUE(tools::record_multitask_dataset_once(out.string(), longer));
  EXPECT_EQ(load_multitask_dataset(out.string()).demos.demos[0].samples(), 25);
  EXPECT_FALSE(tools::record_multitask_dataset_once(out.string(), longer));
  // The same settings, recorded by another revision.
  nlohmann::json info;
  {
    std::ifstream in(out / "dataset.json");
    info = nlohmann::json::parse(in);
  }
  info["run_info"]["git_revision"] = "0000000";
  std::ofstream(out / "dataset.json") << info.dump(2);
  EXPECT_TRUE(tools::record_multitask_dataset_once(out.string(), longer));
  EXPECT_FALSE(tools::record_multitask_dataset_once(out.string(), longer));
}

}  // namespace
}  // namespace andp::sim
