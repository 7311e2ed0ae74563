#pragma once
// Shared helpers of the simulation tests.
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace andp::sim::test {

inline std::string model_path(const std::string& name) {
  return std::string(ANDP_SOURCE_DIR) + "/models/" + name;
}

inline bool textures_present() {
  return std::filesystem::exists(model_path("textures/sign_sine.png")) &&
         std::filesystem::exists(model_path("textures/sign_line.png")) &&
         std::filesystem::exists(model_path("textures/sign_curve.png"));
}

// A fresh temporary folder, removed on destruction.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() / ("andp_sim_test_" + std::to_string(::getpid()) + "_" +
                                                     std::to_string(reinterpret_cast<uintptr_t>(this)));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const auto p = path / name;
    std::ofstream(p) << text;
    return p.string();
  }
};

}  // namespace andp::sim::test
