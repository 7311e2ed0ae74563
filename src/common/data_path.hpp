#pragma once
// Where the project's data files (models/: MuJoCo scenes, textures) are: the source folder while it exists
// (a build tree), else the install prefix's share/andp, so that installed programs run without the sources.
#include <string>

namespace andp {

// source_dir when it holds a models/ folder, else install_dir (which may not exist: a file opened below it
// then fails naming its path).
std::string pick_data_dir(const std::string& source_dir, const std::string& install_dir);
// pick_data_dir(ANDP_SOURCE_DIR, the install prefix's share/andp as configured at build time).
std::string data_dir();
// data_dir() + "/" + relative, e.g. data_path("models/panda.xml").
std::string data_path(const std::string& relative);

}  // namespace andp
