// `andp train` for every kind of demo file, run as a user runs it: an image column trains an image model
// (which `andp check --image` then certifies), --ignore-images a state model, orientation columns a pose
// policy with --orientation; bad options are refused with the option's name, columns not read are named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "andp/data/demo_csv.hpp"
#include "andp/data/orientation.hpp"
#include "andp/data/pose_demos.hpp"
#include "andp/io/model_io.hpp"

namespace andp {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string out;  // stdout and stderr
};

// Runs the andp binary with `args` (already shell-quoted where needed).
CliRun andp_cli(const std::string& args) {
  const std::string command = std::string("'") + ANDP_CLI_PATH + "' " + args + " 2>&1";
  CliRun r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, n);
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  return r;
}

class CliKinds : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("andp_cli_kinds_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }

  // Two demos of a 2-D position converging to (0, 0), a third state column `gripper`, an `image` column
  // (16x16 grey PNGs: a bright square whose place depends on the demo and the time) and an `image_wrist`
  // column.
  std::string image_demos() const {
    fs::create_directories(dir_ / "img");
    std::ostringstream csv;
    csv << "demo,t,x,y,gripper,image,image_wrist\n";
    for (int demo = 1; demo <= 2; ++demo)
      for (int j = 0; j < 20; ++j) {
        const double s = 1.0 - j / 19.0, x = (demo == 1 ? 2.0 : -1.5) * s, y = (demo == 1 ? 1.0 : 2.0) * s;
        cv::Mat picture(16, 16, CV_8UC1, cv::Scalar(30));
        const int at = std::min(11, j / 2 + (demo == 1 ? 0 : 3));
        picture(cv::Rect(at, demo == 1 ? 2 : 9, 4, 4)).setTo(220);
        const std::string name = "img/" + std::to_string(demo) + "_" + std::to_string(j) + ".png";
        EXPECT_TRUE(cv::imwrite(path(name), picture));
        csv << demo << "," << 0.1 * j << "," << x << "," << y << "," << (j > 10 ? 1 : 0) << "," << name << ","
            << name << "\n";
      }
    write("image_demos.csv", csv.str());
    return path("image_demos.csv");
  }

  fs::path dir_;
};

// The small network of the tests (small_cnn_config) and a few epochs.
const std::string kSmallImageModel =
    " --controlled-dim 2 --image-width 14 --image-height 14 --cnn-channels 2,3 --cnn-kernel 3 --cnn-pool 2 "
    "--cnn-hidden 8 --systems 3 --optimizer adam --epochs 5 --batch 16";

