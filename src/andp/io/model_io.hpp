#pragma once
// Model files: one versioned, self-describing JSON document per trained policy (dimensions, network,
// normalisation, attractor, every parameter, the training configuration and provenance). Doubles are written
// in shortest round-trip form, so save -> load is bit-exact. Every field is validated on load; errors name
// the file and the field.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/methods/seds/seds.hpp"
#include "andp/methods/andp/image_policy.hpp"

namespace andp {

inline constexpr const char* kModelFormat = "andp-model";
inline constexpr int kModelFormatVersion = 1;

struct ModelFile {
  std::string kind;                      // "andp", "bc", "seds" or "cnn_bc"
  std::shared_ptr<AndpModel> andp;       // set when kind == "andp" (state MLP or image CNN network)
  std::shared_ptr<BcModel> bc;           // set when kind == "bc"
  std::shared_ptr<SedsModel> seds;       // set when kind == "seds" (field "seds": SedsModel::to_json())
  std::shared_ptr<CnnBcModel> cnn_bc;    // set when kind == "cnn_bc" (the image baseline)
  std::vector<std::string> state_names;  // optional, from the demo file's header
  nlohmann::json training;               // learner/trainer configs, data source, result summary
  nlohmann::json provenance;             // git revision, machine, time

  int state_dim() const;
  int controlled_dim() const;
  Vec attractor() const;
  // True for models whose network reads an image (an ANDP with a cnn network, or cnn_bc).
  bool needs_image() const;
  // A fresh policy (own workspace) for the control loop, for state models only (AndpStatePolicy, BcPolicy,
  // SedsPolicy): throws std::runtime_error for an image model (use make_image_policy).
  std::unique_ptr<VelocityField> make_policy() const;
  // AndpImagePolicy or CnnBcPolicy; throws std::runtime_error for a state model.
  std::unique_ptr<ImageVelocityField> make_image_policy() const;
};

void save_model(const std::string& path, const ModelFile& model);  // atomic
ModelFile load_model(const std::string& path);
nlohmann::json model_to_json(const ModelFile& model);
ModelFile model_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace andp
