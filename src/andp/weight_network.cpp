#include "andp/weight_network.hpp"

#include <stdexcept>

#include "andp/mlp.hpp"

namespace andp {

std::unique_ptr<WeightNetwork> weight_network_from_json(const nlohmann::json& j) {
  const std::string kind = j.at("kind").get<std::string>();
  if (kind == "mlp") return std::make_unique<Mlp>(Mlp::from_json(j));
  throw std::runtime_error("unknown network kind '" + kind + "'");
}

}  // namespace andp