TEST_F(CliKinds, ImageColumnTrainsAnImageAndpThatCheckCertifiesWithAPicture) {
  const std::string csv = image_demos();
  const CliRun train = andp_cli("train --demos " + csv + " -o " + path("image.json") + kSmallImageModel);
  ASSERT_EQ(train.status, 0) << train.out;
  // The start-up config names the image options; the columns not read are named on one line.
  EXPECT_NE(train.out.find("[options] "), std::string::npos) << train.out;
  EXPECT_NE(train.out.find("model=image"), std::string::npos) << train.out;
  EXPECT_NE(train.out.find("columns not used: image_wrist (only the column named exactly 'image' is read), "
                           "gripper (not controlled"),
            std::string::npos)
      << train.out;
  EXPECT_NE(train.out.find("images 14x14 (network input)"), std::string::npos) << train.out;

  const ModelFile m = load_model(path("image.json"));
  EXPECT_EQ(m.kind(), "andp");
  EXPECT_TRUE(m.needs_image());
  EXPECT_EQ(m.state_dim(), 2);
  EXPECT_EQ(m.controlled_dim(), 2);
  EXPECT_EQ(m.state_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(m.training.at("options").at("model"), "image");
  EXPECT_EQ(m.training.at("image").at("cnn").at("width"), 14);
  EXPECT_EQ(m.training.at("image").at("num_systems"), 3);
  EXPECT_EQ(m.training.at("data").at("images").at("width"), 0);
  EXPECT_EQ(m.training.at("data").at("samples"), 40);  // 2 x 20 samples, none motionless
  EXPECT_EQ(m.make_image_policy()->image_width(), 14);

  // check: the matrix part alone without a picture (exit 4), the certificate with one.
  const CliRun matrices = andp_cli("check -m " + path("image.json"));
  EXPECT_EQ(matrices.status, 4) << matrices.out;
  EXPECT_NE(matrices.out.find("matrix part only, NOT certified"), std::string::npos) << matrices.out;
  const CliRun check =
      andp_cli("check -m " + path("image.json") + " --image " + path("img/1_0.png") + " --starts 50");
  EXPECT_EQ(check.status, 0) << check.out;
  EXPECT_NE(check.out.find("with image"), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("PASSED"), std::string::npos) << check.out;
  // With --demos the check samples around the demos' x_c and names the columns it does not read.
  const CliRun around = andp_cli("check -m " + path("image.json") + " --image " + path("img/2_5.png") +
                                 " --starts 20 --demos " + csv);
  EXPECT_EQ(around.status, 0) << around.out;
  EXPECT_NE(around.out.find("columns not used: image ("), std::string::npos) << around.out;
  EXPECT_NE(around.out.find("gripper (not controlled"), std::string::npos) << around.out;
  const CliRun info = andp_cli("info -m " + path("image.json"));
  EXPECT_EQ(info.status, 0) << info.out;
  // eval runs state policies only: refused, pointing at check --image.
  const CliRun eval = andp_cli("eval -m " + path("image.json") + " --demos " + csv);
  EXPECT_EQ(eval.status, 1) << eval.out;
  EXPECT_NE(eval.out.find("is an image andp model, whose network needs a camera picture"), std::string::npos)
      << eval.out;
}

TEST_F(CliKinds, ImageColumnTrainsAnImageBc) {
  const std::string csv = image_demos();
  const CliRun train =
      andp_cli("train --kind bc --demos " + csv + " -o " + path("bc.json") + kSmallImageModel);
  ASSERT_EQ(train.status, 0) << train.out;
  const ModelFile m = load_model(path("bc.json"));
  EXPECT_EQ(m.kind(), "bc");
  EXPECT_TRUE(m.needs_image());
  EXPECT_EQ(m.state_dim(), 2);
  const CliRun check =
      andp_cli("check -m " + path("bc.json") + " --image " + path("img/1_0.png") + " --starts 5");
  EXPECT_TRUE(check.status == 0 || check.status == 3) << check.out;  // an empirical check, never an error
  EXPECT_NE(check.out.find("with image " + path("img/1_0.png") + ": bc model: no stability structure"),
            std::string::npos)
      << check.out;
  const CliRun no_image = andp_cli("check -m " + path("bc.json"));
  EXPECT_EQ(no_image.status, 1);
  EXPECT_NE(no_image.out.find("the rollouts need --image"), std::string::npos) << no_image.out;
}

TEST_F(CliKinds, IgnoreImagesFitsAStateModelAndSaysSo) {
  const std::string csv = image_demos();
  const CliRun train = andp_cli("train --ignore-images --demos " + csv + " -o " + path("state.json") +
                                " --epochs 5 --lbfgs-evals 5 --hidden 8 -q");
  ASSERT_EQ(train.status, 0) << train.out;
  EXPECT_NE(
      train.out.find("columns not used: image (ignored: --ignore-images fits a state model), image_wrist"),
      std::string::npos)
      << train.out;
  const ModelFile m = load_model(path("state.json"));
  EXPECT_FALSE(m.needs_image());
  EXPECT_EQ(m.state_dim(), 3);
  EXPECT_EQ(m.training.at("options").at("ignore_images"), true);
  // eval reads the states and names the image columns it does not read.
  const CliRun eval = andp_cli("eval -m " + path("state.json") + " --demos " + csv);
  EXPECT_EQ(eval.status, 0) << eval.out;
  EXPECT_NE(eval.out.find("columns not used: image (the commands read states"), std::string::npos)
      << eval.out;
  const CliRun check = andp_cli("check -m " + path("state.json") + " --image " + path("img/1_0.png"));
  EXPECT_EQ(check.status, 1);
  EXPECT_NE(check.out.find("--image applies to an image model; "), std::string::npos) << check.out;
}

// Each bad option or combination exits 1 (or CLI11's 105/106/109) naming the option.
TEST_F(CliKinds, BadImageOptionsAreRefusedByName) {
  const std::string csv = image_demos();
  const std::string out = " -o " + path("x.json");
  const std::string base = "train --demos " + csv + out + " --controlled-dim 2 --epochs 1 ";
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> cases = {
      {"--image-width 0", "--image-width"},
      {"--image-height 5000", "--image-height"},
      {"--cnn-kernel 0", "--cnn-kernel"},
      {"--cnn-channels 2,0", "--cnn-channels"},
      {"--xc-scaling radial", "--xc-scaling"},
      {"--xc-noise -1", "--xc-noise"},
      {"--image-file-width -3", "--image-file-width"},
      // Valid one by one, but the default 5x5 kernel does not fit a 4x4 picture.
      {"--image-width 4 --image-height 4", "--image-width 4 --image-height 4 --cnn-kernel 5"},
      // The pictures are 16x16.
      {"--image-width 14 --image-height 14 --cnn-channels 2 --cnn-kernel 3 --image-file-width 20", "16"},
      {"--image-dir " + path("nowhere"), "nowhere"},
      {"--hidden 8", "--hidden sets the state model's network"},
      {"--activation tanh", "--activation sets the state model's network"},
      {"--kind seds", "--kind seds cannot train on images"},
      {"--kind lpvds", "--kind lpvds cannot train on images"},
  };
  for (const Case& c : cases) {
    const CliRun r = andp_cli(base + c.args);
    EXPECT_NE(r.status, 0) << c.args << ": " << r.out;
    EXPECT_LT(r.status, 128) << c.args << ": " << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << ": " << r.out;
  }
  // Colour pictures are converted to grey unless --grey-only.
  const cv::Mat colour(16, 16, CV_8UC3, cv::Scalar(10, 120, 240));
  ASSERT_TRUE(cv::imwrite(path("colour.png"), colour));
  write("colour.csv",
        "demo,t,x,y,image\n1,0,1,1,colour.png\n1,0.1,0.5,0.4,colour.png\n1,0.2,0,0,colour.png\n");
  const std::string small =
      " --image-width 14 --image-height 14 --cnn-channels 2 --cnn-kernel 3 --epochs 1 -q";
  CliRun r = andp_cli("train --demos " + path("colour.csv") + out + small);
  EXPECT_EQ(r.status, 0) << r.out;
  r = andp_cli("train --demos " + path("colour.csv") + out + small + " --grey-only");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("colour.png: has 3 channels; a grey (1-channel) image is required"), std::string::npos)
      << r.out;
  EXPECT_EQ(load_model(path("x.json")).training.at("data").at("images").at("accept_colour"), true);

  // Image options for a file without an image column, --ignore-images without one.
  write("plain.csv", "demo,t,x,y\n1,0,1,1\n1,0.1,0.5,0.4\n1,0.2,0,0\n");
  const std::string plain = "train --demos " + path("plain.csv") + out + " --epochs 1 ";
  r = andp_cli(plain + "--cnn-kernel 3");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--cnn-kernel applies to an image model, but "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("has no column named 'image'"), std::string::npos) << r.out;
  r = andp_cli(plain + "--ignore-images");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--ignore-images: "), std::string::npos) << r.out;
  r = andp_cli("train --demos " + csv + out + " --ignore-images --image-width 32 --epochs 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--image-width applies to an image model, but --ignore-images fits a state model"),
            std::string::npos)
      << r.out;
}

