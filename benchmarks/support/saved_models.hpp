#pragma once
// --save-models DIR: the drivers write every model they train as an andp model file
// (src/andp/io/model_io.hpp), so `andp check` / `andp plot` / `andp eval` can be run on a benchmark's fit.
// The training section has the fields `andp train` writes (learner, trainer, data source and box, result) as
// far as the driver has them.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/types.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/io/model_io.hpp"
#include "andp/methods/model.hpp"
#include "support/driver.hpp"
#include "support/recipe.hpp"

namespace andp::bench {

// A model file for a fit on the states x (state_dim x M): state_names, provenance, and training = `training`
// plus data.box_lo/box_hi (x's bounding box, which `andp check` samples around) and data.samples.
ModelFile driver_model_file(std::shared_ptr<Model> model, const Mat& x, std::vector<std::string> state_names,
                            nlohmann::json training);

// The configuration section of a fit by `method` (the registry's andp, bc or seds) under mc: learner and
// trainer for the trained networks, seds for SEDS; plus "result" and, if given, "velocity".
nlohmann::json method_training(const std::string& method, const MethodConfig& mc, nlohmann::json result,
                               const nlohmann::json& velocity = nullptr);

// True when the driver runs with --save-models.
inline bool saving_models(const DriverOptions& o) { return !o.save_models_dir.empty(); }

// Writes <save-models dir>/<name>.json atomically (nothing without --save-models). `name` must be a plain
// file stem (letters, digits, '.', '_', '-'): std::invalid_argument otherwise.
void save_driver_model(const DriverOptions& o, const std::string& name, const ModelFile& file);

// Writes <save-models dir>/<name>.csv (andp demo CSV) beside the models, for `andp eval` / `andp plot
// --demos` (nothing without --save-models).
void save_driver_demos(const DriverOptions& o, const std::string& name, const DemoSet& demos);

// A fit of train_method (support/recipe.hpp) under recipe and seed, saved as <name> (nothing without
// --save-models); `data` goes into training.data (source, demos, ...), `velocity` into training.velocity.
void save_trained_model(const DriverOptions& o, const std::string& name, const Trained& t,
                        const Recipe& recipe, uint64_t seed, const Mat& x,
                        const std::vector<std::string>& state_names, nlohmann::json data,
                        const nlohmann::json& velocity = nullptr);

}  // namespace andp::bench
