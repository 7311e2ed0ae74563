#include "common/config_json.hpp"

#include "common/json_file.hpp"

namespace andp {
namespace {

std::string type_name(const nlohmann::json& j) {
  if (j.is_number_unsigned()) return "non-negative integer";
  if (j.is_number_integer()) return "integer";
  if (j.is_number_float()) return "number";
  return j.type_name();
}

std::string with_article(const std::string& noun) {
  return (noun.find_first_of("aeiou") == 0 ? "an " : "a ") + noun;
}

bool same_kind(const nlohmann::json& given, const nlohmann::json& reference) {
  if (reference.is_number_unsigned()) return given.is_number_unsigned();  // JSON parses n >= 0 as unsigned
  if (reference.is_number_integer()) return given.is_number_integer();    // signed or unsigned
  if (reference.is_number_float()) return given.is_number();
  return given.type() == reference.type();
}

void check(const nlohmann::json& given, const nlohmann::json& reference, const std::string& source,
           const std::string& path) {
  const std::string where = source + ": " + (path.empty() ? "(top level)" : path);
  if (reference.is_null()) return;
  if (!same_kind(given, reference))
    throw std::invalid_argument(where + ": expected " + with_article(type_name(reference)) + ", got " +
                                json_excerpt(given));
  if (reference.is_object()) {
    for (const auto& item : given.items()) {
      const std::string key_path = path.empty() ? item.key() : path + "." + item.key();
      if (!reference.contains(item.key())) {
        std::string known;
        for (const auto& r : reference.items()) known += (known.empty() ? "" : ", ") + r.key();
        throw std::invalid_argument(source + ": " + key_path + ": unknown key (known: " + known + ")");
      }
      check(item.value(), reference.at(item.key()), source, key_path);
    }
  } else if (reference.is_array() && !reference.empty()) {
    for (std::size_t k = 0; k < given.size(); ++k)
      check(given[k], reference[0], source, path + "[" + std::to_string(k) + "]");
  }
}

void describe_into(const nlohmann::json& j, const std::string& prefix, std::string* out) {
  for (const auto& item : j.items()) {
    const std::string key = prefix + item.key();
    if (item.value().is_object() && !item.value().empty()) {
      describe_into(item.value(), key + ".", out);
      continue;
    }
    if (!out->empty()) *out += ' ';
    *out += key + "=" + (item.value().is_string() ? item.value().get<std::string>() : item.value().dump());
  }
}

}  // namespace

void check_config_keys_and_types(const nlohmann::json& given, const nlohmann::json& reference,
                                 const std::string& source) {
  check(given, reference, source, "");
}

void merge_config_json(nlohmann::json* target, const nlohmann::json& patch) {
  if (!patch.is_object() || !target->is_object()) {
    *target = patch;
    return;
  }
  for (const auto& item : patch.items()) merge_config_json(&(*target)[item.key()], item.value());
}

bool config_json_agrees(const nlohmann::json& patch, const nlohmann::json& full) {
  if (!patch.is_object() || !full.is_object()) return patch == full;
  for (const auto& item : patch.items())
    if (!full.contains(item.key()) || !config_json_agrees(item.value(), full.at(item.key()))) return false;
  return true;
}

std::string describe_json(const nlohmann::json& j) {
  std::string out;
  describe_into(j, "", &out);
  return out;
}

}  // namespace andp