// Three demos of a pose: the position goes to p*, the orientation turns about a fixed axis to R*.
struct PoseDemos {
  Mat3 R_star;
  Vec3 p_star;
  std::string csv;
};

PoseDemos pose_demos(const std::string& kind, double quaternion_scale = 1.0) {
  PoseDemos p;
  p.R_star = so3_exp(Vec3(0.3, -0.2, 0.5));
  p.p_star = Vec3(0.4, -0.1, 0.3);
  const std::vector<Vec3> axes = {Vec3(1, 0, 0), Vec3(0, 1, 1).normalized(), Vec3(1, -1, 0.5).normalized()};
  const std::vector<double> angles = {0.8, -0.6, 1.1};
  const std::vector<Vec3> starts = {Vec3(0.1, 0.2, 0.5), Vec3(0.6, 0.1, 0.4), Vec3(0.3, -0.4, 0.6)};
  std::ostringstream csv;
  csv.precision(17);
  csv << "demo,t,x,y,z," << (kind == "quaternion" ? "qw,qx,qy,qz" : "rx,ry,rz") << "\n";
  for (int d = 0; d < 3; ++d)
    for (int j = 0; j < 30; ++j) {
      const double s = std::pow(1.0 - j / 29.0, 2);
      const Vec3 pos = p.p_star + s * (starts[d] - p.p_star);
      const Mat3 R = p.R_star * so3_exp(s * angles[d] * axes[d]);
      csv << d + 1 << "," << 0.05 * j << "," << pos.x() << "," << pos.y() << "," << pos.z();
      if (kind == "quaternion") {
        const Eigen::Quaterniond q(R);
        const double k = d == 1 && j == 7 ? quaternion_scale : 1.0;
        csv << "," << k * q.w() << "," << k * q.x() << "," << k * q.y() << "," << k * q.z() << "\n";
      } else {
        const Vec3 r = so3_log(R);
        csv << "," << r.x() << "," << r.y() << "," << r.z() << "\n";
      }
    }
  p.csv = csv.str();
  return p;
}

