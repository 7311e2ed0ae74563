// LASA loader: synthetic MAT v5 files written with libmatio in a temporary folder (the real data set may not
// be redistributed), read back, and broken in every way the loader must report.
#include "andp/lasa/lasa.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "andp/data/synthetic_shapes.hpp"

namespace andp {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

struct DemoSpec {
  Mat pos, vel, t;
  double dt = 0.005;
  std::vector<std::string> skip;  // struct fields to leave out
};

DemoSpec lasa_like_demo(int samples, double phase) {
  DemoSpec d;
  d.pos.resize(2, samples);
  d.t.resize(1, samples);
  for (int k = 0; k < samples; ++k) {
    const double u = 1.0 - static_cast<double>(k) / (samples - 1);
    d.pos.col(k) << -40 * u + 3 * std::sin(6 * u + phase) * u, 35 * u * u;
    d.t(0, k) = d.dt * k;
  }
  d.vel = Mat::Zero(2, samples);
  for (int k = 0; k + 1 < samples; ++k) d.vel.col(k) = (d.pos.col(k + 1) - d.pos.col(k)) / d.dt;
  return d;
}

matvar_t* double_var(const char* name, const Mat& m) {
  size_t dims[2] = {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(m.data()), 0);
}

// Writes a MAT v5 file the way the data set lays it out; `with_dt` / `demos_as_cell` break the top level.
void write_lasa(const std::string& path, const std::vector<DemoSpec>& demos, bool with_dt = true,
                bool demos_as_cell = true) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  if (with_dt) {
    matvar_t* dt = double_var("dt", Mat::Constant(1, 1, demos.empty() ? 0.005 : demos[0].dt));
    Mat_VarWrite(mat, dt, MAT_COMPRESSION_NONE);
    Mat_VarFree(dt);
  }
  if (!demos_as_cell) {
    matvar_t* v = double_var("demos", demos[0].pos);
    Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
    Mat_Close(mat);
    return;
  }
  size_t dims[2] = {1, demos.size()};
  matvar_t* cell = Mat_VarCreate("demos", MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0);
  const char* fields[] = {"pos", "vel", "acc", "t", "dt"};
  size_t one[2] = {1, 1};
  for (size_t i = 0; i < demos.size(); ++i) {
    const DemoSpec& d = demos[i];
    std::vector<const char*> names;
    for (const char* f : fields)
      if (std::find(d.skip.begin(), d.skip.end(), f) == d.skip.end()) names.push_back(f);
    matvar_t* s = Mat_VarCreateStruct(nullptr, 2, one, names.data(), static_cast<unsigned>(names.size()));
    auto set = [&](const char* f, const Mat& m) {
      if (std::find(d.skip.begin(), d.skip.end(), f) == d.skip.end())
        Mat_VarSetStructFieldByName(s, f, 0, double_var(nullptr, m));
    };
    set("pos", d.pos);
    set("vel", d.vel);
    set("acc", Mat::Zero(2, d.pos.cols()));
    set("t", d.t);
    set("dt", Mat::Constant(1, 1, d.dt));
    Mat_VarSetCell(cell, static_cast<int>(i), s);
  }
  Mat_VarWrite(mat, cell, MAT_COMPRESSION_ZLIB);  // the data set's files are compressed v5
  Mat_VarFree(cell);
  Mat_Close(mat);
}

class LasaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("andp_lasa_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<DemoSpec> seven(int samples = 200) const {
    std::vector<DemoSpec> v;
    for (int i = 0; i < 7; ++i) v.push_back(lasa_like_demo(samples, 0.3 * i));
    return v;
  }
  void expect_error(const std::string& path, const std::string& what) {
    try {
      lasa::load_shape(path);
      ADD_FAILURE() << "no exception for " << path << " (expected '" << what << "')";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr(fs::path(path).filename().string()), HasSubstr(what)));
    }
  }
  fs::path dir_;
};

