#include "andp/data/image_dataset.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "andp/data/demo_csv.hpp"

namespace {

namespace fs = std::filesystem;
using andp::DemoSet;
using andp::ImageLoadConfig;
using ::testing::AllOf;
using ::testing::HasSubstr;

// Expects `f` to throw std::runtime_error whose message contains every piece.
template <typename F>
void expect_error(F&& f, const std::vector<std::string>& pieces) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    for (const auto& p : pieces) EXPECT_THAT(e.what(), HasSubstr(p));
  }
}

class ImageFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("andp_image_test_" + std::to_string(getpid()) + "_" + std::string(info->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "img");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write_text(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  // A W x H grey image whose pixel (r, c) = base + 10 r + c.
  void write_grey(const std::string& name, int base, int w = 4, int h = 3) {
    cv::Mat img(h, w, CV_8UC1);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) img.at<unsigned char>(r, c) = static_cast<unsigned char>(base + 10 * r + c);
    write_mat(name, img);
  }
  void write_mat(const std::string& name, const cv::Mat& img) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    ASSERT_TRUE(cv::imwrite(p.string(), img)) << p;
  }
  // Two demos (ids 3 and 7) of 2 and 3 samples; image paths img/<id>_<j>.png, pixel base 100 * demo + j.
  std::string two_demo_csv() {
    for (int j = 0; j < 2; ++j) write_grey("img/3_" + std::to_string(j) + ".png", 20 * j);
    for (int j = 0; j < 3; ++j) write_grey("img/7_" + std::to_string(j) + ".png", 100 + 20 * j);
    return write_text("demos.csv",
                      "demo,t,x,image\n"
                      "3,0,0,img/3_0.png\n3,0.1,1,img/3_1.png\n"
                      "7,0,0,img/7_0.png\n7,0.1,1,img/7_1.png\n7,0.2,2,img/7_2.png\n");
  }
  ImageLoadConfig small() const {
    ImageLoadConfig c;
    c.width = 4;
    c.height = 3;
    return c;
  }

  fs::path dir_;
};

TEST_F(ImageFiles, PixelsAreRowMajorTopRowFirstOneColumnPerSampleInStackOrder) {
  const DemoSet set = andp::load_demo_csv(two_demo_csv());
  const auto images = andp::load_images(set, small());
  ASSERT_EQ(images.count, 5);
  ASSERT_EQ(images.grey.size(), 5u * 12u);
  EXPECT_EQ(images.width, 4);
  EXPECT_EQ(images.height, 3);
  const int bases[5] = {0, 20, 100, 120, 140};
  for (int m = 0; m < 5; ++m)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_EQ(images.image(m).data[r * 4 + c], bases[m] + 10 * r + c) << m << " " << r << " " << c;
  // The network's pixels: value / 255, the same conversion as the control loop's.
  const andp::Mat pixels = images.network_pixels(3, 4);
  ASSERT_EQ(pixels.rows(), 12);
  ASSERT_EQ(pixels.cols(), 5);
  EXPECT_DOUBLE_EQ(pixels(1 * 4 + 2, 3), (120 + 12) / 255.0);
  EXPECT_GE(pixels.minCoeff(), 0.0);
  EXPECT_LE(pixels.maxCoeff(), 1.0);
  EXPECT_THROW(images.image(5), std::out_of_range);
}

TEST_F(ImageFiles, DemoSubsetFollowsTheIndexOrderAndSizeCanComeFromTheFirstImage) {
  const DemoSet set = andp::load_demo_csv(two_demo_csv());
  ImageLoadConfig any;
  any.width = 0;
  any.height = 0;
  const auto images = andp::load_images(set, {1, 0}, any);
  EXPECT_EQ(images.width, 4);
  EXPECT_EQ(images.height, 3);
  ASSERT_EQ(images.count, 5);
  EXPECT_EQ(images.image(0).data[0], 100);  // demo 7 first
  EXPECT_EQ(images.image(3).data[0], 0);    // then demo 3
  EXPECT_THROW(andp::load_images(set, {2}, small()), std::invalid_argument);
}

