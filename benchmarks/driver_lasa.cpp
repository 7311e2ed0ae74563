// LASA handwriting benchmark: ANDP, SEDS, LPV-DS and the behaviour-cloning baseline on the user's copy of the
// data set (it may not be redistributed; lasa.hpp says where to get it), under the two protocols of the
// literature:
//  - LPV-DS (Figueroa & Billard 2018): the 26 single-pattern shapes, demos 1-4 train / 5-7 test, positions
//    and stored velocities subsampled x2; mean RMSE / e-dot / DTWD on the test demos beside the published
//    anchors. DTWD: Euler rollout from sample 20 of the subsampled test demo, dt 0.01 s, <= 3000 steps,
//    stopping within 0.1 of the target, unnormalised DTW (no window) against the whole subsampled demo.
//    RMSE, e-dot and DTWD were checked line by line against the LPV-DS evaluation scripts
//    (nbfigueroa/ds-opt): the same per-point RMS over dimensions, |1 - cos|, DTW recursion and Euclidean
//    cost, sample, step and start. One difference: ds-opt ends the three test rollouts together once every
//    velocity component of the last 4 steps is below 0.1; here each ends within 0.1 of the target. For
//    converging rollouts the tail this adds or drops costs at most ~0.1 per point (under 1 % of DTWD); a
//    rollout that stalls far from the target is another matter, so 'DTWD (ds-opt stop)' is ds-opt's rule.
//  - Recipe selection (--cv): 4-fold cross-validation inside the training demos 1-4; 5-7 are never read.
//  - ANDP journal: all 35 ways of choosing 4 training demos of 7 (split 0 = demos 1-4 is the LPV-DS split),
//    SEDS error on the 3 held-out demos.
// Jobs are (shape, split, method), so --shard i/n spreads them over a job array. BendedLine, Leaf_1 and
// DoubleBendedLine (distance to the target grows along the demos: no quadratic Lyapunov function follows
// them) are reported separately and left out of the "QLF-compatible" means; the published anchors are means
// over all 26.
//
// Without the data the driver exits with status 77 (the "skipped" convention of ctest / automake) and says
// where to get it. --write-synthetic DIR writes synthetic shapes in the LASA MAT format under LASA names,
// so the whole pipeline can be tried (and is tested) without the data; numbers on them are not LASA numbers.
//
// The pieces live in benchmarks/lasa/ (see lasa_driver.hpp); this file holds the command line and the spec.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

#include "lasa/lasa_driver.hpp"