TEST_F(LasaTest, ReadsTheDataSetLayout) {
  const auto demos = seven(1000);
  write_lasa(file("Angle.mat"), demos);
  const lasa::Shape s = lasa::load_shape(file("Angle.mat"));
  EXPECT_EQ(s.name, "Angle");
  EXPECT_DOUBLE_EQ(s.dt, 0.005);
  ASSERT_EQ(s.demos.demos.size(), 7u);
  EXPECT_EQ(s.demos.state_names, (std::vector<std::string>{"x", "y"}));
  ASSERT_EQ(s.demo_dt.size(), 7u);
  for (int i = 0; i < 7; ++i) {
    const auto& d = s.demos.demos[i];
    EXPECT_EQ(d.id, i + 1);
    ASSERT_EQ(d.samples(), 1000);
    EXPECT_EQ(d.x, demos[i].pos);  // bit-exact: doubles go through unchanged
    EXPECT_EQ(d.xdot, demos[i].vel);
    EXPECT_EQ(d.t.transpose(), demos[i].t);
    EXPECT_DOUBLE_EQ(s.demo_dt[i], 0.005);
  }
}

TEST_F(LasaTest, SaveShapeRoundTripsASyntheticShape) {
  ShapeConfig cfg;
  cfg.name = "sine";
  cfg.demos = 3;
  cfg.samples = 120;
  const DemoSet set = make_synthetic_shape(cfg);
  lasa::save_shape(file("Sine.mat"), set);
  const lasa::Shape s = lasa::load_shape(file("Sine.mat"));
  ASSERT_EQ(s.demos.demos.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.demos.demos[i].x, set.demos[i].x);
    EXPECT_EQ(s.demos.demos[i].t, set.demos[i].t);
    EXPECT_EQ(s.demos.demos[i].xdot, set.demos[i].xdot);  // the analytic velocities were stored
  }
}

TEST_F(LasaTest, MissingFileNamesThePathAndWhereToGetTheData) {
  expect_error(file("Nope.mat"), "no such file");
  expect_error(file("Nope.mat"), "ANDP_LASA_DIR");
}

TEST_F(LasaTest, NotAMatFile) {
  std::ofstream(file("Text.mat")) << "this is not a MATLAB file, just text that goes on for a while\n";
  EXPECT_THROW(lasa::load_shape(file("Text.mat")), std::runtime_error);
  try {
    lasa::load_shape(file("Text.mat"));
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("Text.mat"));
  }
  std::ofstream(file("Empty.mat")).close();
  expect_error(file("Empty.mat"), "not a MAT file");
}

TEST_F(LasaTest, TruncatedFile) {
  write_lasa(file("Cut.mat"), seven(1000));
  fs::resize_file(file("Cut.mat"), fs::file_size(file("Cut.mat")) / 2);
  expect_error(file("Cut.mat"), "demos");
}

TEST_F(LasaTest, MissingVariables) {
  write_lasa(file("NoDt.mat"), seven(), /*with_dt=*/false);
  expect_error(file("NoDt.mat"), "dt: variable missing");
  write_lasa(file("NotCell.mat"), seven(), true, /*demos_as_cell=*/false);
  expect_error(file("NotCell.mat"), "demos: expected a cell array");
}

TEST_F(LasaTest, MissingStructFields) {
  auto demos = seven();
  demos[2].skip = {"t"};
  write_lasa(file("NoT.mat"), demos);
  expect_error(file("NoT.mat"), "demos{3}.t: missing");
  demos[2].skip = {"pos"};
  write_lasa(file("NoPos.mat"), demos);
  expect_error(file("NoPos.mat"), "demos{3}.pos: missing");
  demos[2].skip = {"acc"};  // optional
  write_lasa(file("NoAcc.mat"), demos);
  EXPECT_EQ(lasa::load_shape(file("NoAcc.mat")).demos.demos.size(), 7u);
}

TEST_F(LasaTest, WrongSizes) {
  auto demos = seven();
  demos[1].pos = Mat::Ones(3, 200);
  write_lasa(file("Rows.mat"), demos);
  expect_error(file("Rows.mat"), "demos{2}.pos: expected 2 rows, found 3");
  demos = seven();
  demos[0].vel = Mat::Zero(2, 199);
  write_lasa(file("Vel.mat"), demos);
  expect_error(file("Vel.mat"), "demos{1}.vel: expected 200 columns");
  demos = seven();
  demos[4].t = Mat::Zero(1, 150);
  write_lasa(file("T.mat"), demos);
  expect_error(file("T.mat"), "demos{5}.t: expected 200 columns");
}

