// Pouring with particles (ANDP paper, "Physical Robot Experiment", simulated in MuJoCo): a 6-D pose ANDP
// (position + orientation relative to the attractor, andp/data/orientation.hpp) learned from three scripted
// "human-like" pouring demonstrations drives the Panda's task-space twist controller at 100 Hz. Protocol:
// 10 replicates from seeded random joint configurations around the demo starts (the paper's protocol) and a
// wider sweep of 50, each scored by the % of spheres that end in the bowl; the behaviour-cloning baseline
// (same network, no DS structure) runs from the same starts. Percentiles are numpy-linear.
//
// Jobs: [0, R) ANDP protocol, [R, 2R) BC protocol, [2R, 2R+S) ANDP sweep, [2R+S, 2R+2S) BC sweep, then the
// video of ANDP protocol replicate 1 (unless --no-video). The harness's setup regenerates the
// (deterministic) demonstrations and models once per process, so shards agree.
//
// The pieces live in benchmarks/pouring/ (see pouring.hpp); this file holds the command line and the jobs.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "pouring/pouring.hpp"
#include "support/driver.hpp"
#include "support/saved_models.hpp"

using namespace andp::bench::pouring;

int main(int argc, char** argv) {
  CLI::App app{"Pouring with particles: 6-D pose ANDP vs BC, % of spheres in the bowl"};
  andp::bench::DriverOptions options;
  Settings cli;
  int particles = 0, replicates = -1, sweep = -1, epochs = 0;
  double require_fraction = -1;
  bool require_converged = false, no_video = false;
  app.add_option("--particles", particles, "Spheres in the cup (default 30, quick 12)");
  app.add_option("--replicates", replicates, "Protocol replicates (default 10, quick 2)");
  app.add_option("--sweep", sweep, "Wide-start sweep replicates (default 50, quick 0)");
  app.add_option("--epochs", epochs, "Adam epochs (default 2000, quick 150)");
  app.add_option("--chart", cli.chart, "Orientation coordinates: rotation_vector or euler_xyz")
      ->capture_default_str();
  double converge_mm = 0;
  app.add_option("--converge-mm", converge_mm, "Position tolerance of 'converged' (default 5 mm)");
  app.add_flag("--no-video", no_video, "Skip the video of replicate 0");
  app.add_option(
      "--require-fraction", require_fraction,
      "Exit 1 unless every ANDP protocol replicate puts at least this fraction in the bowl (tests)");
  app.add_flag("--require-converged", require_converged,
               "Exit 1 unless every ANDP rollout converges (tests)");

  std::shared_ptr<Shared> shared;  // built by the harness's setup
  bool checks_ok = true;
  const int rc = andp::bench::run_driver(argc, argv, app, options, [&](const andp::bench::DriverOptions& o) {
    Settings s = cli;
    s.quick = o.quick;
    s.seed = o.seed;
    if (o.quick) {
      s.particles = 12;
      s.replicates = 2;
      s.sweep = 0;
      s.epochs = 400;
    }
    if (particles > 0) s.particles = particles;
    if (replicates >= 0) s.replicates = replicates;
    if (sweep >= 0) s.sweep = sweep;
    if (epochs > 0) s.epochs = epochs;
    if (converge_mm > 0) s.converge_position = converge_mm / 1000;
    s.video = !no_video && s.replicates > 0;
    andp::orientation_chart_from_string(s.chart);  // validate early
    andp::bench::DriverSpec spec;
    spec.name = "pouring";
    spec.title = "Pouring with particles: 6-D pose ANDP (simulated Panda, MuJoCo 2.2.2)";
    spec.config = to_json(s);
    const int R = s.replicates, S = s.sweep;
    const int replicate_jobs = 2 * R + 2 * S;
    spec.num_jobs = replicate_jobs + (s.video ? 1 : 0);
    spec.may_shard = true;
    // options.out_dir is set (default results/pouring) before setup runs.
    spec.setup = [&, s](const std::vector<int>&) {
      shared = build_shared(s, options.out_dir);
      if (andp::bench::saving_models(options)) {
        // pouring_<method>_seed<k>.json beside pouring_demos.csv, the demos both were trained on.
        const std::string seed = "_seed" + std::to_string(s.seed);
        for (const bool is_andp : {true, false}) {
          std::shared_ptr<andp::Model> model = shared->andp_model;
          if (!is_andp) model = shared->bc_model;
          json training = {{"learner", json(shared->learner)},
                           {"trainer", json(shared->trainer)},
                           {"velocity", json(shared->velocity)},
                           {"data", {{"source", "pouring_demos.csv"}, {"demos", shared->demos.demos.size()}}},
                           {"result", andp::summary_json(is_andp ? shared->andp_result : shared->bc_result)}};
          andp::bench::save_driver_model(
              options, std::string("pouring_") + (is_andp ? "andp" : "bc") + seed,
              andp::bench::driver_model_file(model, shared->train_x, shared->demos.state_names,
                                             std::move(training)));
        }
        andp::bench::save_driver_demos(options, "pouring_demos", shared->demos);
      }
      return setup_record(*shared);
    };
    spec.run_job = [&, R, S](int k) {
      Shared& sh = *shared;
      if (k < R) return run_replicate(sh, true, false, k, true);
      if (k < 2 * R) return run_replicate(sh, false, false, k - R, true);
      if (k < 2 * R + S) return run_replicate(sh, true, true, k - 2 * R, false);
      if (k < 2 * R + 2 * S) return run_replicate(sh, false, true, k - 2 * R - S, false);
      return record_video(sh, options.out_dir);
    };
    spec.summarize = [&, s, replicate_jobs](const std::vector<json>& records, const json& setup,
                                            andp::bench::Report& report) {
      const std::vector<json> replicates(records.begin(), records.begin() + replicate_jobs);
      const json video = s.video ? records.back() : json();
      checks_ok = summarize_pouring(s, setup, replicates, video, require_fraction, require_converged, report);
    };
    return spec;
  });
  if (rc != 0) return rc;
  if (!checks_ok) {
    std::cerr << "driver_sim_pouring: required fraction / convergence not met (see " << options.out_dir
              << "/pouring.md)\n";
    return 1;
  }
  return 0;
}
