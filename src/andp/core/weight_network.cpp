#include "andp/core/weight_network.hpp"

#include <stdexcept>
#include <string>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"

namespace andp {

std::unique_ptr<WeightNetwork> weight_network_from_json(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("kind") || !j["kind"].is_string())
    throw std::runtime_error("weight network json: field 'kind' is missing or not a string");
  const std::string kind = j["kind"].get<std::string>();
  // Parsers may throw nlohmann or std::invalid_argument errors: report them all as runtime_error with the
  // kind.
  try {
    if (kind == "mlp") return std::make_unique<Mlp>(Mlp::from_json(j));
    if (kind == "cnn") return std::make_unique<Cnn>(Cnn::from_json(j));
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error("weight network json (kind '" + kind + "'): " + e.what());
  }
  throw std::runtime_error("weight network json: unknown kind '" + kind + "' (expected \"mlp\" or \"cnn\")");
}

}  // namespace andp
