#pragma once
// Model files: one versioned, self-describing JSON document per trained policy (dimensions, network,
// normalisation, attractor, every parameter, the training configuration and provenance). Doubles are written
// in shortest round-trip form, so save -> load is bit-exact. Every field is validated on load; errors name
// the file and the field.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/andp_model.hpp"
#include "andp/bc_model.hpp"
#include "andp/seds.hpp"

namespace andp {

inline constexpr const char* kModelFormat = "andp-model";
inline constexpr int kModelFormatVersion = 1;

struct ModelFile {
  std::string kind;                      // "andp", "bc" or "seds"
  std::shared_ptr<AndpModel> andp;       // set when kind == "andp"
  std::shared_ptr<BcModel> bc;           // set when kind == "bc"
  std::shared_ptr<SedsModel> seds;       // set when kind == "seds" (field "seds": SedsModel::to_json())
  std::vector<std::string> state_names;  // optional, from the demo file's header
  nlohmann::json training;               // learner/trainer configs, data source, result summary
  nlohmann::json provenance;             // git revision, machine, time

  int state_dim() const;
  int controlled_dim() const;
  Vec attractor() const;
  // A fresh policy (own workspace) for the control loop: AndpStatePolicy, BcPolicy or SedsPolicy. ANDP models
  // need a state network (not a CNN).
  std::unique_ptr<VelocityField> make_policy() const;
};

void save_model(const std::string& path, const ModelFile& model);  // atomic
ModelFile load_model(const std::string& path);
nlohmann::json model_to_json(const ModelFile& model);
ModelFile model_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace andp
