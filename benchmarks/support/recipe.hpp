#pragma once
// The training recipe the 2-D experiment drivers share (LASA, stability sweep): one place that says how ANDP,
// the behaviour-cloning baseline and SEDS are trained, so their tables compare the same fits.
#include <chrono>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/learn/learner.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp::bench {

inline const std::vector<std::string>& recipe_methods() {
  static const std::vector<std::string> m = {"andp", "seds", "bc"};
  return m;
}

struct Recipe {
  LearnerConfig learner;  // the learner's defaults (learner.hpp: the suite's one recipe)
  TrainerConfig trainer;  // the trainer's defaults: Adam then L-BFGS, 10 % validation split, early stopping
  SedsConfig seds;        // 6 components, MSE objective
};

// full: the defaults; quick: CI-sized budgets (seconds per fit).
inline Recipe standard_recipe(bool quick) {
  Recipe r;
  if (quick) {
    r.trainer.epochs = 20;
    r.trainer.lbfgs_max_evals = 40;
  }
  r.trainer.log_every = 0;
  r.seds.components = 6;
  r.seds.max_evals = quick ? 100 : 1000;
  return r;
}

inline nlohmann::json to_json(const Recipe& r) {
  return {{"learner", nlohmann::json(r.learner)},
          {"trainer", nlohmann::json(r.trainer)},
          {"seds", nlohmann::json(r.seds)}};
}

inline nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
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
    } else {
      throw std::runtime_error(source + ": unknown recipe field '" + key + "' (expected learner, trainer)");
    }
  }
  return base;
}

struct Trained {
  std::string method;
  std::shared_ptr<AndpModel> andp;  // set for "andp"
  std::shared_ptr<BcModel> bc;      // set for "bc"
  std::shared_ptr<SedsModel> seds;  // set for "seds"
  std::unique_ptr<VelocityField> policy;
  double seconds = 0;  // wall clock of the fit
  nlohmann::json fit;  // loss / stop reason / feasibility
};

// Trains `method` ("andp", "seds" or "bc") on x (2 x M states) / xdot (velocities) towards `attractor`; every
// seed of the recipe is replaced by `seed`.
// What a results file records of one fit.
inline nlohmann::json fit_summary(const TrainResult& r) {
  return {{"train_loss", r.train_loss}, {"validation_loss", r.validation_loss}, {"stop", r.stop_reason}};
}

inline Trained train_method(const std::string& method, const Mat& x, const Mat& xdot, const Vec& attractor,
                            const Recipe& recipe, uint64_t seed) {
  LearnerConfig lc = recipe.learner;
  TrainerConfig tc = recipe.trainer;
  SedsConfig sc = recipe.seds;
  lc.seed = tc.seed = sc.seed = seed;
  Trained t;
  t.method = method;
  const auto t0 = std::chrono::steady_clock::now();
  if (method == "andp") {
    auto learned = train_andp(x, xdot, attractor, lc, tc, nullptr);
    t.andp = learned.model;
    t.policy = std::make_unique<AndpStatePolicy>(t.andp);
    t.fit = fit_summary(learned.result);
  } else if (method == "bc") {
    auto learned = train_bc(x, xdot, attractor, lc, tc, nullptr);
    t.bc = learned.model;
    t.policy = std::make_unique<BcPolicy>(t.bc);
    t.fit = fit_summary(learned.result);
  } else if (method == "seds") {
    SedsResult r;
    t.seds = std::make_shared<SedsModel>(SedsModel::fit(x, xdot, attractor, sc, &r));
    t.policy = std::make_unique<SedsPolicy>(t.seds);
    t.fit = {{"train_mse", r.final_mse},
             {"feasible", r.feasible},
             {"stop", r.stop_reason},
             {"evaluations", r.evaluations}};
  } else {
    throw std::invalid_argument("unknown method '" + method + "' (expected andp, seds or bc)");
  }
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

}  // namespace andp::bench
