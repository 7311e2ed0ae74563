#pragma once
// The 2-D benchmark on synthetic shapes (benchmarks/driver_shapes_2d.cpp), split along its concepts:
//   setup.cpp    the settings (full or quick), their JSON and the list of jobs
//   job.cpp      one job: a shape's demos, the method's fit, its scores, the field figure of seed 0
//   metrics.cpp  what a fit is scored by: demo metrics, the certificate's matrices, rollouts from far starts
//   summary.cpp  the tables, the metrics CI guards and the figures
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/eval/certificate.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"
#include "support/driver.hpp"
#include "support/results.hpp"

namespace andp::bench::shapes_2d {

struct Job {
  std::string shape, method;
  int seed;
};

// The seed of run `index` (its demos and its training) from the driver's base seed.
inline uint64_t run_seed(uint64_t base, int index) { return base + 1000 * static_cast<uint64_t>(index); }

struct Settings {
  std::vector<std::string> shapes;
  // "andp_eps0.01": the same ANDP with a 10x lower floor on its convergence rate, to measure what the
  // default eps_fraction (0.1) buys far from the data and costs on it.
  std::vector<std::string> methods = {"andp", "andp_eps0.01", "bc", "seds", "lpvds", "dmp"};
  int seeds = 5;  // training seeds per shape (and method): a result must hold on each
  int far_starts = 500;
  double far_horizon = 40.0;  // s: 10x a demo's duration
  LearnerConfig learner;
  TrainerConfig trainer;
  SedsConfig seds;
  LpvdsConfig lpvds;
  DmpConfig dmp;
  int seds_subsample = 2;  // SEDS and LPV-DS fit every 2nd sample, as in the LPV-DS protocol
};

// The settings of a run (quick: CI-sized), with the recipe the LASA and stability-sweep drivers use.
Settings make_settings(bool quick);
nlohmann::json settings_json(const Settings& s);
// Every (shape, seed, method), method fastest.
std::vector<Job> make_jobs(const Settings& s);

// Trains job.method on 4 demos of job.shape and scores it (the record the summary reads); seed 0 also draws
// the field into o.out_dir.
nlohmann::json run_job(const Settings& s, const Job& job, const DriverOptions& o);

// The scores of a fit (metrics.cpp).
nlohmann::json score_json(const EvaluationReport& r);
// What the certificate says of a fit's matrices (ANDP, LPV-DS) or SEDS's feasibility, as the record's
// "extra"; lyapunov_factor: R of V = |R (x - x*)|^2 (empty: |x - x*|^2).
nlohmann::json stability_extras(const MethodFit& fit, Mat& lyapunov_factor);
// Rollouts from s.far_starts random starts in a box 3x the data's extent. A LiftedField (a DMP) starts at
// lift(x0) and is scored on its positions: converged at the end, and V = |x - x*|^2 never increasing.
StabilityCheck far_check(const Settings& s, VelocityField& policy, const Mat& x, const Vec& attractor,
                         uint64_t seed, const Mat& lyapunov_factor);

void summarize(const Settings& s, uint64_t base_seed, const std::vector<nlohmann::json>& records,
               Report& report);

}  // namespace andp::bench::shapes_2d
