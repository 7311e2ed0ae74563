#include "support/driver.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/json_file.hpp"
#include "common/run_info.hpp"

namespace andp::bench {
namespace {

std::string shard_file(const std::string& dir, const std::string& name, int i, int n) {
  return dir + "/shards/" + name + ".shard-" + std::to_string(i) + "-of-" + std::to_string(n) + ".json";
}

void parse_shard(const std::string& text, DriverOptions& o) {
  const auto slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    o.shard_index = std::stoi(text.substr(0, slash));
    o.shard_count = std::stoi(text.substr(slash + 1));
  } catch (const std::exception&) {
    throw CLI::ValidationError("--shard", "expected i/n, e.g. 0/4, got '" + text + "'");
  }
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    throw CLI::ValidationError("--shard", "need 0 <= i < n, got '" + text + "'");
}

// argv without the options that say where a run reads and writes and how it is split (--data, --out,
// --save-models, --shard, --merge, --verbose, --describe): what is left defines the experiment.
std::vector<std::string> experiment_options(int argc, char** argv) {
  const std::vector<std::string> with_value = {"--data", "--out", "--save-models", "--shard", "--verbose"};
  std::vector<std::string> out;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--merge" || a == "--describe") continue;
    bool skip = false;
    for (const auto& o : with_value) {
      if (a == o) {
        ++k;  // and its value
        skip = true;
      } else if (a.rfind(o + "=", 0) == 0) {
        skip = true;
      }
    }
    if (!skip) out.push_back(a);
  }
  return out;
}

// The jobs' costs and groups (group index = order of first appearance), validated.
struct CostTable {
  std::vector<double> seconds;  // per job
  std::vector<int> group;       // per job
  std::vector<double> setup;    // per group
  int num_groups() const { return static_cast<int>(setup.size()); }
};

CostTable cost_table(const DriverSpec& spec) {
  CostTable t;
  std::vector<std::string> names;
  for (int k = 0; k < spec.num_jobs; ++k) {
    const DriverSpec::JobCost c = spec.job_cost(k);
    if (!(c.seconds >= 0) || !(c.setup_seconds >= 0))
      throw std::logic_error(spec.name + ": job " + std::to_string(k) + " has a negative or NaN cost");
    const auto it = std::find(names.begin(), names.end(), c.group);
    t.group.push_back(static_cast<int>(it - names.begin()));
    if (it == names.end()) {
      names.push_back(c.group);
      t.setup.push_back(c.setup_seconds);
    }
    t.seconds.push_back(c.seconds);
  }
  return t;
}

// The estimated seconds of the largest shard of a plan (each job's shard): its jobs, plus the setup of every
// group it runs a job of.
double largest_shard(const CostTable& t, const std::vector<int>& shard_of, int shard_count) {
  std::vector<double> load(shard_count, 0.0);
  std::vector<std::set<int>> groups(shard_count);
  for (size_t k = 0; k < shard_of.size(); ++k) {
    load[shard_of[k]] += t.seconds[k];
    if (groups[shard_of[k]].insert(t.group[k]).second) load[shard_of[k]] += t.setup[t.group[k]];
  }
  return *std::max_element(load.begin(), load.end());
}

// Contiguous cuts of the jobs ordered by group: the smallest cap on a shard's seconds that needs at most
// shard_count shards, found by bisection (a cap of 0 gives each job a shard, the total fits in one).
std::vector<int> contiguous_plan(const CostTable& t, int shard_count) {
  const int n = static_cast<int>(t.group.size());
  std::vector<int> order(n);
  for (int k = 0; k < n; ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return t.group[a] < t.group[b]; });
  auto fill = [&](double cap, int* used) {
    std::vector<int> shard_of(n, 0);
    int shard = 0, last_group = -1;
    double load = 0;
    for (const int k : order) {
      double add = t.seconds[k] + (t.group[k] != last_group ? t.setup[t.group[k]] : 0.0);
      if (load > 0 && load + add > cap) {
        ++shard;
        load = 0;
        add = t.seconds[k] + t.setup[t.group[k]];
      }
      load += add;
      last_group = t.group[k];
      shard_of[k] = shard;
    }
    *used = n == 0 ? 0 : shard + 1;
    return shard_of;
  };
  double lo = 0, hi = 0;
  for (int k = 0; k < n; ++k) hi += t.seconds[k] + t.setup[t.group[k]];
  for (int it = 0; it < 100 && hi - lo > 1e-9 * (1 + hi); ++it) {
    const double mid = 0.5 * (lo + hi);
    int used = 0;
    fill(mid, &used);
    (used <= shard_count ? hi : lo) = mid;
  }
  int used = 0;
  return fill(hi, &used);
}

