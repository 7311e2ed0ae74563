#include "common/data_path.hpp"

#include <filesystem>
#include <system_error>

namespace andp {

std::string pick_data_dir(const std::string& source_dir, const std::string& install_dir) {
  std::error_code ec;
  if (!source_dir.empty() && std::filesystem::is_directory(source_dir + "/models", ec)) return source_dir;
  return install_dir;
}

std::string data_dir() { return pick_data_dir(ANDP_SOURCE_DIR, ANDP_INSTALL_DATA_DIR); }

std::string data_path(const std::string& relative) { return data_dir() + "/" + relative; }

}  // namespace andp
