// Pouring with particles (ANDP paper, "Physical Robot Experiment", simulated in MuJoCo): a 6-D pose ANDP
// (position + orientation relative to the attractor, andp/data/orientation.hpp) learned from four scripted
// "human-like" pouring demonstrations (the paper's text says three; its authors' data file holds four) drives
// the Panda's task-space twist controller at 100 Hz. Protocol: 10 replicates from seeded random joint
// configurations around the demo starts (the paper's protocol) and a wider sweep of 50, each scored by the %
// of spheres that end in the bowl; the behaviour-cloning baseline (same network, no DS structure) runs from
// the same starts. Percentiles are numpy-linear.
//
// Training seeds: ANDP and BC are trained once per training seed (--train-seeds, default 5: seeds --seed ..
// --seed + 4) on the same demonstrations, and each runs from the same starts; goals hold only on every seed.
// Jobs, per training seed: [0, R) ANDP protocol, [R, 2R) BC protocol, [2R, 2R+S) ANDP sweep, [2R+S, 2R+2S)
// BC sweep; then the video of the first seed's ANDP protocol replicate 1 (unless --no-video). The harness's
// setup regenerates the (deterministic) demonstrations once per process and trains the seeds of its jobs,
// so shards agree.
//
// The pieces live in benchmarks/pouring/ (see pouring.hpp); this file holds the command line and the jobs.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <memory>

#include "pouring/pouring.hpp"
#include "support/driver.hpp"
#include "support/saved_models.hpp"

using namespace andp::bench::pouring;