TEST_F(LasaTest, NonFiniteAndNonIncreasingValues) {
  auto demos = seven();
  demos[6].pos(1, 17) = std::numeric_limits<double>::quiet_NaN();
  write_lasa(file("Nan.mat"), demos);
  expect_error(file("Nan.mat"), "demos{7}.pos: entry (2, 18) is not finite");
  demos = seven();
  demos[0].vel(0, 3) = std::numeric_limits<double>::infinity();
  write_lasa(file("Inf.mat"), demos);
  expect_error(file("Inf.mat"), "demos{1}.vel: entry (1, 4) is not finite");
  demos = seven();
  demos[3].t(0, 10) = demos[3].t(0, 9);
  write_lasa(file("Time.mat"), demos);
  expect_error(file("Time.mat"), "demos{4}.t: not strictly increasing at sample 11");
  demos = seven();
  demos[3].dt = -1;
  write_lasa(file("Dt.mat"), demos);
  expect_error(file("Dt.mat"), "demos{4}.dt: must be > 0");
}

TEST_F(LasaTest, FolderListsThePresentShapes) {
  write_lasa(file("Sine.mat"), seven(50));
  write_lasa(file("Angle.mat"), seven(50));
  write_lasa(file("NotAShape.mat"), seven(50));  // ignored: not one of the 30
  const lasa::Folder f = lasa::open_folder(dir_.string());
  EXPECT_EQ(f.names, (std::vector<std::string>{"Angle", "Sine"}));
  EXPECT_EQ(f.missing.size(), 28u);
  EXPECT_EQ(f.path("Sine"), file("Sine.mat"));
}

TEST_F(LasaTest, FolderErrorsSayWhereToGetTheData) {
  auto expect_folder_error = [](const std::string& dir, const std::string& what) {
    try {
      lasa::open_folder(dir);
      ADD_FAILURE() << "no exception for " << dir;
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr(what), HasSubstr("--data"), HasSubstr("ANDP_LASA_DIR"),
                                  HasSubstr("non-commercial")));
    }
  };
  expect_folder_error(file("missing_dir"), "does not exist");
  expect_folder_error(dir_.string(), "none of the 30");
  expect_folder_error("", "no LASA data folder");
}

TEST_F(LasaTest, SubsampleKeepsEveryOtherSample) {
  write_lasa(file("Line.mat"), seven(1000));
  const lasa::Shape s = lasa::load_shape(file("Line.mat"));
  const DemoSet half = lasa::subsample(s.demos, 2);
  ASSERT_EQ(half.demos.size(), 7u);
  ASSERT_EQ(half.demos[0].samples(), 500);
  EXPECT_EQ(half.demos[0].x.col(123), s.demos.demos[0].x.col(246));
  EXPECT_EQ(half.demos[0].xdot.col(499), s.demos.demos[0].xdot.col(998));
  EXPECT_DOUBLE_EQ(half.demos[0].t[1], s.demos.demos[0].t[2]);
  EXPECT_EQ(lasa::subsample(s.demos, 3).demos[0].samples(), 334);  // columns 0, 3, ..., 999
  EXPECT_THROW(lasa::subsample(s.demos, 0), std::invalid_argument);
  EXPECT_THROW(lasa::subsample(s.demos, 1000), std::invalid_argument);
}

TEST(LasaNames, ThirtyShapesTwentySixSinglePattern) {
  EXPECT_EQ(lasa::shape_names().size(), 30u);
  ASSERT_EQ(lasa::single_pattern_names().size(), 26u);
  EXPECT_EQ(lasa::single_pattern_names().back(), "Zshape");
  EXPECT_EQ(lasa::shape_names().back(), "Multi_Models_4");
  EXPECT_TRUE(lasa::violates_quadratic_lyapunov("Leaf_1"));
  EXPECT_TRUE(lasa::violates_quadratic_lyapunov("BendedLine"));
  EXPECT_TRUE(lasa::violates_quadratic_lyapunov("DoubleBendedLine"));
  EXPECT_FALSE(lasa::violates_quadratic_lyapunov("Leaf_2"));
}

}  // namespace
}  // namespace andp
