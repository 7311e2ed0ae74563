#pragma once
// Configs one way. A config struct declares its fields once, next to the struct:
//   ANDP_CONFIG_JSON(TrainerConfig, optimizer, epochs, ...)
// (nlohmann's NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT: the JSON keys are the field names), and an
// enum its names with ANDP_ENUM_JSON. The same code then prints it at start-up (describe), writes it into
// results and model files (nlohmann::json(config)) and reads it back (read_config, strict: an unknown key, a
// wrong type or an unknown enum name is an error naming the source and the field, never a silent default).
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#define ANDP_CONFIG_JSON(Type, ...) NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(Type, __VA_ARGS__)

// ANDP_ENUM_JSON(Integrator, {Integrator::kEuler, "euler"}, {Integrator::kRk4, "rk4"}): a name not listed is
// an error listing the known ones (NLOHMANN_JSON_SERIALIZE_ENUM would map it silently to the first value).
#define ANDP_ENUM_JSON(Type, ...)                                                     \
  inline const std::pair<Type, const char*>* andp_enum_names(Type, std::size_t* n) {  \
    static const std::pair<Type, const char*> names[] = {__VA_ARGS__};                \
    *n = sizeof(names) / sizeof(names[0]);                                            \
    return names;                                                                     \
  }                                                                                   \
  inline void to_json(nlohmann::json& j, const Type& e) { j = ::andp::enum_name(e); } \
  inline void from_json(const nlohmann::json& j, Type& e) { e = ::andp::enum_from_name<Type>(j); }

namespace andp {

template <class E>
const char* enum_name(E e) {
  std::size_t n = 0;
  const auto* names = andp_enum_names(E{}, &n);
  for (std::size_t k = 0; k < n; ++k)
    if (names[k].first == e) return names[k].second;
  throw std::invalid_argument("enum value " + std::to_string(static_cast<long>(e)) + " has no name");
}

template <class E>
E enum_from_name(const nlohmann::json& j) {
  std::size_t n = 0;
  const auto* names = andp_enum_names(E{}, &n);
  const std::string s = j.get<std::string>();
  std::string known;
  for (std::size_t k = 0; k < n; ++k) {
    if (s == names[k].second) return names[k].first;
    known += (k ? ", " : "") + std::string(names[k].second);
  }
  throw std::invalid_argument("unknown name '" + s + "' (" + known + ")");
}

// Checks `given` against `reference` (the JSON of a config): every key of an object must be one of the
// reference's, every value of the reference's JSON type (an integer for an integer field, a number for a
// floating-point one, ...), recursively into objects and array elements. Throws std::invalid_argument
// "<source>: <field path>: <problem>".
void check_config_keys_and_types(const nlohmann::json& given, const nlohmann::json& reference,
                                 const std::string& source);
// Writes patch into target, key by key into objects (a nested config given in part keeps the rest).
void merge_config_json(nlohmann::json* target, const nlohmann::json& patch);
// Whether every value patch gives (key by key into objects) is the one `full` holds.
bool config_json_agrees(const nlohmann::json& patch, const nlohmann::json& full);

// The config that `j` describes on top of `base` (keys j lacks keep base's values). Strict, see above;
// values that do not survive the conversion (an unknown enum name, an integer out of range) are errors naming
// the field too.
template <class T>
T read_config(const nlohmann::json& j, const std::string& source, const T& base = T{}) {
  const nlohmann::json reference = base;
  check_config_keys_and_types(j, reference, source);
  nlohmann::json merged = reference;
  for (const auto& item : j.items()) {
    nlohmann::json probe = reference;
    merge_config_json(&probe[item.key()], item.value());
    try {
      const nlohmann::json back = probe.template get<T>();
      if (!config_json_agrees(item.value(), back.at(item.key())))
        throw std::invalid_argument("value " + item.value().dump() + " is out of range (it reads as " +
                                    back.at(item.key()).dump() + ")");
    } catch (const std::exception& e) {
      throw std::invalid_argument(source + ": " + item.key() + ": " + e.what());
    }
  }
  merge_config_json(&merged, j);
  return merged.template get<T>();
}

// One line, from the JSON: "key=value key=value ..." (nested configs as parent.key=value), for start-up logs.
std::string describe_json(const nlohmann::json& j);

template <class T, class = decltype(nlohmann::json(std::declval<const T&>()))>
std::string describe(const T& config) {
  return describe_json(nlohmann::json(config));
}

}  // namespace andp
