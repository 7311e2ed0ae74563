#pragma once
// The harness every experiment driver runs on. A driver is a list of independent jobs (one training run,
// one rollout, one replicate) plus a summary that turns the jobs' records into tables. The harness gives
// every driver the same command line (--quick, --out, --seed, --shard i/n, --merge), shards jobs for a
// cluster job array, and writes results with their provenance (config, seed, git revision, machine, wall time).
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/results.hpp"

namespace andp::bench {

struct DriverOptions {
  bool quick = false;        // reduced configuration (CI, --quick suite)
  std::string out_dir;       // default: <source>/results/<driver name>
  uint64_t seed = 1;
  int shard_index = 0, shard_count = 1;  // --shard i/n: run jobs with index % n == i
  bool merge = false;        // --merge: summarise the shard files already written, run nothing
  int verbose = 1;
};

struct DriverSpec {
  std::string name;               // file stem of the results, e.g. "shapes_2d"
  std::string title;              // heading of the Markdown report
  nlohmann::json config;          // everything that determines the results (written into every file)
  int num_jobs = 0;
  // Runs job k and returns its record (any JSON object). Must depend only on k, the config and the seed.
  // Jobs may write files (figures) into options.out_dir, which is set (default results/<name>) before
  // the first job runs: capture the options by reference.
  std::function<nlohmann::json(int job)> run_job;
  // Turns all records (in job order) into the report.
  std::function<void(const std::vector<nlohmann::json>& records, Report& report)> summarize;
};

// Parses the common options (plus any the caller added to `app` before), builds the spec, runs the jobs of
// this shard, and either writes the shard's records (n > 1) or the full report. Returns the exit code.
int run_driver(int argc, char** argv, CLI::App& app, DriverOptions& options,
               const std::function<DriverSpec(const DriverOptions&)>& make_spec);

}  // namespace andp::bench
