#include "andp/methods/model.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/json_file.hpp"

namespace andp {

void Model::require_state_model() const {
  if (needs_image())
    throw std::runtime_error("model kind '" + kind() +
                             "' with a cnn network needs camera images: it cannot run as a state-only policy "
                             "(use make_image_policy and set_image)");
}

void Model::require_image_model() const {
  if (!needs_image())
    throw std::runtime_error("model kind '" + kind() + "' has no image network: use make_policy");
}

std::vector<double> to_std_vector(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Vec read_json_vector(const nlohmann::json& j, const std::string& field, int expected_size) {
  if (!j.contains(field)) throw std::runtime_error("missing field '" + field + "'");
  const auto& a = j.at(field);
  if (!a.is_array()) throw std::runtime_error("field '" + field + "' must be an array of numbers");
  if (expected_size >= 0 && static_cast<int>(a.size()) != expected_size)
    throw std::runtime_error("field '" + field + "': expected " + std::to_string(expected_size) +
                             " numbers, found " + std::to_string(a.size()));
  Vec v(a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    if (!a[k].is_number() || !std::isfinite(a[k].get<double>()))
      throw std::runtime_error("field '" + field + "[" + std::to_string(k) + "]' is not a finite number");
    v[k] = a[k].get<double>();
  }
  return v;
}

int read_json_int(const nlohmann::json& j, const std::string& field, int lo, int hi) {
  if (!j.is_object() || !j.contains(field)) throw std::runtime_error("missing field '" + field + "'");
  return static_cast<int>(read_json_integer(j.at(field), field, lo, hi));
}

std::unique_ptr<WeightNetwork> read_network_field(const nlohmann::json& file) {
  if (!file.contains("network")) throw std::runtime_error("missing field 'network'");
  try {
    return weight_network_from_json(file.at("network"));
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("field 'network': ") + e.what());
  }
}

}  // namespace andp