Mat3 rotation_of(const nlohmann::json& rows) {
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = rows.at(r).at(c).get<double>();
  return R;
}

TEST_F(CliKinds, PoseDemosTrainOnChartCoordinatesRelativeToTheAttractorOrientation) {
  for (const std::string kind : {"rotation_vector", "quaternion"})
    for (const std::string chart : {"logmap", "euler"}) {
      SCOPED_TRACE(kind + " " + chart);
      const PoseDemos p = pose_demos(kind);
      write("pose.csv", p.csv);
      const std::string model = path("pose_" + kind + "_" + chart + ".json");
      const CliRun train = andp_cli("train --demos " + path("pose.csv") + " -o " + model + " --orientation " +
                                    chart + " --rotation-scale 0.5 --epochs 20 --lbfgs-evals 10 --hidden 16");
      ASSERT_EQ(train.status, 0) << train.out;
      EXPECT_NE(train.out.find("orientation=" + chart), std::string::npos) << train.out;
      EXPECT_NE(train.out.find("rotation_scale=0.5"), std::string::npos) << train.out;
      const ModelFile m = load_model(model);
      EXPECT_EQ(m.state_dim(), 6);
      EXPECT_EQ(m.controlled_dim(), 6);
      EXPECT_EQ(m.state_names, (std::vector<std::string>{"x", "y", "z", "r_x", "r_y", "r_z"}));
      // The attractor: the mean end position, orientation rows exactly 0 (R = R*).
      const Vec a = m.attractor();
      EXPECT_NEAR((a.head<3>() - p.p_star).norm(), 0, 1e-12);
      EXPECT_EQ(a.tail<3>(), Vec3::Zero());
      const nlohmann::json& o = m.training.at("orientation");
      EXPECT_EQ(o.at("chart"), chart == "logmap" ? "rotation_vector" : "euler_xyz");
      EXPECT_EQ(o.at("input"), kind);
      EXPECT_EQ(o.at("rotation_scale"), 0.5);
      EXPECT_EQ(o.at("first_state_row"), 3);
      EXPECT_NEAR((rotation_of(o.at("R_star")) - p.R_star).norm(), 0, 1e-9);
      EXPECT_EQ(m.training.at("options").at("orientation"), chart);
      // eval and rollout read the same file through the model's chart.
      const CliRun eval = andp_cli("eval -m " + model + " --demos " + path("pose.csv"));
      EXPECT_EQ(eval.status, 0) << eval.out;
      // Position and rotation errors apart: the data's units and degrees.
      EXPECT_NE(eval.out.find("pose errors (position in the data's units"), std::string::npos) << eval.out;
      EXPECT_NE(eval.out.find("rot-DTW/N[deg]"), std::string::npos) << eval.out;
      // A rollout starts from, and writes, the file's own columns (a quaternion stays a unit quaternion).
      const std::string start = kind == "quaternion" ? "0.1,0.2,0.5,1,0,0,0" : "0.1,0.2,0.5,0,0,0";
      const CliRun roll =
          andp_cli("rollout -m " + model + " --start " + start + " -o " + path("pose_roll.csv"));
      ASSERT_EQ(roll.status, 0) << roll.out;
      EXPECT_NE(roll.out.find("deg)"), std::string::npos) << roll.out;
      const DemoSet back = load_demo_csv(path("pose_roll.csv"));
      EXPECT_EQ(back.state_names,
                (kind == "quaternion" ? std::vector<std::string>{"x", "y", "z", "qw", "qx", "qy", "qz"}
                                      : std::vector<std::string>{"x", "y", "z", "rx", "ry", "rz"}));
      const Mat& x = back.demos.at(0).x;
      const Vec first = x.col(0), last = x.col(x.cols() - 1);
      EXPECT_NEAR((first.head<3>() - Vec3(0.1, 0.2, 0.5)).norm(), 0, 1e-12);
      const Mat3 R_end = rotation_from_columns(last.tail(kind == "quaternion" ? 4 : 3),
                                               kind == "quaternion" ? OrientationColumnsKind::kQuaternion
                                                                    : OrientationColumnsKind::kRotationVector,
                                               "end");
      EXPECT_LT(so3_log(p.R_star.transpose() * R_end).norm(), 0.05);
      const CliRun info = andp_cli("info -m " + model);
      EXPECT_NE(info.out.find("orientation: " + kind + " columns -> chart"), std::string::npos) << info.out;
    }
}

