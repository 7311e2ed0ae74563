#include "common/json_file.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

std::string error_of(const std::string& path, const std::string& hint = "") {
  try {
    andp::read_json_file(path, hint);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

class JsonFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "andp_json_file_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  fs::path dir_;
};

TEST_F(JsonFile, ReadsAValidDocument) {
  const auto j = andp::read_json_file(write("ok.json", R"({"a": [1, 2.5], "b": "x"})"));
  EXPECT_EQ(j.at("a").at(1).get<double>(), 2.5);
  EXPECT_EQ(j.at("b").get<std::string>(), "x");
}

TEST_F(JsonFile, AMissingFileIsNamedWithTheHint) {
  const std::string path = (dir_ / "absent.json").string();
  EXPECT_EQ(error_of(path, " (not a data set folder?)"),
            path + ": cannot open: no such file (not a data set folder?)");
}

TEST_F(JsonFile, TruncatedAndEmptyFilesAreNamed) {
  for (const std::string text : {R"({"a": [1, 2)", ""}) {
    const std::string path = write("bad.json", text);
    const std::string e = error_of(path);
    EXPECT_EQ(e.rfind(path + ": not valid JSON: ", 0), 0u) << e;
  }
}

TEST_F(JsonFile, NestingBeyondTheLimitIsRefusedWhileParsing) {
  const auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_EQ(andp::parse_json(nested(andp::kMaxJsonDepth)).size(), 1u);
  EXPECT_THROW(andp::parse_json(nested(andp::kMaxJsonDepth + 1)), std::runtime_error);
  // A million levels: refused at the 65th, so neither the parser nor the destructor sees the rest.
  const std::string path = write("deep.json", R"({"provenance": )" + nested(1000000) + "}");
  EXPECT_EQ(error_of(path), path + ": JSON nested deeper than 64 levels");
}

}  // namespace
