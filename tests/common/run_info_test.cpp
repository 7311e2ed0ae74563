#include "common/run_info.hpp"
#include "scratch_dir.hpp"

#include <sys/resource.h>

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <gtest/gtest.h>

TEST(RunInfo, AtomicWriteReplacesContentAndLeavesNoTemporary) {
  namespace fs = std::filesystem;
  const andp::test::ScratchDir scratch("andp_run_info");
  const fs::path dir = scratch.path();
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
}

TEST(RunInfo, CollectsRevisionAndMachine) {
  const auto info = andp::collect_run_info();
  EXPECT_FALSE(info.git_revision.empty());
  EXPECT_NE(info.machine.find("cores"), std::string::npos);
  EXPECT_EQ(info.started_utc.size(), 20u);
}

// A write that fails half way (here: the file-size limit, as a full disk would) leaves the previous file
// and no temporary beside it.
TEST(RunInfo, AFailedAtomicWriteLeavesTheOldFileAndNoTemporary) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("andp_run_info_full_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string path = (dir / "out.txt").string();
  andp::write_file_atomic(path, "good");
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead
  rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    andp::write_file_atomic(path, std::string(1 << 20, 'x'));
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_NE(error.find("write failed"), std::string::npos) << error;
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "good");
  const auto files = std::distance(fs::directory_iterator(dir), fs::directory_iterator());
  EXPECT_EQ(files, 1) << "a temporary file was left beside " << path;
  fs::remove_all(dir);
}
