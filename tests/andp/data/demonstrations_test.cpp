#include "andp/data/demonstrations.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;
using andp::Demonstration;
using andp::DemoSet;
using andp::Mat;
using andp::Vec;
using andp::VelocityConfig;

class DemoFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("andp_demos_test_" + std::to_string(getpid()) + "_" + std::string(info->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    csv_ = (dir_ / "demos.csv").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  // Message of the std::runtime_error load_demo_csv throws for `text` (written to demos.csv).
  std::string load_error(const std::string& text) {
    const std::string path = write("demos.csv", text);
    try {
      andp::load_demo_csv(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return "";
  }
  fs::path dir_;
  std::string csv_;  // where load_error writes its text
};

uint64_t bits(double v) {
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

VelocityConfig raw_config() {
  VelocityConfig cfg;
  cfg.trim_motionless = false;
  cfg.zero_final_velocity = false;
  return cfg;
}

DemoSet single_demo(const Vec& t, const Mat& x) {
  DemoSet set;
  for (int r = 0; r < x.rows(); ++r) set.state_names.push_back("s" + std::to_string(r));
  set.source = "test";
  Demonstration d;
  d.id = 7;
  d.t = t;
  d.x = x;
  set.demos.push_back(d);
  return set;
}

// ---------------------------------------------------------------------------------------------------------
// Loading and saving

TEST_F(DemoFiles, LoadsCommentsBlankLinesCrlfImageColumnsAndSparseIds) {
  const std::string path = write("ok.csv",
                                 "\xEF\xBB\xBF# recorded by hand\r\n"
                                 "\r\n"
                                 "demo, t, x, image, y, image_depth\r\n"
                                 "5,0.0,1.5,a0.png,-2,d0.png\r\n"
                                 "# comment between rows\n"
                                 "5,0.25,+1.75,a1.png,-2.5e0,d1.png\n"
                                 "2,1.0,3,b0.png,4,e0.png\n"
                                 "2,2.0,5,b1.png,6,e1.png\n"
                                 "2,2.5,7,b2.png,8,e2.png\n");
  const DemoSet set = andp::load_demo_csv(path);
  EXPECT_EQ(set.source, path);
  ASSERT_EQ(set.state_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_TRUE(set.has_image_column);
  EXPECT_EQ(set.extra_image_names, std::vector<std::string>{"image_depth"});
  ASSERT_EQ(set.demos.size(), 2u);
  EXPECT_EQ(set.state_dim(), 2);
  EXPECT_EQ(set.total_samples(), 5);
  const Demonstration& a = set.demos[0];
  EXPECT_EQ(a.id, 5);
  ASSERT_EQ(a.samples(), 2);
  EXPECT_EQ(a.t[1], 0.25);
  EXPECT_EQ(a.x(0, 1), 1.75);
  EXPECT_EQ(a.x(1, 1), -2.5);
  EXPECT_EQ(a.images, (std::vector<std::string>{"a0.png", "a1.png"}));
  ASSERT_EQ(a.extra_images.size(), 1u);
  EXPECT_EQ(a.extra_images[0], (std::vector<std::string>{"d0.png", "d1.png"}));
  const Demonstration& b = set.demos[1];
  EXPECT_EQ(b.id, 2);
  EXPECT_EQ(b.x.rows(), 2);
  EXPECT_EQ(b.x.cols(), 3);
  EXPECT_EQ(b.x(1, 2), 8.0);
  EXPECT_EQ(b.images[2], "b2.png");
  EXPECT_EQ(b.xdot.size(), 0);
}

TEST_F(DemoFiles, SaveLoadRoundTripIsBitwiseExact) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-300, 300);
  DemoSet set;
  set.state_names = {"px", "py", "gripper"};
  set.has_image_column = true;
  set.extra_image_names = {"image_wrist"};
  const double specials[] = {0.1, 1.0 / 3.0, -0.0, 5e-324, 1.7976931348623157e308, -2.2250738585072014e-308};
  int special = 0;
  for (int id : {3, -1, 10}) {
    Demonstration d;
    d.id = id;
    const int T = 40;
    d.t.resize(T);
    d.x.resize(3, T);
    double time = 0.1 * id;
    for (int j = 0; j < T; ++j) {
      time += 0.01 * (1.0 + std::abs(mant(rng)));
      d.t[j] = time;
      for (int r = 0; r < 3; ++r) d.x(r, j) = mant(rng) * std::pow(10.0, expo(rng));
      d.images.push_back("img/" + std::to_string(id) + "_" + std::to_string(j) + ".png");
    }
    for (int r = 0; r < 3; ++r) d.x(r, r) = specials[special++ % 6];
    d.extra_images.push_back(d.images);
    set.demos.push_back(d);
  }
  const std::string path = (dir_ / "sub" / "round.csv").string();
  andp::save_demo_csv(path, set);
  const DemoSet back = andp::load_demo_csv(path);
  EXPECT_EQ(back.state_names, set.state_names);
  EXPECT_EQ(back.extra_image_names, set.extra_image_names);
  EXPECT_TRUE(back.has_image_column);
  ASSERT_EQ(back.demos.size(), set.demos.size());
  for (size_t k = 0; k < set.demos.size(); ++k) {
    const auto& a = set.demos[k];
    const auto& b = back.demos[k];
    EXPECT_EQ(a.id, b.id);
    ASSERT_EQ(b.samples(), a.samples());
    ASSERT_EQ(b.x.rows(), 3);
    for (int j = 0; j < a.samples(); ++j) {
      ASSERT_EQ(bits(a.t[j]), bits(b.t[j])) << "t, demo " << a.id << " sample " << j;
      for (int r = 0; r < 3; ++r) ASSERT_EQ(bits(a.x(r, j)), bits(b.x(r, j))) << "demo " << a.id << " " << j;
    }
    EXPECT_EQ(a.images, b.images);
    EXPECT_EQ(a.extra_images, b.extra_images);
  }
  // No temporary left behind by the atomic write.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST_F(DemoFiles, SaveRefusesInconsistentOrUnwritableSets) {
  DemoSet set = single_demo(Vec::LinSpaced(3, 0.0, 1.0), Mat::Zero(2, 3));
  const std::string path = (dir_ / "bad.csv").string();
  auto save_error = [&](const DemoSet& s) {
    try {
      andp::save_demo_csv(path, s);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  DemoSet wrong_rows = set;
  wrong_rows.demos[0].x = Mat::Zero(3, 3);
  EXPECT_NE(save_error(wrong_rows).find("demo 7: x is 3 x 3, expected 2 x 3"), std::string::npos);
  DemoSet nan = set;
  nan.demos[0].x(0, 1) = std::nan("");
  EXPECT_NE(save_error(nan).find("non-finite"), std::string::npos);
  DemoSet time = set;
  time.demos[0].t[2] = 0.5;
  EXPECT_NE(save_error(time).find("not strictly increasing at sample 2"), std::string::npos);
  DemoSet name = set;
  name.state_names[1] = "image_x";
  EXPECT_NE(save_error(name).find("reserved"), std::string::npos);
  DemoSet dup = set;
  dup.demos.push_back(dup.demos[0]);
  EXPECT_NE(save_error(dup).find("id used by more than one demo"), std::string::npos);
  DemoSet comma = set;
  comma.has_image_column = true;
  comma.demos[0].images = {"a.png", "b,c.png", "d.png"};
  EXPECT_NE(save_error(comma).find("'b,c.png'"), std::string::npos);
  DemoSet missing = set;
  missing.has_image_column = true;
  EXPECT_NE(save_error(missing).find("0 image entries, expected 3"), std::string::npos);
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(DemoFiles, MissingUnreadableAndEmptyFiles) {
  const std::string missing = (dir_ / "nope.csv").string();
  try {
    andp::load_demo_csv(missing);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot open: no such file");
  }
  try {
    andp::load_demo_csv(dir_.string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), dir_.string() + ": cannot read: is a folder, not a regular file");
  }
  const std::string path = csv_;
  EXPECT_EQ(load_error(""), path + ": empty file");
  EXPECT_EQ(load_error(" \n\r\n"), path + ": empty file");
  EXPECT_EQ(load_error("# only\n# comments\n"), path + ": missing header: the file holds only comments");
}

TEST_F(DemoFiles, HeaderErrorsNameFileAndLine) {
  const std::string p = csv_;
  EXPECT_EQ(load_error("# c\n1,0.0,1\n1,0.1,2\n"),
            p + ":2: missing header: first line is data; expected a header 'demo,t,<state names...>'");
  EXPECT_EQ(load_error("time,demo,x\n"),
            p + ":1: wrong header 'time,demo,x': the first two columns must be named 'demo' and 't'");
  EXPECT_NE(load_error("Demo,t,x\n").find(p + ":1: wrong header"), std::string::npos);
  EXPECT_EQ(load_error("demo,t,x,y,x\n"), p + ":1: wrong header: column name 'x' appears twice");
  EXPECT_EQ(load_error("demo,t,x,t\n"), p + ":1: wrong header: column name 't' appears twice");
  EXPECT_EQ(load_error("demo,t,x,,y\n"), p + ":1: wrong header: column 4 has no name");
  EXPECT_EQ(load_error("demo,t\n"), p + ":1: wrong header: no state columns after 'demo,t'");
  EXPECT_EQ(load_error("demo,t,image\n"), p + ":1: wrong header: no state columns after 'demo,t'");
  EXPECT_EQ(load_error("demo,t,x\n# nothing\n"), p + ":2: no data rows after the header");
}

// The format has no quoting: what save_demo_csv could not write back is refused on load (found by fuzzing:
// fuzz/corpus/demo_csv/regress_fuzz_name_with_cr.csv, a carriage return inside a column name).
TEST_F(DemoFiles, QuotesAndCarriageReturnsInsideFieldsAreRefused) {
  const std::string p = csv_;
  const std::string why = "contains a double quote or carriage return (the format has no quoting)";
  EXPECT_EQ(load_error("demo,t,x\ry\n1,0,0\n1,1,1\n"), p + ":1: wrong header: column name 'x\ry' " + why);
  EXPECT_EQ(load_error("demo,t,\"x\"\n1,0,0\n1,1,1\n"), p + ":1: wrong header: column name '\"x\"' " + why);
  EXPECT_EQ(load_error("demo,t,x,image\n1,0,0,a.png\n1,1,1,b\"c.png\n"),
            p + ":3: field 4 ('image'): 'b\"c.png' " + why);
  EXPECT_EQ(load_error("demo,t,x,image_w\n1,0,0,a\r.png\n1,1,1,b.png\n"),
            p + ":2: field 4 ('image_w'): 'a\r.png' " + why);
  // A line may still end in \r\n, and the same text parses from memory under the name it is given.
  const DemoSet set = andp::parse_demo_csv("demo,t,x,image\r\n1,0,0,a.png\r\n1,1,1,b.png\r\n", "memory.csv");
  EXPECT_EQ(set.source, "memory.csv");
  EXPECT_EQ(set.demos.at(0).images, (std::vector<std::string>{"a.png", "b.png"}));
  EXPECT_NO_THROW(andp::validate_demo_set(set));
}

TEST_F(DemoFiles, RowErrorsNameFileLineFieldAndProblem) {
  const std::string p = csv_;
  const std::string head = "# two states\ndemo,t,x,y\n1,0.0,1,2\n";  // data starts at line 3
  EXPECT_EQ(load_error(head + "1,0.1,1\n"), p + ":4: expected 4 columns, found 3");
  EXPECT_EQ(load_error(head + "1,0.1,1,2,\n"), p + ":4: expected 4 columns, found 5");
  EXPECT_EQ(load_error(head + "1,0.1,abc,2\n"), p + ":4: field 3 ('x'): 'abc' is not a number");
  EXPECT_EQ(load_error(head + "1,0.1,1,2.0.0\n"), p + ":4: field 4 ('y'): '2.0.0' is not a number");
  EXPECT_EQ(load_error(head + "1,0.1,1,2 3\n"), p + ":4: field 4 ('y'): '2 3' is not a number");
  EXPECT_EQ(load_error(head + "1,0.1,,2\n"), p + ":4: field 3 ('x'): empty field");
  EXPECT_EQ(load_error(head + "1,0.1,nan,2\n"), p + ":4: field 3 ('x'): 'nan' is not finite (NaN/Inf)");
  EXPECT_EQ(load_error(head + "1,0.1,1,-inf\n"), p + ":4: field 4 ('y'): '-inf' is not finite (NaN/Inf)");
  EXPECT_EQ(load_error(head + "1,inf,1,2\n"), p + ":4: field 2 ('t'): 'inf' is not finite (NaN/Inf)");
  EXPECT_EQ(load_error(head + "1,0.1,1e999,2\n"), p + ":4: field 3 ('x'): '1e999' is out of range");
  EXPECT_EQ(load_error(head + "1.5,0.1,1,2\n"), p + ":4: field 1 ('demo'): demo id '1.5' is not an integer");
  EXPECT_EQ(load_error(head + "x,0.1,1,2\n"), p + ":4: field 1 ('demo'): demo id 'x' is not an integer");
  EXPECT_EQ(load_error(head + "1,0.0,1,2\n"),
            p + ":4: time 0.0 is not greater than the previous time 0 of demo 1 (time must increase strictly "
                "within a demo)");
  EXPECT_NE(load_error(head + "1,0.5,1,2\n1,0.4,1,2\n").find(p + ":5: time 0.4 is not greater"),
            std::string::npos);
}

TEST_F(DemoFiles, DemoStructureErrors) {
  const std::string p = csv_;
  // Demo 3 in the middle has a single sample (line 5); the message points at its row.
  EXPECT_EQ(load_error("demo,t,x\n1,0,1\n1,1,2\n# c\n3,0,1\n4,0,1\n4,1,1\n"),
            p + ":5: demo 3 has 1 sample; at least 2 are needed");
  // Same for the last demo of the file.
  EXPECT_EQ(load_error("demo,t,x\n1,0,1\n1,1,2\n3,0,1\n"),
            p + ":4: demo 3 has 1 sample; at least 2 are needed");
  EXPECT_EQ(
      load_error("demo,t,x\n1,0,1\n1,1,2\n2,0,1\n2,1,1\n1,2,1\n1,3,1\n"),
      p + ":6: demo 1 reappears after demo 2; the rows of a demo must be contiguous (its first block is "
          "lines 2-3)");
  // Time may restart for a new demo, but a string column may not be empty.
  EXPECT_EQ(load_error("demo,t,x,image\n1,0,1,a.png\n1,1,2,\n"), p + ":3: field 4 ('image'): empty field");
}

// ---------------------------------------------------------------------------------------------------------
// Velocities

TEST(Velocities, QuadraticOnNonUniformStepsIsExactAndPairedWithItsOwnSample) {
  Vec t(6);
  t << 0.0, 0.1, 0.4, 0.5, 1.0, 1.05;
  Mat x(2, 6);
  for (int j = 0; j < 6; ++j) x.col(j) << 3.0 * t[j] * t[j] - t[j] + 2.0, -0.5 * t[j] * t[j];
  DemoSet set = single_demo(t, x);
  andp::estimate_velocities(set, 2, raw_config());
  const Mat& v = set.demos[0].xdot;
  ASSERT_EQ(v.rows(), 2);
  ASSERT_EQ(v.cols(), 6);
  for (int j = 0; j < 6; ++j) {
    // The derivative at t_j itself, not at a neighbour or a midpoint, so velocity j pairs with state j.
    EXPECT_NEAR(v(0, j), 6.0 * t[j] - 1.0, 1e-10) << j;
    EXPECT_NEAR(v(1, j), -t[j], 1e-10) << j;
  }
  EXPECT_EQ(set.demos[0].x, x);  // states untouched
}

double sine_max_error(int T, bool non_uniform) {
  Vec t(T);
  Mat x(2, T);
  Mat exact(2, T);
  for (int j = 0; j < T; ++j) {
    const double s = 2.0 * j / (T - 1);
    t[j] = non_uniform ? s + 0.4 * s * s : s;  // step grows threefold along the demo
    x.col(j) << std::sin(3.0 * t[j]), std::cos(2.0 * t[j]);
    exact.col(j) << 3.0 * std::cos(3.0 * t[j]), -2.0 * std::sin(2.0 * t[j]);
  }
  DemoSet set = single_demo(t, x);
  andp::estimate_velocities(set, 2, raw_config());
  return (set.demos[0].xdot - exact).cwiseAbs().maxCoeff();
}

TEST(Velocities, SineErrorIsSecondOrderInTheStepIncludingEndsAndNonUniformSteps) {
  for (bool non_uniform : {false, true}) {
    const double e1 = sine_max_error(101, non_uniform);
    const double e2 = sine_max_error(201, non_uniform);
    const double e3 = sine_max_error(401, non_uniform);
    EXPECT_LT(e3, 2e-3) << non_uniform;
    EXPECT_GT(e1 / e2, 3.5) << non_uniform;  // halving the step divides the error by ~4
    EXPECT_LT(e1 / e2, 4.5) << non_uniform;
    EXPECT_GT(e2 / e3, 3.5) << non_uniform;
  }
}

TEST(Velocities, TwoSampleDemoUsesTheSlopeAndFinalVelocityIsZeroed) {
  Vec t(2);
  t << 1.0, 1.5;
  Mat x(1, 2);
  x << 2.0, 3.0;
  DemoSet set = single_demo(t, x);
  andp::estimate_velocities(set, 1, raw_config());
  EXPECT_DOUBLE_EQ(set.demos[0].xdot(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(set.demos[0].xdot(0, 1), 2.0);
  VelocityConfig cfg;  // defaults: trim + zero final
  andp::estimate_velocities(set, 1, cfg);
  EXPECT_EQ(set.demos[0].samples(), 2);
  EXPECT_DOUBLE_EQ(set.demos[0].xdot(0, 0), 2.0);
  EXPECT_EQ(set.demos[0].xdot(0, 1), 0.0);
}

TEST(Velocities, SmoothingKeepsLinesExactReducesNoiseAndLeavesStatesAlone) {
  const int T = 200;
  Vec t = Vec::LinSpaced(T, 0.0, 2.0);
  Mat line(1, T);
  line.row(0) = (4.0 * t.array() - 1.0).matrix().transpose();
  DemoSet set = single_demo(t, line);
  VelocityConfig cfg = raw_config();
  cfg.smoothing_window = 7;
  andp::estimate_velocities(set, 1, cfg);
  EXPECT_LT((set.demos[0].xdot.array() - 4.0).abs().maxCoeff(), 1e-9);
  EXPECT_EQ(set.demos[0].x, line);

  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-3);
  Mat noisy(1, T);
  for (int j = 0; j < T; ++j) noisy(0, j) = std::sin(t[j]) + noise(rng);
  auto rms_error = [&](int window) {
    DemoSet s = single_demo(t, noisy);
    VelocityConfig c = raw_config();
    c.smoothing_window = window;
    andp::estimate_velocities(s, 1, c);
    double e = 0.0;
    for (int j = 10; j < T - 10; ++j) e += std::pow(s.demos[0].xdot(0, j) - std::cos(t[j]), 2);
    return std::sqrt(e / (T - 20));
  };
  EXPECT_LT(rms_error(9), 0.5 * rms_error(1));
}

TEST(Velocities, TrimmingDropsStationaryHeadAndTailAndKeepsTheMotion) {
  // 0..29 at rest at a, 29..129 moving linearly a -> b, 129..199 at rest at b (with sub-threshold jitter).
  const int T = 200;
  const Vec t = Vec::LinSpaced(T, 0.0, 1.99);
  Eigen::Vector3d a(1, 2, 5), b(-3, 4, 5);
  Mat x(3, T);
  for (int j = 0; j < T; ++j) {
    const double s = std::clamp((j - 29) / 100.0, 0.0, 1.0);
    x.col(j) = a + s * (b - a);
    if (j > 140) x(0, j) += 1e-5 * ((j % 2) ? 1 : -1);
  }
  DemoSet set = single_demo(t, x);
  set.has_image_column = true;
  for (int j = 0; j < T; ++j) set.demos[0].images.push_back("f" + std::to_string(j) + ".png");
  set.demos[0].extra_images.push_back(set.demos[0].images);
  set.extra_image_names = {"image_side"};
  VelocityConfig cfg;
  andp::estimate_velocities(set, 2, cfg);
  const Demonstration& d = set.demos[0];
  // Sample 29 and 129 move at half speed (central differences); one boundary sample kept each side.
  ASSERT_EQ(d.samples(), 103);
  EXPECT_EQ(d.t[0], t[28]);
  EXPECT_EQ(d.t[102], t[130]);
  EXPECT_EQ(d.x, x.middleCols(28, 103));
  EXPECT_EQ(d.images.front(), "f28.png");
  EXPECT_EQ(d.images.back(), "f130.png");
  EXPECT_EQ(d.extra_images[0], d.images);
  EXPECT_EQ(d.xdot.rows(), 2);
  EXPECT_EQ(d.xdot.cols(), 103);
  EXPECT_LT((d.x.col(0) - a).norm(), 1e-12);          // still starts where the motion starts
  EXPECT_LT((d.x.col(102) - b).norm(), 1e-12);        // and ends where it stops
  const double speed = (b - a).head(2).norm() / 1.0;  // 100 steps of 0.01 s
  for (int j = 2; j < 101; ++j) EXPECT_NEAR(d.xdot.col(j).norm(), speed, 1e-9) << j;
  EXPECT_EQ(d.xdot.col(102).norm(), 0.0);

  // Without trimming everything stays.
  DemoSet keep = single_demo(t, x);
  cfg.trim_motionless = false;
  andp::estimate_velocities(keep, 2, cfg);
  EXPECT_EQ(keep.demos[0].samples(), T);
}

TEST(Velocities, DemoThatNeverMovesCannotBeTrimmed) {
  DemoSet set = single_demo(Vec::LinSpaced(10, 0.0, 1.0), Mat::Constant(2, 10, 3.0));
  try {
    andp::estimate_velocities(set, 2, VelocityConfig());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "test: demo 7: never moves (peak speed 0); cannot trim motionless samples");
  }
  VelocityConfig cfg;
  cfg.trim_motionless = false;
  andp::estimate_velocities(set, 2, cfg);
  EXPECT_EQ(set.demos[0].xdot, Mat::Zero(2, 10));
}

TEST(Velocities, ASingleMovingStepKeepsAtLeastTwoSamples) {
  Mat x = Mat::Zero(1, 50);
  x.rightCols(1).setConstant(1.0);  // jumps at the very last step
  DemoSet set = single_demo(Vec::LinSpaced(50, 0.0, 4.9), x);
  andp::estimate_velocities(set, 1, VelocityConfig());
  EXPECT_GE(set.demos[0].samples(), 2);
  EXPECT_EQ(set.demos[0].x(0, set.demos[0].samples() - 1), 1.0);
}

TEST(Velocities, RejectsBadControlledDimAndConfig) {
  DemoSet set = single_demo(Vec::LinSpaced(5, 0.0, 1.0), Mat::Random(3, 5));
  for (int dc : {0, 4, -1}) {
    try {
      andp::estimate_velocities(set, dc, VelocityConfig());
      ADD_FAILURE() << dc;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "estimate_velocities: controlled_dim " + std::to_string(dc) +
                                           " is outside 1..3 (the state dimension of test)");
    }
    EXPECT_THROW(andp::stack(set, dc), std::invalid_argument);
    EXPECT_THROW(andp::mean_final_point(set, dc), std::invalid_argument);
  }
  VelocityConfig even;
  even.smoothing_window = 4;
  EXPECT_THROW(andp::estimate_velocities(set, 2, even), std::invalid_argument);
  VelocityConfig frac;
  frac.trim_speed_fraction = 1.0;
  EXPECT_THROW(andp::estimate_velocities(set, 2, frac), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------
// Stacking and the attractor

DemoSet three_demos() {
  DemoSet set;
  set.state_names = {"x", "y", "phase"};
  set.source = "three";
  for (int k = 0; k < 3; ++k) {
    Demonstration d;
    d.id = 10 * (k + 1);
    const int T = 5 + 3 * k;
    d.t = Vec::LinSpaced(T, 0.0, 0.1 * (T - 1));
    d.x.resize(3, T);
    for (int j = 0; j < T; ++j) d.x.col(j) << (k + 1) * d.t[j] * d.t[j], std::sin(d.t[j] + k), 100.0 * k + j;
    set.demos.push_back(d);
  }
  return set;
}

TEST(Stack, RefusesMissingVelocities) {
  DemoSet set = three_demos();
  try {
    andp::stack(set, 2);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("three: demo 10 has xdot 0 x 0, expected 2 x 5"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("estimate_velocities"), std::string::npos);
  }
  andp::estimate_velocities(set, 2, raw_config());
  EXPECT_THROW(andp::stack(set, 3), std::runtime_error);  // estimated for another controlled_dim
  EXPECT_THROW(andp::stack(set, 2, {0, 3}), std::invalid_argument);
}

TEST(Stack, ShapesAndPairingOfStateAndVelocity) {
  DemoSet set = three_demos();
  andp::estimate_velocities(set, 2, raw_config());
  const andp::TrainingData data = andp::stack(set, 2);
  const int M = 5 + 8 + 11;
  ASSERT_EQ(data.x.rows(), 3);
  ASSERT_EQ(data.x.cols(), M);
  ASSERT_EQ(data.xdot.rows(), 2);
  ASSERT_EQ(data.xdot.cols(), M);
  ASSERT_EQ(data.demo_of_sample.size(), static_cast<size_t>(M));
  int m = 0;
  for (int k = 0; k < 3; ++k) {
    const Demonstration& d = set.demos[k];
    for (int j = 0; j < d.samples(); ++j, ++m) {
      EXPECT_EQ(data.demo_of_sample[m], k);
      EXPECT_EQ(data.x.col(m), d.x.col(j));
      EXPECT_EQ(data.xdot.col(m), d.xdot.col(j));
      // x = (k+1) t^2 is quadratic: its velocity at the same instant is 2 (k+1) t.
      EXPECT_NEAR(data.xdot(0, m), 2.0 * (k + 1) * d.t[j], 1e-9);
      EXPECT_EQ(data.x(2, m), 100.0 * k + j);  // the uncontrolled row says which sample it is
    }
  }
  const andp::TrainingData sub = andp::stack(set, 2, {2, 0});
  ASSERT_EQ(sub.x.cols(), 16);
  EXPECT_EQ(sub.demo_of_sample.front(), 2);
  EXPECT_EQ(sub.demo_of_sample.back(), 0);
  EXPECT_EQ(sub.x.leftCols(11), set.demos[2].x);
  EXPECT_EQ(sub.xdot.rightCols(5), set.demos[0].xdot);
}

TEST(Stack, MeanFinalPointOfTheControlledPart) {
  DemoSet set = three_demos();
  const Vec g = andp::mean_final_point(set, 2);
  ASSERT_EQ(g.size(), 2);
  Vec expected = Vec::Zero(2);
  for (const auto& d : set.demos) expected += d.x.col(d.samples() - 1).head(2) / 3.0;
  EXPECT_LT((g - expected).norm(), 1e-14);
  EXPECT_NEAR(g[0], (1 * 0.16 + 2 * 0.49 + 3 * 1.0) / 3.0, 1e-12);
  DemoSet empty;
  empty.state_names = {"x"};
  EXPECT_THROW(andp::mean_final_point(empty, 1), std::runtime_error);
}

}  // namespace
