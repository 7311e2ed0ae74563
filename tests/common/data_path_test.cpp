#include "common/data_path.hpp"
#include "scratch_dir.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace andp {
namespace {

namespace fs = std::filesystem;

TEST(DataPath, SourceFolderWithModelsWins) {
  const andp::test::ScratchDir scratch("andp_data_path");
  const fs::path root = scratch.path();
  fs::create_directories(root / "src" / "models");
  EXPECT_EQ(pick_data_dir((root / "src").string(), "/nowhere/share/andp"), (root / "src").string());
}

TEST(DataPath, InstallFolderWhenTheSourcesAreGone) {
  const andp::test::ScratchDir scratch("andp_data_path");
  const fs::path root = scratch.path();
  fs::create_directories(root / "src");  // a folder without models/ is not the source tree
  EXPECT_EQ(pick_data_dir((root / "src").string(), "/opt/x/share/andp"), "/opt/x/share/andp");
  EXPECT_EQ(pick_data_dir((root / "gone").string(), "/opt/x/share/andp"), "/opt/x/share/andp");
  EXPECT_EQ(pick_data_dir("", "/opt/x/share/andp"), "/opt/x/share/andp");
}

TEST(DataPath, BuildTreeFindsTheRepositoryModels) {
  EXPECT_EQ(data_dir(), ANDP_SOURCE_DIR);
  EXPECT_TRUE(fs::exists(data_path("models/panda.xml")));
}

}  // namespace
}  // namespace andp
