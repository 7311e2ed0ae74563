#include <algorithm>
#include <filesystem>
#include <iostream>

#include "andp/data/synthetic_shapes.hpp"
#include "lasa/lasa_driver.hpp"

namespace andp::bench::lasa_driver {
namespace {

// The 35 ways of choosing 4 of the 7 demos (indices 0..6), lexicographic: split 0 = {0, 1, 2, 3}.
std::vector<std::vector<int>> all_splits() {
  std::vector<std::vector<int>> out;
  for (int a = 0; a < 7; ++a)
    for (int b = a + 1; b < 7; ++b)
      for (int c = b + 1; c < 7; ++c)
        for (int d = c + 1; d < 7; ++d) out.push_back({a, b, c, d});
  return out;
}

const std::string& shape_of(const Settings& s, int job) {
  return s.shapes[job / (s.seeds * static_cast<int>(s.methods.size()) * s.splits)];
}

}  // namespace

nlohmann::json settings_json(const Settings& s) {
  return {
      {"shapes", s.shapes},
      {"splits", s.splits},
      {"seeds", s.seeds},
      {"convergence_starts", s.convergence_starts},
      {"subsample", kSubsample},
      {"methods", s.methods},
      {"cross_validation", s.cv},
      {"recipe", to_json(s.recipe)},
      {"dtwd", {{"start_sample", 20}, {"dt", 0.01}, {"max_steps", 3000}, {"stop_radius", 0.1}}},
      {"dtwd_dsopt",
       {{"start_sample", 20}, {"dt", 0.01}, {"max_steps", 3000}, {"velocity_tol", 0.1}, {"still_steps", 4}}}};
}

JobKey job_key(const Settings& s, uint64_t base_seed, int job) {
  const int methods = static_cast<int>(s.methods.size());
  const int rep = job % s.seeds, rest = job / s.seeds;
  const int method = rest % methods, split = (rest / methods) % s.splits;
  const uint64_t train_seed = base_seed + static_cast<uint64_t>(split) + 1000 * static_cast<uint64_t>(rep);
  return {shape_of(s, job), s.methods[method], split, rep, train_seed};
}

SplitDemos split_demos(const DemoSet& all, const Settings& s, int split) {
  std::vector<int> train_idx = all_splits()[split], test_idx;
  if (s.cv) {
    train_idx = {0, 1, 2, 3};
    train_idx.erase(train_idx.begin() + split);
    test_idx = {split};
  }
  DemoSet train = all, test = all;
  train.demos.clear();
  test.demos.clear();
  for (int k = 0; k < 7; ++k) {
    if (std::count(train_idx.begin(), train_idx.end(), k))
      train.demos.push_back(all.demos[k]);
    else if (!s.cv || std::count(test_idx.begin(), test_idx.end(), k))
      test.demos.push_back(all.demos[k]);
  }
  return {train_idx, train, test};
}

std::map<std::string, DemoSet> load_shapes(const lasa::Folder& folder, const Settings& s,
                                           const std::vector<int>& jobs) {
  std::map<std::string, DemoSet> shapes;
  for (const int job : jobs) {
    const std::string& name = shape_of(s, job);
    if (!shapes.count(name))
      shapes[name] = lasa::subsample(lasa::load_shape(folder.path(name)).demos, kSubsample);
  }
  return shapes;
}

int write_synthetic(const std::string& dir) {
  std::filesystem::create_directories(dir);
  const std::pair<const char*, const char*> shapes[] = {
      {"Angle", "angle"}, {"CShape", "c_shape"}, {"Sine", "sine"}};
  for (const auto& [lasa_name, synthetic] : shapes) {
    ShapeConfig cfg;
    cfg.name = synthetic;
    cfg.demos = 7;
    cfg.samples = 1000;
    cfg.seed = 7;
    const std::string path = dir + "/" + lasa_name + ".mat";
    lasa::save_shape(path, make_synthetic_shape(cfg));
    std::cout << "wrote " << path << " (synthetic '" << synthetic << "', NOT LASA data)\n";
  }
  return 0;
}

}  // namespace andp::bench::lasa_driver
