#include "andp/data/demo_csv.hpp"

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

#include "andp/data/demo_test_sets.hpp"

namespace {

namespace fs = std::filesystem;
using andp::Demonstration;
using andp::DemoSet;
using andp::Mat;
using andp::Vec;
using andp::test::single_demo;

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

}  // namespace