namespace {

// The command line's values; an unset one (0 or -1) keeps the default (or the quick run's).
struct PouringOptions {
  Settings cli;
  int particles = 0, demos = 0, replicates = -1, sweep = -1, epochs = 0, train_seeds = 0,
      corrective_copies = -1;
  double corrective_noise = -1;
  uint64_t start_seed = 0;
  double require_fraction = -1;
  bool require_converged = false, no_video = false;
  double converge_mm = 0;
};

void add_pouring_options(CLI::App& app, PouringOptions& p) {
  app.add_option("--particles", p.particles, "Spheres in the cup (default 30, quick 12)");
  app.add_option("--demos", p.demos,
                 "Ablation: demonstrations recorded, the first N of the four starts (default 4)")
      ->check(CLI::Range(1, static_cast<int>(kDemoStarts.size())));
  app.add_option("--replicates", p.replicates, "Protocol replicates (default 10, quick 2)");
  app.add_option("--sweep", p.sweep, "Wide-start sweep replicates (default 50, quick 0)");
  app.add_option("--epochs", p.epochs, "Adam epochs (default 2000, quick 400)");
  app.add_option("--train-seeds", p.train_seeds, "Training seeds, from --seed on (default 5, quick 1)")
      ->check(CLI::Range(1, 50));
  app.add_option("--start-seed", p.start_seed,
                 "Seed of the replicate starts (default: --seed): a validation set apart from the protocol's")
      ->check(CLI::Range(uint64_t{1}, uint64_t{1} << 40));
  app.add_option("--corrective-copies", p.corrective_copies,
                 "Ablation: the learner's corrective copies (default 4)")
      ->check(CLI::Range(0, 16));
  app.add_option("--corrective-noise", p.corrective_noise,
                 "Ablation: their displacement, in the data's std per dimension (default 0.3)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--chart", p.cli.chart, "Orientation coordinates: rotation_vector or euler_xyz")
      ->capture_default_str();
  app.add_option("--converge-mm", p.converge_mm, "Position tolerance of 'converged' (default 5 mm)");
  app.add_flag("--no-video", p.no_video, "Skip the video of replicate 0");
  app.add_option(
      "--require-fraction", p.require_fraction,
      "Exit 1 unless every ANDP protocol replicate puts at least this fraction in the bowl (tests)");
  app.add_flag("--require-converged", p.require_converged,
               "Exit 1 unless every ANDP rollout converges (tests)");
}

// The experiment's settings: the defaults, the quick run's, then what the command line sets.
Settings pouring_settings(const PouringOptions& p, const andp::bench::DriverOptions& o) {
  Settings s = p.cli;
  s.quick = o.quick;
  s.seed = o.seed;
  if (o.quick) {
    s.particles = 12;
    s.replicates = 2;
    s.sweep = 0;
    s.epochs = 400;
    s.train_seeds = 1;
  }
  if (p.train_seeds > 0) s.train_seeds = p.train_seeds;
  if (p.start_seed > 0) s.start_seed = p.start_seed;
  if (p.corrective_copies >= 0) s.corrective_copies = p.corrective_copies;
  if (p.corrective_noise >= 0) s.corrective_noise = p.corrective_noise;
  if (p.particles > 0) s.particles = p.particles;
  if (p.demos > 0) s.demos = p.demos;
  if (p.replicates >= 0) s.replicates = p.replicates;
  if (p.sweep >= 0) s.sweep = p.sweep;
  if (p.epochs > 0) s.epochs = p.epochs;
  if (p.converge_mm > 0) s.converge_position = p.converge_mm / 1000;
  s.video = !p.no_video && s.replicates > 0;
  andp::orientation_chart_from_string(s.chart);  // validate early
  return s;
}

// Ablations of the scene, the chart and the demos write results/<name>/ of their own: pouring_50_spheres,
// pouring_euler_xyz, pouring_3_demos (beside the default experiment's results/pouring).
void name_experiment(const Settings& s, bool particles_set, andp::bench::DriverSpec& spec) {
  spec.name = "pouring";
  if (particles_set && s.particles != Settings{}.particles)
    spec.name += "_" + std::to_string(s.particles) + "_spheres";
  if (s.chart != Settings{}.chart) spec.name += "_" + s.chart;
  if (s.demos != Settings{}.demos) spec.name += "_" + std::to_string(s.demos) + "_demos";
  spec.title = "Pouring with particles: 6-D pose ANDP (simulated Panda, MuJoCo 2.2.2)";
  if (spec.name != "pouring")
    spec.title += ", ablation: " + std::to_string(s.particles) + " spheres, chart " + s.chart + ", " +
                  std::to_string(s.demos) + " demos";
}

// The training seed indices of `jobs`, in order of first appearance.
std::vector<int> seed_indices_of(const JobLayout& layout, const std::vector<int>& jobs) {
  std::vector<int> seed_indices;
  for (const int k : jobs) {
    const int t = layout.seed_index(k);
    if (std::find(seed_indices.begin(), seed_indices.end(), t) == seed_indices.end())
      seed_indices.push_back(t);
  }
  return seed_indices;
}

// --save-models: pouring_<method>_seed<k>.json beside pouring_demos.csv, the demos both were trained on;
// `handoff`: also the files the merge films the worst replicate with (handoff_model_path).
void save_trained_models(const Shared& shared, const Settings& s, const andp::bench::DriverOptions& options,
                         const std::vector<int>& seed_indices, bool handoff) {
  for (const int t : seed_indices) {
    const SeedModels& m = shared.models.at(t);
    andp::LearnerConfig learner = shared.learner;
    andp::TrainerConfig trainer = shared.trainer;
    learner.seed = trainer.seed = m.seed;
    for (const bool is_andp : {true, false}) {
      std::shared_ptr<andp::Model> model = m.andp_model;
      if (!is_andp) model = m.bc_model;
      json training = {{"learner", json(learner)},
                       {"trainer", json(trainer)},
                       {"velocity", json(shared.velocity)},
                       {"data", {{"source", "pouring_demos.csv"}, {"demos", shared.demos.demos.size()}}},
                       {"result", andp::summary_json(is_andp ? m.andp_result : m.bc_result)},
                       {"driver_config", to_json(s)}};
      const andp::ModelFile file = andp::bench::driver_model_file(
          model, shared.train_x, shared.demos.state_names, std::move(training));
      const std::string method = is_andp ? "andp" : "bc";
      andp::bench::save_driver_model(options, "pouring_" + method + "_seed" + std::to_string(m.seed), file);
      if (handoff) andp::save_model(handoff_model_path(options.out_dir, method, t), file);
    }
  }
  andp::bench::save_driver_demos(options, "pouring_demos", shared.demos);
}

// Job k: a replicate of one training seed's block [ANDP protocol, BC protocol, ANDP sweep, BC sweep].
json run_pouring_job(Shared& sh, const JobLayout& layout, int k) {
  const int t = layout.seed_index(k), R = layout.replicates, S = layout.sweep;
  k %= layout.per_seed();
  // Trajectories (for the figure) of the first seed's protocol replicates only.
  if (k < R) return run_replicate(sh, t, true, false, k, t == 0);
  if (k < 2 * R) return run_replicate(sh, t, false, false, k - R, t == 0);
  if (k < 2 * R + S) return run_replicate(sh, t, true, true, k - 2 * R, false);
  return run_replicate(sh, t, false, true, k - 2 * R - S, false);
}

// The video of the worst ANDP protocol replicate, known only once every job ran. A merge reads that seed's
// models from the shard that trained them (or, without its files, trains them again: training is
// deterministic), so the film is the run the tables report; the record's note says so if it is not.
json film_worst_replicate(std::shared_ptr<Shared>& shared, const Settings& s, const std::string& out_dir,
                          const std::vector<json>& records) {
  const json worst = worst_protocol_replicate(s, records);
  const int t = worst.at("train_seed_index");
  if (!shared || !shared->models.at(t).andp_model) shared = shared_for_video(s, out_dir, t);
  json video = record_video(*shared, out_dir, t, worst.at("replicate"));
  if (video.contains("percent_in_bowl") &&
      (video.at("percent_in_bowl") != worst.at("record").at("percent_in_bowl") ||
       video.at("final_position_error_mm") != worst.at("record").at("final_position_error_mm")))
    video["note"] = "The filmed rerun put " + video.at("percent_in_bowl").dump() +
                    " % in the bowl, the table's run " + worst.at("record").at("percent_in_bowl").dump() +
                    " %: not the same run.";
  return video;
}

// The spec: the jobs (a block of replicates per training seed), one job, the summary. `shared` is built by
// the setup (or for the video); `checks_ok` receives the --require-* verdict.
andp::bench::DriverSpec pouring_spec(const PouringOptions& p, const andp::bench::DriverOptions& options,
                                     std::shared_ptr<Shared>& shared, bool& checks_ok) {
  const Settings s = pouring_settings(p, options);
  andp::bench::DriverSpec spec;
  name_experiment(s, p.particles > 0, spec);
  spec.config = to_json(s);
  const JobLayout layout{s.replicates, s.sweep, s.train_seeds};
  spec.num_jobs = layout.replicate_jobs();
  spec.may_shard = true;
  // Measured on the 2-core machine (30 spheres, 4 demos, 2000 epochs): training a seed's ANDP and BC
  // ~62 s, one 15 s rollout ~1.1 s. A seed's jobs are contiguous, so each shard trains about half the
  // seeds.
  spec.job_cost = [layout, s](int k) {
    return andp::bench::DriverSpec::JobCost{"seed " + std::to_string(layout.seed_index(k)),
                                            62.0 * s.epochs / 2000.0 * s.demos / 4.0, 1.1};
  };
  // options.out_dir is set (default results/pouring) before setup runs.
  spec.setup = [&options, &shared, s, layout](const std::vector<int>& mine) {
    const std::vector<int> seed_indices = seed_indices_of(layout, mine);
    shared = build_shared(s, options.out_dir, seed_indices);
    // The merge films the worst replicate with these (only a sharded run with a video needs them).
    const bool handoff = options.shard_count > 1 && s.video;
    if (andp::bench::saving_models(options) || handoff)
      save_trained_models(*shared, s, options, seed_indices, handoff);
    return setup_record(*shared);
  };
  spec.run_job = [&shared, layout](int k) { return run_pouring_job(*shared, layout, k); };
  spec.summarize = [&p, &options, &shared, &checks_ok, s](const std::vector<json>& records, const json& setup,
                                                          andp::bench::Report& report) {
    const json video = s.video ? film_worst_replicate(shared, s, options.out_dir, records) : json();
    checks_ok = summarize_pouring(s, setup, records, video, p.require_fraction, p.require_converged, report);
  };
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Pouring with particles: 6-D pose ANDP vs BC, % of spheres in the bowl"};
  andp::bench::DriverOptions options;
  PouringOptions pouring;
  add_pouring_options(app, pouring);
  std::shared_ptr<Shared> shared;  // built by the harness's setup
  bool checks_ok = true;
  const int rc = andp::bench::run_driver(argc, argv, app, options, [&](const andp::bench::DriverOptions& o) {
    return pouring_spec(pouring, o, shared, checks_ok);
  });
  if (rc != 0) return rc;
  if (!checks_ok) {
    std::cerr << "driver_sim_pouring: required fraction / convergence not met (see " << options.out_dir
              << "/pouring.md)\n";
    return 1;
  }
  return 0;
}
