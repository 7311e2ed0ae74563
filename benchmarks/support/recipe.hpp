#pragma once
// The training recipe the 2-D experiment drivers share (LASA, stability sweep): one place that says how ANDP,
// the behaviour-cloning baseline, SEDS and LPV-DS are trained, so their tables compare the same fits.
#include <chrono>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/data/prepare.hpp"
#include "andp/io/method_data.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/seds/seds.hpp"
#include "common/json_file.hpp"

namespace andp::bench {

// The velocity-field methods (every experiment, the stability sweep among them) ...
inline const std::vector<std::string>& recipe_methods() {
  static const std::vector<std::string> m = {"andp", "seds", "lpvds", "bc"};
  return m;
}
// ... and the tables of motions (LASA, 2-D shapes), which also run the time-indexed DMP.
inline const std::vector<std::string>& table_methods() {
  static const std::vector<std::string> m = {"andp", "seds", "lpvds", "bc", "dmp"};
  return m;
}

struct Recipe {
  LearnerConfig learner;  // the learner's defaults (learner.hpp: the suite's one recipe)
  TrainerConfig trainer;  // the trainer's defaults: Adam then L-BFGS, 10 % validation split, early stopping
  SedsConfig seds;        // 6 components, MSE objective
  LpvdsConfig lpvds;      // the LPV-DS code's EM-GMM + P-QLF settings (lpvds.hpp)
  DmpConfig dmp;          // the DMP paper's gains, 30 bases per dimension (dmp.hpp)
};

// full: the defaults; quick: CI-sized budgets (seconds per fit).
inline Recipe standard_recipe(bool quick) {
  Recipe r;
  if (quick) {
    r.trainer.epochs = 20;
    r.trainer.lbfgs_max_evals = 40;
  }
  r.trainer.checkpoint_every = 0;
  r.seds.components = 6;
  r.seds.max_evals = quick ? 100 : 1000;
  return r;
}

inline nlohmann::json to_json(const Recipe& r) {
  return {{"learner", nlohmann::json(r.learner)},
          {"trainer", nlohmann::json(r.trainer)},
          {"seds", nlohmann::json(r.seds)},
          {"lpvds", nlohmann::json(r.lpvds)},
          {"dmp", nlohmann::json(r.dmp)}};
}

// A recipe file overrides fields of `base`: {"learner": {...}, "trainer": {...}}, each read by the same code
// that writes it (read_config: an unknown or mistyped field is an error naming it), any other key is an
// error.
inline Recipe recipe_from_json(const nlohmann::json& j, Recipe base, const std::string& source) {
  if (!j.is_object()) throw std::runtime_error(source + ": a recipe file holds one JSON object");
  for (const auto& [key, value] : j.items()) {
    if (key == "learner") {
      base.learner = read_config(value, source + ": learner", base.learner);
    } else if (key == "trainer") {
      base.trainer = read_config(value, source + ": trainer", base.trainer);
    } else if (key == "seds") {
      base.seds = read_config(value, source + ": seds", base.seds);
    } else if (key == "lpvds") {
      base.lpvds = read_config(value, source + ": lpvds", base.lpvds);
    } else if (key == "dmp") {
      base.dmp = read_config(value, source + ": dmp", base.dmp);
    } else {
      throw std::runtime_error(source + ": unknown recipe field '" + key +
                               "' (expected learner, trainer, seds, lpvds, dmp)");
    }
  }
  return base;
}

struct Trained {
  std::string method;
  std::shared_ptr<Model> model;
  std::shared_ptr<AndpModel> andp;  // the model, when it is an ANDP (certificates)
  std::shared_ptr<SedsModel> seds;  // the model, when it is SEDS
  std::unique_ptr<VelocityField> policy;
  double seconds = 0;  // wall clock of the fit
  nlohmann::json fit;  // loss / stop reason / feasibility
};

// The recipe as the registry's method configuration, every seed replaced by `seed`.
inline MethodConfig method_config(const Recipe& recipe, uint64_t seed) {
  MethodConfig c;
  c.learner = recipe.learner;
  c.trainer = recipe.trainer;
  c.seds = recipe.seds;
  c.lpvds = recipe.lpvds;
  c.dmp = recipe.dmp;  // deterministic: no seed
  c.learner.seed = c.trainer.seed = c.seds.seed = c.lpvds.seed = seed;
  return c;
}

// Trains `method` (a name of the method registry: andp, bc, seds, lpvds, dmp) on the prepared demos (x,
// their velocities, times and attractor); every seed of the recipe is replaced by `seed`.
inline Trained train_method(const std::string& method, const PreparedData& data, const Recipe& recipe,
                            uint64_t seed) {
  const Method& m = find_method(method);
  Trained t;
  t.method = method;
  const auto t0 = std::chrono::steady_clock::now();
  MethodFit fit = m.train(state_method_data(data), method_config(recipe, seed), nullptr);
  t.model = fit.model;
  t.andp = std::dynamic_pointer_cast<AndpModel>(fit.model);
  t.seds = std::dynamic_pointer_cast<SedsModel>(fit.model);
  t.policy = fit.model->make_policy();
  t.fit = std::move(fit.summary);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

}  // namespace andp::bench