TEST_F(ImageFiles, ImagesStayPairedWithStatesAfterTrimming) {
  // Pixel value = sample index = state x; a motionless head and tail get trimmed by estimate_velocities.
  std::string csv = "demo,t,x,image\n";
  const double xs[8] = {0, 0, 0, 1, 2, 3, 3, 3};
  for (int j = 0; j < 8; ++j) {
    cv::Mat img(3, 4, CV_8UC1, cv::Scalar(j));
    write_mat("img/" + std::to_string(j) + ".png", img);
    csv +=
        "1," + std::to_string(0.1 * j) + "," + std::to_string(xs[j]) + ",img/" + std::to_string(j) + ".png\n";
  }
  DemoSet set = andp::load_demo_csv(write_text("demos.csv", csv));
  andp::estimate_velocities(set, 1, andp::VelocityConfig{});
  ASSERT_LT(set.demos[0].samples(), 8);  // trimming happened
  const auto data = andp::stack(set, 1);
  const auto images = andp::load_images(set, small());
  ASSERT_EQ(images.count, data.x.cols());
  for (int m = 0; m < data.x.cols(); ++m) {
    const int j = images.image(m).data[0];
    EXPECT_DOUBLE_EQ(data.x(0, m), xs[j]) << m;
    EXPECT_DOUBLE_EQ(set.demos[0].t[m], 0.1 * j) << m;  // the image's own sample time (t written as %f)
  }
}

TEST_F(ImageFiles, ColourIsConvertedWithTheLumaWeightsOrRejected) {
  cv::Mat bgr(3, 4, CV_8UC3, cv::Scalar(0, 0, 255));  // pure red
  bgr.at<cv::Vec3b>(1, 2) = cv::Vec3b(255, 0, 0);     // one blue pixel
  bgr.at<cv::Vec3b>(2, 3) = cv::Vec3b(0, 255, 0);     // one green pixel
  write_mat("img/c.png", bgr);
  const std::string path = (dir_ / "img/c.png").string();
  const andp::GreyPicture v = andp::load_grey_image(path, 4, 3, true, "ctx");
  EXPECT_NEAR(v.data[0], 0.299 * 255, 0.51);
  EXPECT_NEAR(v.data[1 * 4 + 2], 0.114 * 255, 0.51);
  EXPECT_NEAR(v.data[2 * 4 + 3], 0.587 * 255, 0.51);
  expect_error([&] { andp::load_grey_image(path, 4, 3, false, "ctx"); }, {"ctx", path, "3 channels", "grey"});

  cv::Mat opaque(3, 4, CV_8UC4, cv::Scalar(0, 0, 255, 255));
  write_mat("img/o.png", opaque);
  EXPECT_NEAR(andp::load_grey_image((dir_ / "img/o.png").string(), 4, 3, true, "").data[5], 76.2, 0.51);
  cv::Mat transparent(3, 4, CV_8UC4, cv::Scalar(0, 0, 255, 255));
  transparent.at<cv::Vec4b>(0, 0)[3] = 10;
  write_mat("img/t.png", transparent);
  expect_error([&] { andp::load_grey_image((dir_ / "img/t.png").string(), 4, 3, true, ""); },
               {"transparent"});
  cv::Mat deep(3, 4, CV_16UC1, cv::Scalar(1000));
  write_mat("img/d.png", deep);
  expect_error([&] { andp::load_grey_image((dir_ / "img/d.png").string(), 4, 3, true, ""); }, {"bit depth"});
}

