#pragma once
// The LASA handwriting benchmark (benchmarks/driver_lasa.cpp), split along its concepts:
//   setup.cpp    the settings as JSON, what a job index stands for, its train/test demos, the shapes read
//                once, synthetic stand-ins for the data set
//   job.cpp      one job: train a method on a split's demos, score it on the others
//   metrics.cpp  the test-set metrics of one fit (velocity errors, rollouts, DTWD under both stop rules)
//   summary.cpp  the tables: LPV-DS protocol, recipe selection, ANDP-journal protocol, convergence
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/velocity_field.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/lasa/lasa.hpp"
#include "support/driver.hpp"
#include "support/recipe.hpp"
#include "support/results.hpp"

namespace andp::bench::lasa_driver {

constexpr int kSubsample = 2;

struct Settings {
  std::vector<std::string> shapes;
  std::vector<std::string> methods = table_methods();
  // The default is the table results/lasa/ holds (and scripts/bench.sh regenerates): the LPV-DS split over
  // 5 training seeds. --splits 35 runs the ANDP-journal protocol in full (about 50 min on 2 cores).
  int splits = 1;
  int convergence_starts = 10000;  // ANDP: starts of the time-to-converge statistic (0 = off)
  int seeds = 5;  // training seeds per (shape, split, method): seed + split + 1000 r, r = 0..seeds-1
  // Recipe selection: 4-fold cross-validation inside the LPV-DS training demos 1-4 (train on three, score on
  // the fourth); the test demos 5-7 are never read. "splits" are then the 4 folds.
  bool cv = false;
  Recipe recipe;
};

nlohmann::json settings_json(const Settings& s);

// What job k stands for. Jobs are numbered seed fastest, then method, split, shape.
struct JobKey {
  std::string shape, method;
  int split = 0, rep = 0;   // rep: the training seed's index
  uint64_t train_seed = 0;  // base seed + split + 1000 rep
};
JobKey job_key(const Settings& s, uint64_t base_seed, int job);

// A split (or, under --cv, a fold) of a shape's 7 demos.
struct SplitDemos {
  std::vector<int> train_idx;  // indices 0..6 of the training demos
  DemoSet train, test;
};
SplitDemos split_demos(const DemoSet& all, const Settings& s, int split);

// The shapes the given jobs use, each read once (the harness's setup).
std::map<std::string, DemoSet> load_shapes(const lasa::Folder& folder, const Settings& s,
                                           const std::vector<int>& jobs);

// Synthetic stand-ins under LASA names (7 demos x 1000 samples, ~4 s, ending at the origin).
int write_synthetic(const std::string& dir);

// One (shape, split, method, training seed) job: train on the split's 4 demos, score on the other 3.
nlohmann::json run_job(const lasa::Folder& folder, const std::map<std::string, DemoSet>& shapes,
                       const Settings& s, const DriverOptions& o, uint64_t seed, int job);

// The metrics of a fit on the test demos (metrics.cpp).
struct TestMetrics {
  // Means over the test demos: seds_error, velocity_rmse, cosine_error, dtw_per_point, final_distance.
  nlohmann::json mean;
  int converged = 0;      // test rollouts that reached the target
  bool blew_up = false;   // a rollout ran to Inf/NaN: every rollout metric is then +inf
  double dtwd = 0;        // LPV-DS DTWD, each rollout stopping within 0.1 of the target
  double dtwd_dsopt = 0;  // the same with ds-opt's stop rule
};
TestMetrics score_on_test(VelocityField& policy, const DemoSet& test, const Vec& attractor);

void summarize(const Settings& s, const std::vector<nlohmann::json>& records, Report& report);

}  // namespace andp::bench::lasa_driver
