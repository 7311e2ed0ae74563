#include "common/json_file.hpp"

#include <fstream>
#include <stdexcept>

namespace andp {

nlohmann::json read_json_file(const std::string& path, const std::string& hint) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open" + hint);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
}

}  // namespace andp
