#include "common/json_file.hpp"

#include <sstream>
#include <stdexcept>

#include "common/input_file.hpp"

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
  std::string text;
  try {
    text = read_input_file(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(e.what() + hint);
  }
  try {
    return parse_json(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

std::string excerpt(const std::string& text, std::size_t max_chars) {
  if (text.size() <= max_chars) return text;
  return text.substr(0, max_chars) + "... (" + std::to_string(text.size()) + " characters)";
}

std::string json_excerpt(const nlohmann::json& value, std::size_t max_chars) {
  return excerpt(value.dump(), max_chars);
}

std::string number_excerpt(double value) {
  std::ostringstream os;
  os.precision(6);
  os << value;
  return os.str();
}

long long read_json_integer(const nlohmann::json& value, const std::string& field, long long lo,
                            long long hi) {
  const auto fail = [&] {
    throw std::runtime_error("field '" + field + "' must be an integer in [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "], got " + json_excerpt(value));
  };
  if (!value.is_number_integer()) fail();
  if (value.is_number_unsigned()) {
    const auto u = value.get<unsigned long long>();
    if (hi < 0 || u > static_cast<unsigned long long>(hi)) fail();
    if (static_cast<long long>(u) < lo) fail();
    return static_cast<long long>(u);
  }
  const auto v = value.get<long long>();
  if (v < lo || v > hi) fail();
  return v;
}

}  // namespace andp
