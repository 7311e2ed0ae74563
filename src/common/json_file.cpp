#include "common/json_file.hpp"

#include <fstream>
#include <stdexcept>

namespace andp {
namespace {

// nlohmann's parser reports the depth of every event; refusing at the first event beyond the limit means
// the deep part is never built.
bool check_depth(int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
  if (depth >= kMaxJsonDepth)  // depth counts from 0 at the outermost value
    throw std::runtime_error("JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  return true;
}

}  // namespace

nlohmann::json parse_json(std::istream& in) { return nlohmann::json::parse(in, check_depth); }
nlohmann::json parse_json(const std::string& text) { return nlohmann::json::parse(text, check_depth); }

nlohmann::json read_json_file(const std::string& path, const std::string& hint) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open" + hint);
  try {
    return parse_json(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace andp
