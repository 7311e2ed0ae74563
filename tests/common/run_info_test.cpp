#include "common/run_info.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

TEST(RunInfo, AtomicWriteReplacesContentAndLeavesNoTemporary) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "andp_run_info_test";
  fs::remove_all(dir);
  const std::string path = (dir / "out.txt").string();
  andp::write_file_atomic(path, "first");
  andp::write_file_atomic(path, "second");
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "second");
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(RunInfo, CollectsRevisionAndMachine) {
  const auto info = andp::collect_run_info();
  EXPECT_FALSE(info.git_revision.empty());
  EXPECT_NE(info.machine.find("cores"), std::string::npos);
  EXPECT_EQ(info.started_utc.size(), 20u);
}
