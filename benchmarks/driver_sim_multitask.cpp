// The paper's image-conditioned multi-task experiments on the simulated Panda (MuJoCo), ANDP against the
// plain-CNN baseline (same trunk, velocity regressed directly), in four sub-experiments:
//   multitask  one model, each sign shown in turn, 15 s per run, from several start poses
//   switch     line sign shown, replaced by the sine sign at t = 1 s
//   push       pushes on the hand at t = 0 ([-50, -100, -80] N, 0.2 s) and t = 5 s ([0, 100, 100] N, 0.3 s),
//              plus random pushes (direction uniform on the sphere, magnitude and time uniform in ranges)
//   noise      Gaussian noise on the observed TCP position, std = 1 % and 3 % of the motion's extent (the
//              largest side of the demos' bounding box, ~0.40 m: 4 mm and 12 mm per axis)
// Models are trained once per seed on the multi-task data set (data/multitask, recorded by
// make_multitask_dataset when missing or recorded by other code) and cached in build/multitask_cache.
//
// Closed loop: control 100 Hz; the hand camera (64x64 grey, rendered as in the data set) is rendered at
// camera_hz and fed to set_image(); the policy's DS part runs every control step on the (noisy) observed
// position; the TCP follows the commanded velocity through the task-space controller.
// Units: metres, seconds, newtons.
//
// The pieces live in benchmarks/multitask/ (see multitask.hpp); this file holds the command line and the
// jobs.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <random>

#include "andp/learn/objective.hpp"
#include "multitask/multitask.hpp"
#include "support/driver.hpp"
#include "support/saved_models.hpp"

using namespace andp::bench::multitask;

