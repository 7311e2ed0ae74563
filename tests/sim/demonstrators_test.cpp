// The scripted demonstrations and the run log.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/demonstrators.hpp"
#include "sim/run_log.hpp"
#include "sim_test_support.hpp"

namespace andp::sim {
namespace {

using test::model_path;

TEST(Demonstrators, VelocityScriptsMatchTheReferenceCode) {
  const Eigen::Vector3d g(0.55, 0.404, 0.52), p(0.5545, 0.0, 0.5211);
  const Eigen::Vector3d d = g - p;
  // curve: phase 1, phase 2 (steps 350..999), then 0
  EXPECT_TRUE(demo_velocity(DemoMotion::kCurve, 100, 1.0, p, g)
                  .isApprox(Eigen::Vector3d(2 * d.x(), 0.5 * d.y(), 0.1 * std::cos(kPi / 6))));
  EXPECT_TRUE(demo_velocity(DemoMotion::kCurve, 350, 3.5, p, g).isApprox(2 * d));
  EXPECT_TRUE(demo_velocity(DemoMotion::kCurve, 1000, 10.0, p, g).isZero());
  EXPECT_TRUE(demo_velocity(DemoMotion::kLine, 799, 7.99, p, g).isApprox(0.5 * d));
  EXPECT_TRUE(demo_velocity(DemoMotion::kLine, 800, 8.0, p, g).isApprox(2 * d));
  EXPECT_TRUE(demo_velocity(DemoMotion::kLine, 1299, 12.99, p, g).isZero());
  EXPECT_TRUE(demo_velocity(DemoMotion::kSine, 50, 0.5, p, g)
                  .isApprox(Eigen::Vector3d(0.5 * d.x(), 0.12, -0.3 * std::sin(kPi * 0.5))));
  EXPECT_TRUE(demo_velocity(DemoMotion::kSine, 349, 3.49, p, g)
                  .isApprox(Eigen::Vector3d(0.5 * d.x(), 0.12, -0.3 * std::sin(kPi * 3.49))));
  EXPECT_TRUE(demo_velocity(DemoMotion::kSine, 350, 3.5, p, g).isApprox(5 * d));
  EXPECT_EQ(motion_from_name("angle"), DemoMotion::kCurve);
  EXPECT_THROW(motion_from_name("zigzag"), std::runtime_error);
}

TEST(Demonstrators, EachMotionReachesTheGoalAndPairsSamplesWithTheSameInstant) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const DemonstratorConfig cfg;
  for (DemoMotion motion : {DemoMotion::kCurve, DemoMotion::kLine, DemoMotion::kSine}) {
    std::vector<double> cb_time;
    std::vector<Eigen::Vector3d> cb_pos;
    const int site = scene.site_id("tcp");
    const DemoRun demo = run_demonstration(sim, motion, cfg, [&](int k, const mjModel*, const mjData* d) {
      EXPECT_EQ(k, static_cast<int>(cb_time.size()));
      cb_time.push_back(d->time);
      cb_pos.emplace_back(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
    });
    ASSERT_EQ(demo.position.cols(), 1300);
    ASSERT_EQ(cb_time.size(), 1300u);
    // The callback (where the image is rendered) saw exactly the recorded state.
    for (int k = 0; k < 1300; k += 97) {
      EXPECT_NEAR(cb_time[k], demo.time[k], 1e-12);
      EXPECT_EQ(cb_pos[k], Eigen::Vector3d(demo.position.col(k)));
      EXPECT_NEAR(demo.time[k], 0.01 * k, 1e-9);
    }
    // Start pose, goal reached, velocities near zero at the end.
    EXPECT_LT((demo.position.col(0) - Eigen::Vector3d(0.5545, 0, 0.5211)).norm(), 1e-3)
        << motion_name(motion);
    EXPECT_LT((demo.position.col(1299) - cfg.goal).norm(), 5e-3) << motion_name(motion);
    EXPECT_LT(demo.measured_velocity.col(1299).norm(), 1e-3) << motion_name(motion);
    // The measured velocity follows the command (the servo has no lag): compare in the first second (later
    // the curve runs into the workspace boundary, where the arm cannot follow the script).
    double err = 0, ref = 0;
    for (int k = 20; k < 100; ++k) {
      err += (demo.measured_velocity.col(k) - demo.commanded_velocity.col(k)).squaredNorm();
      ref += demo.commanded_velocity.col(k).squaredNorm();
    }
    EXPECT_LT(std::sqrt(err / ref), 0.1) << motion_name(motion);
  }
}

TEST(Demonstrators, MotionsDiffer) {
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  const DemoRun line = run_demonstration(sim, DemoMotion::kLine);
  const DemoRun sine = run_demonstration(sim, DemoMotion::kSine);
  const DemoRun curve = run_demonstration(sim, DemoMotion::kCurve);
  // Mid-way the three paths are centimetres apart (sine dips in z, curve rises in z).
  EXPECT_GT((line.position.col(300) - sine.position.col(300)).norm(), 0.05);
  EXPECT_GT((line.position.col(300) - curve.position.col(300)).norm(), 0.05);
  EXPECT_GT((sine.position.col(300) - curve.position.col(300)).norm(), 0.05);
  // Deterministic: a second line run is identical.
  const DemoRun again = run_demonstration(sim, DemoMotion::kLine);
  EXPECT_EQ(line.position, again.position);
}

TEST(RunLog, WritesOneCsvRowPerStepWithTheSameInstant) {
  test::TempDir dir;
  Scene scene(model_path("panda.xml"));
  PandaSim sim(scene);
  RunLog log;
  for (int k = 0; k < 30; ++k) {
    sim.observe();
    const Eigen::Vector3d v(0.05, 0, 0);
    Vector6d cmd;
    cmd << v, 0, 0, 0;
    log.append(make_row(sim, cmd, k / 5));
    sim.control_step(cmd);
  }
  const std::string path = (dir.path / "run.csv").string();
  log.write_csv(path);
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, RunLog::header());
  int rows = 0;
  std::vector<double> last;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    last.clear();
    while (std::getline(ss, cell, ',')) last.push_back(std::stod(cell));
    ASSERT_EQ(last.size(), 28u) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 30);
  const RunLogRow& r = log.rows().back();
  EXPECT_NEAR(last[0], 0.29, 1e-9);
  EXPECT_NEAR(last[8], r.tcp_position.x(), 1e-9);
  EXPECT_NEAR(last[11], r.tcp_orientation.w(), 1e-9);
  EXPECT_NEAR(last[15], 0.05, 1e-12);
  EXPECT_NEAR(last[21], 0.05, 2e-3);  // achieved vx
  EXPECT_EQ(last[27], 5);
  // Unwritable path: error names it, nothing left behind.
  const std::string blocker = dir.write("plain_file", "x");
  const std::string bad = blocker + "/run.csv";  // a folder that cannot exist
  try {
    log.write_csv(bad);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace andp::sim