// A small file can claim a huge picture (a 1.5 MB PNG of 20000 x 20000 pixels decodes to 6.7 GB): the size
// in the header is checked before anything is decoded.
TEST_F(ImageFiles, AHugePictureIsRefusedFromItsHeaderBeforeDecoding) {
  cv::Mat small(3, 4, CV_8UC1, cv::Scalar(9));
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", small, png));
  ASSERT_EQ(andp::read_image_header(std::string(png.begin(), png.end())).width, 4);
  // Rewrite the IHDR size to 20000 x 20000 (big-endian at bytes 16..23; the CRC is not checked first).
  for (int k = 0; k < 2; ++k) {
    const uint32_t v = 20000;
    for (int b = 0; b < 4; ++b) png[16 + 4 * k + b] = static_cast<uchar>(v >> (24 - 8 * b));
  }
  const std::string path = (dir_ / "img/huge.png").string();
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), png.size());
  expect_error([&] { andp::load_grey_image(path, 0, 0, true, "ctx"); },
               {"ctx", path, "size 20000x20000 in the header", "at most 16777216 pixels"});
  // JPEG and BMP headers are read too; anything else is not decoded at all.
  std::vector<uchar> jpg, bmp;
  ASSERT_TRUE(cv::imencode(".jpg", small, jpg));
  ASSERT_TRUE(cv::imencode(".bmp", small, bmp));
  const auto jh = andp::read_image_header(std::string(jpg.begin(), jpg.end()));
  const auto bh = andp::read_image_header(std::string(bmp.begin(), bmp.end()));
  EXPECT_TRUE(jh.known_format && jh.width == 4 && jh.height == 3);
  EXPECT_TRUE(bh.known_format && bh.width == 4 && bh.height == 3);
  EXPECT_FALSE(andp::read_image_header("GIF89a....").known_format);
  // A FIFO given as an image is refused without blocking.
  const std::string fifo = (dir_ / "img/pipe.png").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_error([&] { andp::load_grey_image(fifo, 0, 0, true, ""); }, {fifo, "FIFO"});
}

TEST_F(ImageFiles, MissingImageColumnNamesTheCsv) {
  const std::string csv = write_text("noimg.csv", "demo,t,x\n1,0,0\n1,1,1\n");
  const DemoSet set = andp::load_demo_csv(csv);
  expect_error([&] { andp::load_images(set, small()); }, {csv, "no column named 'image'"});
}

TEST_F(ImageFiles, MissingWrongSizeAndCorruptFilesNameCsvDemoSampleAndFile) {
  const std::string csv = two_demo_csv();
  const DemoSet set = andp::load_demo_csv(csv);

  fs::remove(dir_ / "img/7_1.png");
  expect_error([&] { andp::load_images(set, small()); },
               {csv, "demo 7", "sample 1", "img/7_1.png", "no such file"});

  write_grey("img/7_1.png", 0, 5, 3);
  expect_error([&] { andp::load_images(set, small()); },
               {csv, "demo 7", "sample 1", "img/7_1.png", "size 5x3, expected 4x3"});

  write_text("img/7_1.png", "\x89PNG\r\n\x1a\n this is not a png");
  expect_error([&] { andp::load_images(set, small()); },
               {csv, "demo 7", "sample 1", "img/7_1.png", "cannot decode"});

  fs::remove(dir_ / "img/7_1.png");
  fs::create_directories(dir_ / "img/7_1.png");
  expect_error([&] { andp::load_images(set, small()); },
               {csv, "demo 7", "sample 1", "is a folder, not a regular file"});

  // An image list that does not match the samples (a hand-built set) is caught, not read out of bounds.
  DemoSet broken = set;
  broken.demos[0].images.pop_back();
  expect_error([&] { andp::load_images(broken, small()); }, {"demo 3", "1 image entries for 2 samples"});
}

// ---- load_multitask_dataset on a hand-built folder ----

