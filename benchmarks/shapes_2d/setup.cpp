#include "shapes_2d/shapes_2d.hpp"

#include "andp/data/synthetic_shapes.hpp"
#include "support/recipe.hpp"

namespace andp::bench::shapes_2d {

Settings make_settings(bool quick) {
  Settings s;
  s.shapes = synthetic_shape_names();
  // The same fits as the LASA and stability-sweep drivers (support/recipe.hpp).
  const Recipe recipe = standard_recipe(quick);
  s.learner = recipe.learner;
  s.trainer = recipe.trainer;
  s.seds = recipe.seds;
  s.lpvds = recipe.lpvds;
  s.dmp = recipe.dmp;
  if (quick) {
    s.shapes = {"angle", "sine"};
    s.seeds = 1;
    s.far_starts = 100;
  }
  return s;
}

nlohmann::json settings_json(const Settings& s) {
  return {
      {"shapes", s.shapes},
      {"methods", s.methods},
      {"seeds", s.seeds},
      {"far_starts", s.far_starts},
      {"far_horizon_s", s.far_horizon},
      {"learner", nlohmann::json(s.learner)},
      {"trainer", nlohmann::json(s.trainer)},
      {"seds",
       {{"components", s.seds.components}, {"max_evals", s.seds.max_evals}, {"subsample", s.seds_subsample}}},
      {"lpvds", nlohmann::json(s.lpvds)},
      {"dmp", nlohmann::json(s.dmp)},
      {"demos", {{"train", 4}, {"test", 3}, {"samples", 1000}, {"duration_s", 4.0}}}};
}

std::vector<Job> make_jobs(const Settings& s) {
  std::vector<Job> jobs;
  for (const auto& shape : s.shapes)
    for (int seed = 0; seed < s.seeds; ++seed)
      for (const auto& m : s.methods) jobs.push_back({shape, m, seed});
  return jobs;
}

}  // namespace andp::bench::shapes_2d