// Whole groups, the costliest first, each to the least loaded shard (no setup paid twice).
std::vector<int> whole_group_plan(const CostTable& t, int shard_count) {
  std::vector<double> group_seconds = t.setup;
  for (size_t k = 0; k < t.group.size(); ++k) group_seconds[t.group[k]] += t.seconds[k];
  std::vector<int> by_cost(t.num_groups());
  for (int g = 0; g < t.num_groups(); ++g) by_cost[g] = g;
  std::stable_sort(by_cost.begin(), by_cost.end(),
                   [&](int a, int b) { return group_seconds[a] > group_seconds[b]; });
  std::vector<double> load(shard_count, 0.0);
  std::vector<int> shard_of_group(t.num_groups(), 0);
  for (const int g : by_cost) {
    const int least = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
    shard_of_group[g] = least;
    load[least] += group_seconds[g];
  }
  std::vector<int> shard_of(t.group.size());
  for (size_t k = 0; k < t.group.size(); ++k) shard_of[k] = shard_of_group[t.group[k]];
  return shard_of;
}

}  // namespace

std::vector<int> shard_jobs(const DriverSpec& spec, int shard_index, int shard_count) {
  std::vector<int> mine;
  if (!spec.job_cost || shard_count == 1) {
    for (int k = shard_index; k < spec.num_jobs; k += shard_count) mine.push_back(k);
    return mine;
  }
  const CostTable t = cost_table(spec);
  // Of the two plans the one whose largest shard is estimated shorter; a tie goes to whole groups.
  const std::vector<int> whole = whole_group_plan(t, shard_count), cut = contiguous_plan(t, shard_count);
  const std::vector<int>& shard_of =
      largest_shard(t, whole, shard_count) <= largest_shard(t, cut, shard_count) ? whole : cut;
  for (int k = 0; k < spec.num_jobs; ++k)
    if (shard_of[k] == shard_index) mine.push_back(k);
  return mine;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The options every driver has; --shard's text is parsed after the command line (parse_shard).
void add_common_options(CLI::App& app, DriverOptions& o, std::string& shard) {
  app.add_flag("--quick", o.quick, "Reduced configuration (CI and scripts/bench.sh --quick)");
  app.add_option("--out", o.out_dir, "Results folder (default: results/<driver>)");
  app.add_option("--seed", o.seed, "Base seed")->capture_default_str();
  app.add_option(
      "--shard", shard,
      "Run only the i-th of n parts of the jobs, e.g. --shard 0/4 (job arrays; --merge joins them)");
  app.add_flag("--merge", o.merge, "Summarise the shard files in <out>/shards and write the report");
  app.add_flag("--describe", o.describe,
               "Print name, title, jobs, may_shard and config as JSON; run nothing");
  app.add_option("--save-models", o.save_models_dir,
                 "Also write every trained model as DIR/<job>.json (andp check/plot/eval read them)");
  app.add_option("--verbose", o.verbose, "0 = quiet, 1 = progress per job, 2 = details")
      ->capture_default_str();
}

// What --describe prints: what scripts/bench.sh and the job-array scripts need to plan a run.
nlohmann::json describe_spec(const DriverSpec& spec) {
  return {{"name", spec.name},
          {"title", spec.title},
          {"num_jobs", spec.num_jobs},
          {"may_shard", spec.may_shard},
          {"config", spec.config}};
}

// Sets the default results folder and creates the folders a run writes into.
void prepare_folders(const DriverSpec& spec, DriverOptions& o) {
  if (o.out_dir.empty()) o.out_dir = std::string(ANDP_SOURCE_DIR) + "/results/" + spec.name;
  std::filesystem::create_directories(o.out_dir);
  // Up front, so an unusable --save-models folder stops the run before any training.
  if (!o.save_models_dir.empty() && !o.merge) std::filesystem::create_directories(o.save_models_dir);
  if (o.verbose)
    std::cerr << "[" << spec.name << "] " << spec.num_jobs << " jobs" << (o.quick ? " (quick)" : "")
              << ", seed " << o.seed << ", config " << spec.config.dump() << "\n";
}

// The records of a run (in job order, null for a job this process did not run) and what goes with them.
struct Records {
  std::vector<nlohmann::json> records;
  nlohmann::json setup;
  nlohmann::json mine = nlohmann::json::array();  // this shard's {"job", "record"} (not at --merge)
  double job_seconds = 0, longest_shard = 0;      // of the shards (only at --merge)
};

// --merge: the records of every shard file of spec in <out>/shards.
Records merge_shards(const DriverSpec& spec, const DriverOptions& o) {
  // Every shard file must be present and agree on the config: a partial merge would be a silent hole.
  Records m;
  m.records.assign(spec.num_jobs, nullptr);
  int n = -1, setup_shard = -1;
  for (const auto& entry : std::filesystem::directory_iterator(o.out_dir + "/shards")) {
    const std::string file = entry.path().string();
    if (file.find("/" + spec.name + ".shard-") == std::string::npos) continue;
    nlohmann::json j;
    try {
      j = read_json_file(file);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("not a valid shard file: ") + e.what());
    }
    if (j.at("config") != spec.config) throw std::runtime_error(file + ": written with a different config");
    if (n >= 0 && j.at("shard_count").get<int>() != n)
      throw std::runtime_error(file + ": shard count differs");
    n = j.at("shard_count").get<int>();
    // A shard without jobs ran no setup; the others' agree (setup depends only on config and seed).
    const int index = j.at("shard_index").get<int>();
    if (!j.value("setup", nlohmann::json()).is_null() && (setup_shard < 0 || index < setup_shard)) {
      m.setup = j.at("setup");
      setup_shard = index;
    }
    m.job_seconds += j.value("wall_seconds", 0.0);
    m.longest_shard = std::max(m.longest_shard, j.value("wall_seconds", 0.0));
    for (const auto& r : j.at("records")) m.records.at(r.at("job").get<int>()) = r.at("record");
  }
  for (int k = 0; k < spec.num_jobs; ++k)
    if (m.records[k].is_null())
      throw std::runtime_error("merge: job " + std::to_string(k) + " is missing from " + o.out_dir +
                               "/shards");
  return m;
}

