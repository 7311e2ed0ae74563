// Draws the task-sign textures (models/textures/sign_<kind>.png) used by the multi-task scene.
//   make_sign_textures [--out-dir DIR] [--size N] [--kind sine --kind line ...]
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sim/sign_textures.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Write the grey sign textures (a picture of each motion) as PNG files"};
  std::string out_dir = std::string(ANDP_SOURCE_DIR) + "/models/textures";
  int size = 512;
  std::vector<std::string> kinds = andp::sim::sign_kinds();
  app.add_option("--out-dir", out_dir, "folder for sign_<kind>.png (must exist)")->capture_default_str();
  app.add_option("--size", size, "image side in pixels")->capture_default_str();
  app.add_option("--kind", kinds, "kinds to draw (default: all known)");
  CLI11_PARSE(app, argc, argv);
  try {
    for (const auto& kind : kinds) {
      const std::string path = out_dir + "/sign_" + kind + ".png";
      andp::sim::write_sign_texture(kind, path, size);
      std::cout << "wrote " << path << " (" << size << "x" << size << ")\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "make_sign_textures: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
