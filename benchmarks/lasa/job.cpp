#include "lasa/lasa_driver.hpp"

#include <iostream>
#include <limits>
#include <stdexcept>

#include "andp/data/prepare.hpp"
#include "support/convergence.hpp"
#include "support/saved_models.hpp"

namespace andp::bench::lasa_driver {
namespace {

// The fields every record starts with: which job it is and how much it trained on.
nlohmann::json job_fields(const JobKey& key, const PreparedData& data, const DemoSet& test) {
  return {{"shape", key.shape},
          {"split", key.split},
          {"seed_index", key.rep},
          {"train_seed", key.train_seed},
          {"method", key.method},
          {"train_samples", data.x.cols()},
          {"test_demos", static_cast<int>(test.demos.size())}};
}

// The record of a fit that threw: every metric +inf, the message kept.
nlohmann::json failed_fit_record(const JobKey& key, const PreparedData& data, const DemoSet& test,
                                 const std::string& error) {
  const double inf = std::numeric_limits<double>::infinity();
  nlohmann::json rec = job_fields(key, data, test);
  rec.update({{"train_seconds", inf},
              {"seds_error", inf},
              {"rmse", inf},
              {"edot", inf},
              {"dtwd", inf},
              {"dtwd_dsopt", inf},
              {"dtw_per_point", inf},
              {"final_distance", inf},
              {"converged", 0},
              {"rollout_blew_up", false},
              {"fit_error", error}});
  return rec;
}

// --save-models: <shape>_split<k>_seed<r>_<method>.json beside the split's demos (subsampled x2, recorded
// velocities).
void save_fit(const DriverOptions& o, const lasa::Folder& folder, const Settings& s, const JobKey& key,
              const Trained& fit, const PreparedData& data, const SplitDemos& split) {
  const std::string stem = key.shape + "_split" + std::to_string(key.split);
  save_trained_model(o, stem + "_seed" + std::to_string(key.rep) + "_" + key.method, fit, s.recipe,
                     key.train_seed, data.x, split.train.state_names,
                     {{"source", folder.path(key.shape)},
                      {"train_demos", split.train_idx},
                      {"subsample", kSubsample},
                      {"demos_csv", stem + "_train.csv"},
                      {"held_out_csv", stem + "_test.csv"}});
  save_driver_demos(o, stem + "_train", split.train);
  save_driver_demos(o, stem + "_test", split.test);
}

nlohmann::json fit_record(const JobKey& key, const PreparedData& data, const Trained& fit,
                          const TestMetrics& m, const DemoSet& test, const nlohmann::json& convergence) {
  nlohmann::json rec = job_fields(key, data, test);
  rec.update({{"train_seconds", fit.seconds},
              {"seds_error", m.mean.at("seds_error")},
              {"rmse", m.mean.at("velocity_rmse")},
              {"edot", m.mean.at("cosine_error")},
              {"dtwd", m.dtwd},
              {"dtwd_dsopt", m.dtwd_dsopt},
              {"dtw_per_point", m.mean.at("dtw_per_point")},
              {"final_distance", m.mean.at("final_distance")},
              {"converged", m.converged},
              {"rollout_blew_up", m.blew_up},
              {"fit", fit.fit},
              {"convergence", convergence}});
  return rec;
}

}  // namespace

nlohmann::json run_job(const lasa::Folder& folder, const std::map<std::string, DemoSet>& shapes,
                       const Settings& s, const DriverOptions& o, uint64_t seed, int job) {
  const JobKey key = job_key(s, seed, job);
  const DemoSet& all = shapes.at(key.shape);
  if (all.demos.size() != 7)
    throw std::runtime_error(folder.path(key.shape) + ": demos: the protocols need 7 demos, found " +
                             std::to_string(all.demos.size()));
  const SplitDemos split = split_demos(all, s, key.split);
  const PreparedData data = prepare(split.train, 2, std::nullopt);  // the data set's recorded velocities

  Trained fit;
  try {
    fit = train_method(key.method, data, s.recipe, key.train_seed);
  } catch (const std::exception& e) {
    // A failed fit is a result, not a reason to lose the other jobs.
    std::cerr << "[lasa] " << key.shape << " split " << key.split << " " << key.method
              << ": fit failed: " << e.what() << "\n";
    return failed_fit_record(key, data, split.test, e.what());
  }
  if (saving_models(o)) save_fit(o, folder, s, key, fit, data, split);
  // Convergence in useful time (ANDP): from convergence_starts random starts in 3x the training data's box,
  // the time to reach 1 % of its extent, relative to the longest training demo.
  nlohmann::json convergence;
  if (fit.andp && s.convergence_starts > 0)
    convergence = convergence_record(fit.andp, data.x, split.train, s.convergence_starts, 3.0, 1);
  const TestMetrics m = score_on_test(*fit.policy, split.test, data.attractor);
  if (o.verbose > 1)
    std::cerr << "  " << key.shape << " split " << key.split << " " << key.method << ": RMSE "
              << m.mean.at("velocity_rmse") << ", DTWD " << m.dtwd << ", " << fit.seconds << " s\n";
  return fit_record(key, data, fit, m, split.test, convergence);
}

}  // namespace andp::bench::lasa_driver
