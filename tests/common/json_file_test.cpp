#include "common/json_file.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "scratch_dir.hpp"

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
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  andp::test::ScratchDir dir_{"andp_json_file"};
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

namespace {

std::string integer_error(const nlohmann::json& v, long long lo, long long hi) {
  try {
    andp::read_json_integer(v, "n", lo, hi);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(JsonInteger, ReadsIntegersInRangeAndRefusesEverythingElse) {
  EXPECT_EQ(andp::read_json_integer(nlohmann::json(7), "n", 1, 10), 7);
  EXPECT_EQ(andp::read_json_integer(nlohmann::json(-3), "n", -5, 10), -3);
  EXPECT_EQ(integer_error(nlohmann::json(32.5), 1, 100),
            "field 'n' must be an integer in [1, 100], got 32.5");
  // 2^32 + 2 would wrap to 2 in an int.
  EXPECT_EQ(integer_error(nlohmann::json(4294967298ll), 1, 2147483647),
            "field 'n' must be an integer in [1, 2147483647], got 4294967298");
  EXPECT_NE(integer_error(nlohmann::json(18446744073709551615ull), 0, 10), "no error");
  EXPECT_NE(integer_error(nlohmann::json(-1), 0, 10), "no error");
  EXPECT_NE(integer_error(nlohmann::json("7"), 0, 10), "no error");
  EXPECT_NE(integer_error(nlohmann::json(nullptr), 0, 10), "no error");
}

TEST(JsonExcerpt, QuotesLongValuesInPart) {
  EXPECT_EQ(andp::excerpt("short"), "short");
  const std::string five_mb(5 << 20, 'x');
  const std::string e = andp::excerpt(five_mb);
  EXPECT_LT(e.size(), 120u);
  EXPECT_NE(e.find("(5242880 characters)"), std::string::npos);
  EXPECT_LT(andp::json_excerpt(nlohmann::json(five_mb)).size(), 120u);
}

}  // namespace