// Runs setup and the jobs of this shard.
Records run_own_jobs(const DriverSpec& spec, const DriverOptions& o) {
  Records m;
  m.records.resize(spec.num_jobs);
  const std::vector<int> jobs = shard_jobs(spec, o.shard_index, o.shard_count);
  if (spec.setup && (!jobs.empty() || o.shard_count == 1)) m.setup = spec.setup(jobs);
  for (const int k : jobs) {
    const auto tj = std::chrono::steady_clock::now();
    m.records[k] = spec.run_job(k);
    const double s = seconds_since(tj);
    if (o.verbose)
      std::cerr << "[" << spec.name << "] job " << k + 1 << "/" << spec.num_jobs << " done in " << s
                << " s\n";
    m.mine.push_back({{"job", k}, {"record", m.records[k]}});
  }
  return m;
}

// A shard of n > 1 writes its records for --merge instead of a report.
void write_shard_file(const DriverSpec& spec, const DriverOptions& o, const Records& m, double wall) {
  const nlohmann::json j = {{"config", spec.config},
                            {"shard_index", o.shard_index},
                            {"shard_count", o.shard_count},
                            {"wall_seconds", wall},
                            {"provenance", to_json(collect_run_info())},
                            {"setup", m.setup},
                            {"records", m.mine}};
  const std::string file = shard_file(o.out_dir, spec.name, o.shard_index, o.shard_count);
  write_file_atomic(file, j.dump() + "\n");
  std::cout << "wrote " << file << " (" << m.mine.size() << " jobs); run --merge once every shard is done\n";
}

// The summary of every record, with the run's provenance, into <out>/<name>.md and .json.
void write_report(int argc, char** argv, const DriverSpec& spec, const DriverOptions& o, const Records& m,
                  std::chrono::steady_clock::time_point t0) {
  Report report(o.out_dir, spec.name, spec.title, spec.config);
  report.set_seed(o.seed);
  report.set_command(std::filesystem::path(argv[0]).filename().string(), experiment_options(argc, argv));
  spec.summarize(m.records, m.setup, report);
  const double wall = seconds_since(t0);
  // Merged: shards ran side by side (a job array), so the elapsed time is the longest shard's.
  report.set_wall_seconds(o.merge ? m.longest_shard : wall);
  if (o.merge)
    report.add_note("Merged from shards: longest shard " + format_number(m.longest_shard) +
                    " s, all shards together " + format_number(m.job_seconds) + " s.");
  report.write();
  std::cout << "wrote " << o.out_dir << "/" << spec.name << ".md (" << wall << " s)\n";
}

}  // namespace

int run_driver(int argc, char** argv, CLI::App& app, DriverOptions& o,
               const std::function<DriverSpec(const DriverOptions&)>& make_spec) {
  std::string shard;
  add_common_options(app, o, shard);
  try {
    app.parse(argc, argv);
    if (!shard.empty()) parse_shard(shard, o);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    DriverSpec spec = make_spec(o);
    if (o.describe) {
      std::cout << describe_spec(spec).dump() << "\n";
      return 0;
    }
    prepare_folders(spec, o);
    if (o.merge) {
      write_report(argc, argv, spec, o, merge_shards(spec, o), t0);
      return 0;
    }
    const Records mine = run_own_jobs(spec, o);
    if (o.shard_count > 1)
      write_shard_file(spec, o, mine, seconds_since(t0));
    else
      write_report(argc, argv, spec, o, mine, t0);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace andp::bench