TEST_F(CliKinds, PoseDemosGivenAttractorSetsTheAttractorOrientation) {
  const PoseDemos p = pose_demos("rotation_vector");
  write("pose.csv", p.csv);
  const Vec3 r = so3_log(p.R_star);
  std::ostringstream attractor;
  attractor.precision(17);
  attractor << "0.4,-0.1,0.3," << r.x() << "," << r.y() << "," << r.z();
  const CliRun train =
      andp_cli("train --demos " + path("pose.csv") + " -o " + path("m.json") +
               " --orientation logmap --epochs 3 --lbfgs-evals 3 --attractor " + attractor.str());
  ASSERT_EQ(train.status, 0) << train.out;
  const ModelFile m = load_model(path("m.json"));
  EXPECT_NEAR((m.attractor().head<3>() - p.p_star).norm(), 0, 1e-15);
  EXPECT_EQ(m.attractor().tail<3>(), Vec3::Zero());
  EXPECT_NEAR((rotation_of(m.training.at("orientation").at("R_star")) - p.R_star).norm(), 0, 1e-12);
}

TEST_F(CliKinds, OrientationColumnsAreNeverReadAsEuclideanAndBadOnesAreNamed) {
  const std::string out = " -o " + path("x.json") + " --epochs 1 ";
  write("pose.csv", pose_demos("quaternion").csv);
  CliRun r = andp_cli("train --demos " + path("pose.csv") + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("columns qw,qx,qy,qz hold an orientation (quaternion"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--orientation logmap"), std::string::npos) << r.out;
  r = andp_cli("train --demos " + path("pose.csv") + out + "--rotation-scale 2");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--rotation-scale applies to pose demos"), std::string::npos) << r.out;
  r = andp_cli("train --demos " + path("pose.csv") + out + "--orientation quaternion");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("--orientation"), std::string::npos) << r.out;
  r = andp_cli("train --demos " + path("pose.csv") + out + "--orientation logmap --controlled-dim 5");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--controlled-dim 5 leaves the orientation column 'qz'"), std::string::npos) << r.out;

  // A quaternion of norm 1.2: the demo, sample and columns are named.
  write("norm.csv", pose_demos("quaternion", 1.2).csv);
  r = andp_cli("train --demos " + path("norm.csv") + out + "--orientation logmap");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("norm.csv: demo 2, sample 7"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("columns qw,qx,qy,qz: the quaternion (qw,qx,qy,qz) has norm 1.2"), std::string::npos)
      << r.out;

  // A missing or misplaced column.
  write("missing.csv", "demo,t,x,y,z,qw,qx,qy\n1,0,0,0,0,1,0,0\n1,0.1,1,1,1,1,0,0\n");
  r = andp_cli("train --demos " + path("missing.csv") + out + "--orientation euler");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("orientation column 'qz' is missing"), std::string::npos) << r.out;
  write("order.csv", "demo,t,rx,x,ry,rz\n1,0,0,0,0,0\n1,0.1,1,1,1,1\n");
  r = andp_cli("train --demos " + path("order.csv") + out + "--orientation euler");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("must be adjacent and in this order"), std::string::npos) << r.out;
  write("plain.csv", "demo,t,x,y\n1,0,1,1\n1,0.1,0.5,0.4\n1,0.2,0,0\n");
  r = andp_cli("train --demos " + path("plain.csv") + out + "--orientation logmap");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--orientation logmap: " + path("plain.csv") + " has no orientation columns"),
            std::string::npos)
      << r.out;

  // A state model's eval refuses orientation columns too.
  r = andp_cli("train --demos " + path("plain.csv") + " -o " + path("plain.json") +
               " --epochs 2 --lbfgs-evals 2 --no-trim -q");
  ASSERT_EQ(r.status, 0) << r.out;
  write("rv2.csv", "demo,t,rx,ry,rz\n1,0,1,1,0\n1,0.1,0.5,0.4,0\n1,0.2,0,0,0\n");
  r = andp_cli("eval -m " + path("plain.json") + " --demos " + path("rv2.csv"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("columns rx,ry,rz hold an orientation"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace andp