int main(int argc, char** argv) {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);
  CLI::App app{
      "Image-conditioned ANDP vs plain CNN on the simulated Panda: multi-task, switch, pushes, noise"};
  andp::bench::DriverOptions options;
  std::string data_dir = std::string(ANDP_SOURCE_DIR) + "/data/multitask";
  app.add_option("--data", data_dir,
                 "Multi-task data set folder (recorded there when missing or recorded by another revision)");
  std::string xc_scaling;
  double eps_fraction = -1;
  app.add_option("--xc-scaling", xc_scaling, "Ablation: isotropic | per_dimension (default: isotropic)");
  app.add_option("--eps-fraction", eps_fraction, "Ablation: ANDP eps floor fraction (default: 0.1)");
  bool paper_cnn = false;
  std::string learned_metric;
  app.add_option("--learned-metric", learned_metric,
                 "Ablation: learn the ANDP's Lyapunov metric (on) or keep V = |x - x*|^2 (off)")
      ->check(CLI::IsMember({"on", "off"}));
  int corrective_copies = -1;
  double direction_weight = -1;
  app.add_option("--corrective-copies", corrective_copies, "Ablation: corrective copies of the ANDP's data")
      ->check(CLI::Range(0, 16));
  app.add_option("--direction-weight", direction_weight, "Ablation: weight of the ANDP loss's direction term")
      ->check(CLI::Range(0.0, 100.0));
  app.add_flag("--paper-cnn", paper_cnn,
               "The paper's network on the full 64x64 picture (conv 1-5-10 k5, fc 512-256-128-64) instead of "
               "the 16x16 one; ANDP only");
  std::vector<std::string> only_experiments, only_models;
  int num_systems = -1, epochs = -1;
  app.add_option("--experiments", only_experiments,
                 "Run only these experiments (multitask, stress, switch, "
                 "push, noise, certificate)")
      ->delimiter(',');
  app.add_option("--models", only_models, "Run only these models (andp, cnn_bc)")->delimiter(',');
  app.add_option("--num-systems", num_systems, "Ablation: N of the ANDP");
  app.add_option("--epochs", epochs, "Ablation: training epochs");
  double learning_rate = -1;
  app.add_option("--learning-rate", learning_rate, "Ablation: Adam learning rate of both models");
  double xc_noise = -1, aug_shift = -1;
  int aug_copies = -1;
  app.add_option("--network-xc-noise", xc_noise, "Ablation: std [m] of the noise on the network's x_c copy");
  int start_seed_offset = 0;
  app.add_option("--start-seed-offset", start_seed_offset,
                 "Draw the jittered starts from seed + this (default 0, the protocol's): a validation set")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--augment-copies", aug_copies, "Ablation: augmented picture copies per sample");
  app.add_option("--augment-shift", aug_shift, "Ablation: max picture shift [px] (rotation scales with it)");
  std::string precision;
  int batch_parts = -1;
  app.add_option("--precision", precision, "The networks' training arithmetic: float64 | float32")
      ->check(CLI::IsMember({"float64", "float32"}));
  app.add_option("--batch-parts", batch_parts, "Split each training batch into this many parallel parts")
      ->check(CLI::Range(1, andp::kMaxBatchParts));
  // State shared by the jobs of one process (built by the harness's setup): data, models per seed, the
  // simulated world.
  auto cfg = std::make_shared<Config>();
  auto data = std::make_shared<std::unique_ptr<Data>>();
  auto models = std::make_shared<std::map<std::string, andp::ModelFile>>();
  auto world = std::make_shared<std::unique_ptr<World>>();
  auto jobs = std::make_shared<std::vector<Job>>();
  return andp::bench::run_driver(argc, argv, app, options, [&](const andp::bench::DriverOptions& o) {
    *cfg = make_config(o.quick);
    if (!xc_scaling.empty()) cfg->xc_scaling = xc_scaling;
    if (eps_fraction > 0) cfg->eps_fraction = eps_fraction;
    if (paper_cnn) {
      cfg->image_size = 64;
      cfg->cnn = andp::CnnConfig{};  // the paper's sizes are the defaults
      cfg->paper_cnn = true;
      // 2 x 968 samples (one extra x_c-noise copy), a fixed 150 epochs so that the result does not depend on
      // the machine's speed (no wall-clock budget: it would stop a slow machine earlier, at another model),
      // in float32 on both cores (batch split in 2): ~55 s per model on the 2-core machine. Learning rate,
      // chosen on the training data's validation split (seed 1, 150 epochs): 2e-4 ends at 0.36, the
      // authors' 5e-4 at 0.076, 1e-3 stalls at the best constant mixture (2.1 after 100 epochs).
      cfg->augment.copies = 1;
      cfg->trainer.learning_rate = 5e-4;
      cfg->trainer.epochs = 150;
      cfg->trainer.precision = andp::Precision::kFloat32;
      cfg->trainer.batch_parts = 2;
      cfg->trainer.max_seconds = 0;
      // No corrective copies: each would add the data once more, i.e. another minute of training.
      cfg->corrective_copies = 0;
      // Every DS evaluation runs the 1693-wide first layer (~150 us): 20 certificate starts per sign, not
      // 300.
      cfg->certificate_starts = 20;
    }
    if (learning_rate > 0) cfg->trainer.learning_rate = learning_rate;
    if (num_systems > 0) cfg->num_systems = num_systems;
    if (epochs > 0) cfg->trainer.epochs = epochs;
    if (xc_noise >= 0) cfg->network_xc_noise = xc_noise;
    cfg->start_seed_offset = start_seed_offset;
    if (!learned_metric.empty()) cfg->learned_metric = learned_metric == "on";
    if (corrective_copies >= 0) cfg->corrective_copies = corrective_copies;
    if (direction_weight >= 0) cfg->direction_weight = direction_weight;
    if (aug_copies >= 0) cfg->augment.copies = aug_copies;
    if (!precision.empty()) cfg->trainer.precision = nlohmann::json(precision).get<andp::Precision>();
    if (batch_parts > 0) cfg->trainer.batch_parts = batch_parts;
    if (aug_shift >= 0) {
      cfg->augment.max_rotation_deg *= cfg->augment.max_shift > 0 ? aug_shift / cfg->augment.max_shift : 0.0;
      cfg->augment.max_shift = aug_shift;
    }
    cfg->data_dir = data_dir;
    *jobs = make_jobs(*cfg, o.seed);
    auto listed = [](const std::vector<std::string>& list, const std::string& x) {
      return list.empty() || std::find(list.begin(), list.end(), x) != list.end();
    };
    jobs->erase(std::remove_if(jobs->begin(), jobs->end(),
                               [&](const Job& j) {
                                 return !listed(only_experiments, j.experiment) ||
                                        !listed(only_models, j.model);
                               }),
                jobs->end());
    andp::bench::DriverSpec spec;
    spec.name = cfg->paper_cnn ? "multitask_paper_cnn" : "multitask";
    spec.title = cfg->paper_cnn
                     ? "Image-conditioned multi-task ANDP with the paper's 64x64 network (simulated Panda)"
                     : "Image-conditioned multi-task ANDP vs plain CNN (simulated Panda)";
    spec.config = cfg->to_json();
    spec.num_jobs = static_cast<int>(jobs->size());
    // Each shard trains only the models of its jobs (job_cost below); the model cache is written atomically.
    spec.may_shard = true;
    auto model_key = [](const Job& job) { return job.model + std::to_string(job.seed); };
    // Measured on the 2-core machine: training the 16x16 ANDP ~56 s per 500 epochs (the paper network's
    // ~385 s per 150), the baseline ~18 s (quick: ~13 s); a push run ~4 s, the certificate ~2.5 s, any
    // other run ~1.5 s. So the quick run's two models train on two shards, not both on each.
    spec.job_cost = [=](int k) {
      const Job& job = jobs->at(k);
      const double epochs = cfg->trainer.epochs;
      const double train = job.model == "andp" ? (cfg->paper_cnn ? 100.0 / 150 : 56.0 / 500) * epochs
                                               : (cfg->quick ? 13.0 : 18.0) / 500 * epochs;
      const double run = job.experiment == "push" ? 4.0 : job.experiment == "certificate" ? 2.5 : 1.5;
      return andp::bench::DriverSpec::JobCost{model_key(job), train, run};
    };
    const std::string name = spec.name;
    spec.setup = [=, &options](const std::vector<int>& mine) -> json {
      *data = std::make_unique<Data>(load_data(*cfg));
      for (const int k : mine) {  // only the models of this shard's seeds
        const Job& job = jobs->at(k);
        if (models->count(model_key(job))) continue;
        const auto& mf =
            models->emplace(model_key(job), train_or_load(*cfg, **data, job.model, job.seed)).first->second;
        // --save-models: <driver>_<model>_seed<k>.json (the cached file's content).
        andp::bench::save_driver_model(options, name + "_" + job.model + "_seed" + std::to_string(job.seed),
                                       mf);
      }
      *world = std::make_unique<World>(std::string(ANDP_SOURCE_DIR) + "/models/multitask_scene.xml");
      return nullptr;
    };
    spec.run_job = [=, &options](int k) -> json {
      const Job job = jobs->at(k);
      const Data& d = **data;
      const andp::ModelFile& mf = models->at(model_key(job));
      World& w = **world;
      auto policy = mf.make_image_policy();
      const bool video = !cfg->quick && job.model == "andp" && job.seed == static_cast<int>(options.seed) &&
                         job.start == 0 && job.sign == (job.experiment == "switch" ? 1 : 2) &&
                         (job.experiment != "noise" || job.noise_percent == cfg->noise_percent.back());
      RunSpec spec_run;
      spec_run.experiment = job.experiment;
      spec_run.sign = job.sign;
      spec_run.start = job.start;
      spec_run.jitter = job.experiment == "stress" ? cfg->stress_jitter : cfg->start_jitter;
      if (video) spec_run.video = options.out_dir + "/" + job.experiment + ".mp4";
      json rec = {{"seed", job.seed},
                  {"model", job.model},
                  {"experiment", job.experiment},
                  {"sign", d.tasks[job.sign]},
                  {"start", job.start}};
      if (job.experiment == "certificate") {
        rec["sign"] = "all";
        rec["certificate"] = certificate_record(w, *cfg, d, mf, job.seed);
        rec["training"] = mf.training;
        if (options.verbose)
          std::cerr << "[multitask] certificate seed " << job.seed << ": "
                    << (rec["certificate"]["passed"].get<bool>() ? "passed" : "FAILED") << "\n";
        return rec;
      }
      if (job.experiment == "multitask" || job.experiment == "noise" || job.experiment == "stress") {
        if (job.experiment == "noise") {
          spec_run.noise_std = job.noise_percent / 100.0 * d.extent;
          rec["noise_percent"] = job.noise_percent;
          rec["noise_std"] = spec_run.noise_std;
        }
        const RunResult r = simulate(w, *cfg, *policy, spec_run, d.tasks, job.seed);
        if (options.verbose >= 2) dump_trajectory(options.out_dir + "/trajectories", job_name(job), r);
        rec["metrics"] = run_metrics(*cfg, d, r, job.sign);
        if (job.start == 0) rec["trajectory"] = trajectory_json(r);
      } else if (job.experiment == "switch") {
        const int sine =
            static_cast<int>(std::find(d.tasks.begin(), d.tasks.end(), "sine") - d.tasks.begin());
        const int line =
            static_cast<int>(std::find(d.tasks.begin(), d.tasks.end(), "line") - d.tasks.begin());
        spec_run.sign = line;
        spec_run.switch_to = sine;
        const RunResult r = simulate(w, *cfg, *policy, spec_run, d.tasks, job.seed);
        if (options.verbose >= 2) dump_trajectory(options.out_dir + "/trajectories", job_name(job), r);
        rec["sign"] = "line->sine";
        rec["metrics"] = run_metrics(*cfg, d, r, sine);
        add_after_switch_metrics(*cfg, d, r, sine, rec["metrics"]);
        if (job.start == 0) rec["trajectory"] = trajectory_json(r);
      } else {  // push: the unpushed run is the reference path
        RunSpec nominal = spec_run;
        nominal.video.clear();
        const RunResult r0 = simulate(w, *cfg, *policy, nominal, d.tasks, job.seed);
        std::vector<std::vector<sim::Push>> sets;
        sets.push_back({sim::Push{0.0, 0.2, Eigen::Vector3d(-50, -100, -80)},
                        sim::Push{5.0, 5.3, Eigen::Vector3d(0, 100, 100)}});
        std::mt19937_64 rng(99991ULL * job.seed + job.sign);
        std::normal_distribution<double> nd(0.0, 1.0);
        std::uniform_real_distribution<double> mag(cfg->push_min, cfg->push_max), when(0.5, 6.0);
        for (int q = 0; q < cfg->random_pushes; ++q) {
          Eigen::Vector3d dir(nd(rng), nd(rng), nd(rng));
          dir.normalize();
          const double t0 = when(rng);
          sets.push_back({sim::Push{t0, t0 + cfg->push_duration, mag(rng) * dir}});
        }
        json runs = json::array();
        for (size_t q = 0; q < sets.size(); ++q) {
          RunSpec ps = spec_run;
          ps.pushes = sets[q];
          if (q > 0) ps.video.clear();
          const RunResult r = simulate(w, *cfg, *policy, ps, d.tasks, job.seed);
          json one = {{"kind", q == 0 ? "paper" : "random"},
                      {"metrics", run_metrics(*cfg, d, r, job.sign)},
                      {"pushes", push_metrics(*cfg, r, r0, ps.pushes)}};
          if (q == 0) one["trajectory"] = trajectory_json(r);
          runs.push_back(one);
        }
        rec["metrics"] = run_metrics(*cfg, d, r0, job.sign);
        rec["pushed_runs"] = runs;
      }
      rec["training"] = mf.training;
      if (video) rec["video"] = std::filesystem::path(spec_run.video).filename().string();
      if (options.verbose)
        std::cerr << "[multitask] " << job_name(job) << ": final " << rec["metrics"]["final_distance"]
                  << " m, identified " << rec["metrics"]["identified"] << "\n";
      return rec;
    };
    spec.summarize = [=](const std::vector<json>& records, const json&, andp::bench::Report& report) {
      summarize_multitask(*cfg, records, report);
    };
    return spec;
  });
}