namespace andp::bench::lasa_driver {
namespace {

// The driver's own options as given on the command line (0, -1 or empty: the default).
struct CommandLine {
  std::string data, write_dir, shapes, methods, recipe_path;
  int splits = 0, seeds = 0, convergence_starts = -1;
  bool cv = false;
};

void add_options(CLI::App& app, CommandLine& c) {
  app.add_option("--data", c.data, "The data set's DataSet/ folder (default: $ANDP_LASA_DIR)");
  app.add_option("--shapes", c.shapes,
                 "Comma-separated shapes (default: the 26 single-pattern ones; quick: 2)");
  app.add_option("--splits", c.splits,
                 "Number of the 35 train/test splits, in order (default 1, the LPV-DS split; 35: the "
                 "ANDP-journal protocol in full)")
      ->check(CLI::Range(1, 35));
  app.add_option("--seeds", c.seeds,
                 "Training seeds per fit (default 5; quick and --cv 1); tables report the spread over them")
      ->check(CLI::Range(1, 100));
  app.add_option("--convergence-starts", c.convergence_starts,
                 "ANDP: random starts (3x the data's box) of the time-to-converge statistic (default 10000, "
                 "quick 500; 0 = off)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--methods", c.methods, "Comma-separated methods (default: andp,seds,lpvds,bc,dmp)");
  app.add_option(
      "--recipe", c.recipe_path,
      "JSON file overriding the recipe: {\"learner\": {...}, \"trainer\": {...}} (fields as written "
      "in the results' config)");
  app.add_flag("--cv", c.cv,
               "Recipe selection: 4-fold cross-validation inside the training demos 1-4 (never reads 5-7)");
  app.add_option("--write-synthetic", c.write_dir,
                 "Write synthetic shapes in the LASA format into this folder and exit (to try the driver)");
}

// The value of --data (either spelling), else $ANDP_LASA_DIR.
std::string find_data_arg(int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--data" && k + 1 < argc) return argv[k + 1];
    if (a.rfind("--data=", 0) == 0) return a.substr(7);
  }
  const char* env = std::getenv("ANDP_LASA_DIR");
  return env ? env : "";
}

// --shapes, else in quick mode the first 2 single-pattern shapes present, else the 26; every one must be
// in the folder.
std::vector<std::string> select_shapes(const std::string& arg, bool quick, const lasa::Folder& folder) {
  std::vector<std::string> shapes;
  if (!arg.empty()) {
    std::stringstream ss(arg);
    for (std::string n; std::getline(ss, n, ',');)
      if (!n.empty()) shapes.push_back(n);
  } else if (quick) {
    for (const auto& n : lasa::single_pattern_names())
      if (std::count(folder.names.begin(), folder.names.end(), n) && shapes.size() < 2) shapes.push_back(n);
  } else {
    shapes = lasa::single_pattern_names();
  }
  std::string missing;
  for (const auto& n : shapes)
    if (!std::count(folder.names.begin(), folder.names.end(), n))
      missing += (missing.empty() ? "" : ", ") + n;
  if (!missing.empty() || shapes.empty())
    throw std::runtime_error(folder.dir + ": shape file(s) missing: " +
                             (missing.empty() ? "(none selected)" : missing) + ". " + lasa::data_help());
  return shapes;
}

std::vector<std::string> parse_methods(const std::string& arg) {
  std::vector<std::string> methods;
  std::stringstream ss(arg);
  for (std::string n; std::getline(ss, n, ',');) {
    if (!std::count(table_methods().begin(), table_methods().end(), n))
      throw std::runtime_error("--methods: unknown method '" + n +
                               "' (expected andp, seds, lpvds, bc or dmp)");
    methods.push_back(n);
  }
  return methods;
}

Settings make_settings(const CommandLine& c, const DriverOptions& o, const lasa::Folder& folder) {
  Settings s;
  s.shapes = select_shapes(c.shapes, o.quick, folder);
  if (c.splits > 0) s.splits = c.splits;
  s.cv = c.cv;
  s.seeds = c.seeds > 0 ? c.seeds : (o.quick || c.cv ? 1 : s.seeds);
  s.convergence_starts = c.convergence_starts >= 0 ? c.convergence_starts : (o.quick ? 500 : 10000);
  if (c.cv) {
    if (c.splits > 0)
      throw std::runtime_error("--cv and --splits exclude each other (--cv runs the 4 folds)");
    s.splits = 4;
  }
  if (!c.methods.empty()) s.methods = parse_methods(c.methods);
  s.recipe = standard_recipe(o.quick);
  if (!c.recipe_path.empty())
    s.recipe = recipe_from_json(read_json_file(c.recipe_path), s.recipe, c.recipe_path);
  return s;
}

DriverSpec make_spec(const lasa::Folder& folder, const Settings& s, const DriverOptions& o) {
  DriverSpec spec;
  spec.name = "lasa";
  spec.title = "LASA handwriting data set: ANDP, SEDS, LPV-DS, behaviour cloning and a DMP";
  spec.config = settings_json(s);
  spec.config["quick"] = o.quick;
  spec.num_jobs = static_cast<int>(s.shapes.size()) * s.splits * static_cast<int>(s.methods.size()) * s.seeds;
  // A fit's record depends only on its job index (the training seed comes from the split and the seed
  // index), and each shard reads only its jobs' shapes: scripts/bench.sh runs one shard per core.
  spec.may_shard = true;
  const uint64_t seed = o.seed;
  auto shapes = std::make_shared<std::map<std::string, DemoSet>>();
  spec.setup = [folder, s, shapes](const std::vector<int>& jobs) {
    *shapes = load_shapes(folder, s, jobs);
    return nlohmann::json();
  };
  spec.run_job = [folder, shapes, s, seed, &o](int job) { return run_job(folder, *shapes, s, o, seed, job); };
  spec.summarize = [s, folder](const std::vector<nlohmann::json>& records, const nlohmann::json&,
                               Report& report) {
    summarize(s, records, report);
    report.add_note("Data: " + folder.dir +
                    " (the user's copy; the LASA data set is not part of this project).");
  };
  return spec;
}

// What runs before the harness: --write-synthetic, and the check that the data is there (its absence is a
// skip, 77, not a failure). Returns the exit code, or -1 to go on.
int before_the_harness(int argc, char** argv) {
  for (int k = 1; k + 1 < argc; ++k)
    if (std::string(argv[k]) == "--write-synthetic") {
      try {
        return write_synthetic(argv[k + 1]);
      } catch (const std::exception& e) {
        std::cerr << argv[0] << ": error: " << e.what() << "\n";
        return 1;
      }
    }
  bool help = false;
  for (int k = 1; k < argc; ++k)
    help = help || std::string(argv[k]) == "--help" || std::string(argv[k]) == "-h";
  if (help) return -1;
  try {
    lasa::open_folder(find_data_arg(argc, argv));
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": skipped: " << e.what() << "\n";
    return 77;
  }
  return -1;
}

}  // namespace
}  // namespace andp::bench::lasa_driver

int main(int argc, char** argv) {
  using namespace andp::bench;
  using namespace andp::bench::lasa_driver;
  if (const int code = before_the_harness(argc, argv); code >= 0) return code;
  CLI::App app{
      "LASA handwriting benchmark: ANDP, SEDS, LPV-DS and behaviour cloning under the LPV-DS and "
      "ANDP-journal "
      "protocols (needs the user's copy of the data set)"};
  DriverOptions options;
  CommandLine cmd;
  add_options(app, cmd);
  return run_driver(argc, argv, app, options, [&](const DriverOptions& o) {
    if (cmd.data.empty()) cmd.data = find_data_arg(0, nullptr);
    const andp::lasa::Folder folder = andp::lasa::open_folder(cmd.data);
    return make_spec(folder, make_settings(cmd, o, folder), o);
  });
}