class MultitaskFolder : public ImageFiles {
 protected:
  void SetUp() override {
    ImageFiles::SetUp();
    for (int d = 1; d <= 2; ++d)
      for (int k = 0; k < 3; ++k)
        write_grey("images/" + std::to_string(d) + "/" + std::to_string(k) + ".png", 50 * d + k);
    std::string csv = "# task 1 sine\n# task 2 line\ndemo,t,x,y,z,image\n";
    std::string joints = "demo,t,qpos0,qpos1\n";
    for (int d = 1; d <= 2; ++d)
      for (int k = 0; k < 3; ++k) {
        const std::string t = std::to_string(0.01 * k);
        csv += std::to_string(d) + "," + t + ",0.5,0.1,0.4,images/" + std::to_string(d) + "/" +
               std::to_string(k) + ".png\n";
        joints += std::to_string(d) + "," + t + ",0.1,0.2\n";
      }
    write_text("demos.csv", csv);
    write_text("joint_states.csv", joints);
    write_json(json());
  }
  nlohmann::json json() const {
    return {{"format", andp::kMultitaskFormat},
            {"version", andp::kMultitaskFormatVersion},
            {"image", {{"width", 4}, {"height", 3}}},
            {"demos",
             {{{"id", 1}, {"task", "sine"}, {"samples", 3}}, {{"id", 2}, {"task", "line"}, {"samples", 3}}}}};
  }
  void write_json(const nlohmann::json& j) { write_text("dataset.json", j.dump(2)); }
  std::string json_path() const { return (dir_ / "dataset.json").string(); }
};

TEST_F(MultitaskFolder, LoadsStatesImagesAndTaskNames) {
  const auto ds = andp::load_multitask_dataset(dir_.string());
  ASSERT_EQ(ds.demos.demos.size(), 2u);
  EXPECT_EQ(ds.task_names, (std::vector<std::string>{"sine", "line"}));
  EXPECT_EQ(ds.images.width * ds.images.height, 12);
  EXPECT_EQ(ds.images.count, 6);
  EXPECT_EQ(ds.images.image(4).data[0], 101);  // demo 2, step 1
  EXPECT_EQ(ds.joint_states.state_dim(), 2);
}

TEST_F(MultitaskFolder, RejectsInconsistentFolders) {
  const std::string dir = dir_.string();
  auto j = json();
  j["format"] = "something-else";
  write_json(j);
  expect_error([&] { andp::load_multitask_dataset(dir); }, {json_path(), "format 'something-else'"});

  j = json();
  j["demos"][1]["samples"] = 4;
  write_json(j);
  expect_error([&] { andp::load_multitask_dataset(dir); }, {"demos.csv", "demos[1]", "4"});

  j = json();
  j["demos"][0].erase("task");
  write_json(j);
  expect_error([&] { andp::load_multitask_dataset(dir); }, {json_path(), "demos[0]", "missing field 'task'"});

  j = json();
  j["image"]["width"] = 5;
  write_json(j);
  expect_error([&] { andp::load_multitask_dataset(dir); }, {"images/1/0.png", "expected 5x3"});

  write_text("dataset.json", "{ not json");
  expect_error([&] { andp::load_multitask_dataset(dir); }, {json_path(), "not valid JSON"});

  write_json(json());
  write_text("joint_states.csv", "demo,t,qpos0\n1,0,0\n1,0.01,0\n");
  expect_error([&] { andp::load_multitask_dataset(dir); }, {"joint_states.csv", "1 demos"});

  fs::remove(dir_ / "dataset.json");
  expect_error([&] { andp::load_multitask_dataset(dir); }, {json_path(), "cannot open"});
  expect_error([&] { andp::load_multitask_dataset((dir_ / "nope").string()); }, {"nope", "not a folder"});
}

TEST_F(MultitaskFolder, RejectsWrongStateColumnsAndColourImages) {
  write_text("demos.csv", "demo,t,x,y,image\n1,0,0,0,images/1/0.png\n1,1,0,0,images/1/1.png\n");
  expect_error([&] { andp::load_multitask_dataset(dir_.string()); },
               {"demos.csv", "'x,y'", "expected 'x,y,z'"});
  SetUp();  // restore, then make one image colour: the writer only stores grey
  write_mat("images/2/2.png", cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  expect_error([&] { andp::load_multitask_dataset(dir_.string()); }, {"demo 2", "sample 2", "3 channels"});
}

}  // namespace
