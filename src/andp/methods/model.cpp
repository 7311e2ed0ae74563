#include "andp/methods/model.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/eigen_json.hpp"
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

void RegressionModel::backward_train_inputs(const Vec&, const ConstMatRef&, TrainWorkspace&, double*, MatRef,
                                            MatRef) const {
  throw std::logic_error("this model offers no gradient with respect to its inputs (has_input_gradient)");
}

Vec read_json_vector(const nlohmann::json& j, const std::string& field, int expected_size) {
  if (!j.contains(field)) throw std::runtime_error("missing field '" + field + "'");
  try {
    return json_vector(j.at(field), field, expected_size);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("field ") + e.what());
  }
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
