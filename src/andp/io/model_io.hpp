#pragma once
// Model files: one versioned, self-describing JSON document per trained policy (dimensions, network,
// normalisation, attractor, every parameter, the training configuration and provenance). Doubles are written
// in shortest round-trip form, so save -> load is bit-exact. Every field is validated on load; errors name
// the file and the field. The method's own fields are written and read by the method (Model::write_fields,
// Method::from_fields in method_registry.hpp).
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/model.hpp"

namespace andp {

inline constexpr const char* kModelFormat = "andp-model";
inline constexpr int kModelFormatVersion = 1;

struct ModelFile {
  std::shared_ptr<Model> model;          // any registered method's model
  std::vector<std::string> state_names;  // optional, from the demo file's header
  nlohmann::json training;               // learner/trainer configs, data source, result summary
  nlohmann::json provenance;             // git revision, machine, time

  // The model's, or std::runtime_error "model file holds no model".
  std::string kind() const;
  int state_dim() const;
  int controlled_dim() const;
  Vec attractor() const;
  bool needs_image() const;  // the network reads a camera picture
  // A fresh policy (own workspace) for the control loop: make_policy for state models, make_image_policy
  // for image models; each throws std::runtime_error for the other kind.
  std::unique_ptr<VelocityField> make_policy() const;
  std::unique_ptr<ImageVelocityField> make_image_policy() const;

  // Typed access. as<T>(): the model if it is a T, else nullptr. andp(): the ANDP (certificates, plots);
  // throws std::runtime_error naming the kind for any other model.
  template <typename T>
  std::shared_ptr<T> as() const {
    return std::dynamic_pointer_cast<T>(model);
  }
  std::shared_ptr<AndpModel> andp() const;
};

void save_model(const std::string& path, const ModelFile& model);  // atomic
ModelFile load_model(const std::string& path);
nlohmann::json model_to_json(const ModelFile& model);
ModelFile model_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace andp
