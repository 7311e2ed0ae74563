#include "common/input_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

class InputFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("andp_input_file_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  fs::path dir_;
};

TEST_F(InputFile, ReadsARegularFile) {
  EXPECT_EQ(andp::read_input_file(write("a.txt", "hello")), "hello");
  EXPECT_EQ(andp::require_input_file(write("b.txt", "12345")), 5u);
}

TEST_F(InputFile, RefusesMissingFilesFoldersDevicesAndFifosWithoutReading) {
  const std::string missing = (dir_ / "none.csv").string();
  EXPECT_EQ(error_of([&] { andp::read_input_file(missing); }), missing + ": cannot open: no such file");
  EXPECT_EQ(error_of([&] { andp::read_input_file(dir_.string(), "demo file"); }),
            "demo file '" + dir_.string() + "': cannot read: is a folder, not a regular file");
  // /dev/zero never ends: it must be refused, not read until memory runs out.
  EXPECT_NE(error_of([&] { andp::read_input_file("/dev/zero"); }).find("is a device"), std::string::npos);
  // Opening a FIFO blocks until a writer comes: refused before it is opened, so this returns at once.
  const std::string fifo = (dir_ / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(error_of([&] { andp::read_input_file(fifo); }).find("is a FIFO"), std::string::npos);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  EXPECT_EQ(error_of([&] { andp::read_input_file(""); }), "input: empty file name");
}

TEST_F(InputFile, RefusesAFileAboveTheLimitBeforeReadingIt) {
  const std::string big = write("big.json", std::string(2048, ' '));
  EXPECT_EQ(andp::read_input_file(big, "", 2048).size(), 2048u);
  const std::string error = error_of([&] { andp::read_input_file(big, "model file", 1024); });
  EXPECT_NE(error.find("model file '" + big + "': cannot read"), std::string::npos) << error;
  EXPECT_NE(error.find("above the"), std::string::npos) << error;
}

TEST_F(InputFile, AnOutputMayNotBeAnInput) {
  const std::string in = write("demos.csv", "x");
  const std::string other = write("other.csv", "y");
  const std::string link = (dir_ / "link.csv").string();
  fs::create_symlink(in, link);
  const std::string hard = (dir_ / "hard.csv").string();
  fs::create_hard_link(in, hard);
  EXPECT_NE(error_of([&] {
              andp::require_distinct_output(in, "--out", {in});
            }).find("--out '" + in + "' is the input file"),
            std::string::npos);
  // The same file through a link or another name is still the same file.
  EXPECT_NE(error_of([&] { andp::require_distinct_output(link, "--out", {in}); }), "no error");
  EXPECT_NE(error_of([&] { andp::require_distinct_output(hard, "--out", {"", in}); }), "no error");
  EXPECT_NE(error_of([&] { andp::require_distinct_output("./" + fs::relative(in).string(), "-o", {in}); }),
            "no error");
  // Another existing file, a new file and unset inputs are fine.
  EXPECT_NO_THROW(andp::require_distinct_output(other, "--out", {in}));
  EXPECT_NO_THROW(andp::require_distinct_output((dir_ / "new.csv").string(), "--out", {in}));
  EXPECT_NO_THROW(andp::require_distinct_output(other, "--out", {"", (dir_ / "none").string()}));
}

}  // namespace
