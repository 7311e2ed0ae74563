#pragma once
// The methods, by name: what reads a model file of that kind and what trains one from prepared data. The
// model files (model_io), the command line and the benchmark drivers ask here instead of switching on the
// method. Adding a method: a folder src/andp/methods/<name>/ whose model implements Model (and
// RegressionModel when the trainer fits it), plus one entry in methods() (method_registry.cpp).
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/io/method_data.hpp"
#include "andp/learn/image_learner.hpp"
#include "andp/learn/learner.hpp"
#include "andp/learn/trainer.hpp"
#include "andp/methods/dmp/dmp.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/model.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp {

// Each method reads the parts that concern it (and its seeds from them).
struct MethodConfig {
  LearnerConfig learner;     // andp, bc on states
  ImageLearnerConfig image;  // andp, bc on images
  TrainerConfig trainer;     // andp, bc
  SedsConfig seds;           // seds
  LpvdsConfig lpvds;         // lpvds
  DmpConfig dmp;             // dmp
};

struct MethodFit {
  std::shared_ptr<Model> model;
  std::optional<TrainResult> training;  // set by the methods that the trainer fits
  nlohmann::json summary;               // what a results file records of the fit (losses or MSE, stop reason)
  double seconds = 0;                   // the fit's own timing
};

struct Method {
  std::string name;                       // also the "kind" of its model files
  std::string description;                // one line for help texts
  std::vector<std::string> file_aliases;  // older model-file kinds read by this method
  bool trains_on_images = false;          // accepts MethodData::pixels
  // Reads the method's fields of a model file (Model::write_fields); throws std::runtime_error naming the
  // field.
  std::function<std::shared_ptr<Model>(const nlohmann::json& file, int state_dim, int controlled_dim)>
      from_fields;
  // Throws std::invalid_argument on data the method cannot train on (e.g. images for seds).
  std::function<MethodFit(const MethodData& data, const MethodConfig& config, std::ostream* log)> train;
};

const std::vector<Method>& methods();  // in registration order
// The method of that name or file alias; throws std::invalid_argument listing the names otherwise.
const Method& find_method(const std::string& name);
// "andp, bc or seds": the registered names for messages and help texts.
std::string method_names_text(const std::string& last_separator = " or ");

}  // namespace andp
