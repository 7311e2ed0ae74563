#pragma once
// The harness every experiment driver runs on. A driver is a list of independent jobs (one training run,
// one rollout, one replicate) plus a summary that turns the jobs' records into tables. The harness gives
// every driver the same command line (--quick, --out, --seed, --shard i/n, --merge, --describe,
// --save-models), shards jobs for a cluster job array, and writes results with their provenance (config,
// seed, git revision, machine, wall time).
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/results.hpp"

namespace andp::bench {

struct DriverOptions {
  bool quick = false;   // reduced configuration (CI, --quick suite)
  std::string out_dir;  // default: <source>/results/<driver name>
  uint64_t seed = 1;
  int shard_index = 0, shard_count = 1;  // --shard i/n: run the i-th of n parts (shard_jobs)
  bool merge = false;                    // --merge: summarise the shard files already written, run nothing
  bool describe = false;                 // --describe: print the spec as JSON, run nothing
  // --save-models DIR: every trained model as DIR/<job name>.json (support/saved_models.hpp); empty: off.
  std::string save_models_dir;
  int verbose = 1;
};

struct DriverSpec {
  std::string name;       // file stem of the results, e.g. "shapes_2d"
  std::string title;      // heading of the Markdown report
  nlohmann::json config;  // everything that determines the results (written into every file)
  int num_jobs = 0;
  // Jobs are independent and share no files, so scripts/bench.sh runs the driver as one shard per core and
  // merges (it reads this field with --describe); false: bench.sh runs it as one process. Whatever it says,
  // --shard i/n works for a job array by hand.
  bool may_shard = false;
  // Optional, for wall time only: a job's record never depends on the shard that runs it. What job k costs
  // (estimated seconds) and which group it belongs to: the jobs of a group share what setup builds for them
  // (one model trained per seed), and every shard that runs a job of the group pays the group's setup.
  // With it, of two plans the one whose largest shard is estimated shorter: whole groups, the costliest
  // first, each to the least loaded shard; or contiguous runs of the jobs ordered by group, cut so that the
  // largest shard is shortest (a group split over two shards pays its setup on both). Either way a group
  // is trained on one or two shards, not on all. Without it, shard i runs the jobs k with k % n == i.
  struct JobCost {
    std::string group;
    double setup_seconds = 0;  // of the group, paid once per shard that runs any of its jobs
    double seconds = 1;        // of the job itself
  };
  std::function<JobCost(int job)> job_cost;
  // Optional. Builds what the jobs of this process share (data read once, models trained once, a simulated
  // world) from the indices of the jobs it will run, in order; runs once, before the first job, in every
  // process that runs jobs or writes the report of its own jobs (never at --merge). Returns what the summary
  // needs of it (null if nothing); shard files keep it, so a merge summarises with the lowest shard's.
  std::function<nlohmann::json(const std::vector<int>& jobs)> setup;
  // Runs job k and returns its record (any JSON object). Must depend only on k, the config and the seed.
  // Jobs may write files (figures) into options.out_dir, which is set (default results/<name>) before
  // setup runs: capture the options by reference.
  std::function<nlohmann::json(int job)> run_job;
  // Turns all records (in job order) and setup's result into the report.
  std::function<void(const std::vector<nlohmann::json>& records, const nlohmann::json& setup, Report& report)>
      summarize;
};

// The jobs shard i of n runs, in increasing order (the plan described at DriverSpec::job_cost). Every
// shard computes the same plan from the spec alone, so the shards of a job array agree without talking.
std::vector<int> shard_jobs(const DriverSpec& spec, int shard_index, int shard_count);

// Parses the common options (plus any the caller added to `app` before), builds the spec, runs setup and the
// jobs of this shard, and either writes the shard's records (n > 1) or the full report. --describe prints the
// spec (name, title, num_jobs, may_shard, config) as JSON and runs nothing. Returns the exit code.
int run_driver(int argc, char** argv, CLI::App& app, DriverOptions& options,
               const std::function<DriverSpec(const DriverOptions&)>& make_spec);

}  // namespace andp::bench
