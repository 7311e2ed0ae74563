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

namespace {

// The command line's values; an unset one (empty, -1) keeps make_config's.
struct MultitaskOptions {
  std::string data_dir = std::string(ANDP_SOURCE_DIR) + "/data/multitask";
  std::string xc_scaling, learned_metric, precision;
  double eps_fraction = -1, direction_weight = -1, learning_rate = -1, xc_noise = -1, aug_shift = -1;
  bool paper_cnn = false;
  int corrective_copies = -1, num_systems = -1, epochs = -1, aug_copies = -1, start_seed_offset = 0,
      batch_parts = -1;
  std::vector<std::string> only_experiments, only_models;
};

void add_multitask_options(CLI::App& app, MultitaskOptions& m) {
  app.add_option("--data", m.data_dir,
                 "Multi-task data set folder (recorded there when missing or recorded by another revision)");
  app.add_option("--xc-scaling", m.xc_scaling, "Ablation: isotropic | per_dimension (default: isotropic)");
  app.add_option("--eps-fraction", m.eps_fraction, "Ablation: ANDP eps floor fraction (default: 0.1)");
  app.add_option("--learned-metric", m.learned_metric,
                 "Ablation: learn the ANDP's Lyapunov metric (on) or keep V = |x - x*|^2 (off)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--corrective-copies", m.corrective_copies, "Ablation: corrective copies of the ANDP's data")
      ->check(CLI::Range(0, 16));
  app.add_option("--direction-weight", m.direction_weight,
                 "Ablation: weight of the ANDP loss's direction term")
      ->check(CLI::Range(0.0, 100.0));
  app.add_flag("--paper-cnn", m.paper_cnn,
               "The paper's network on the full 64x64 picture (conv 1-5-10 k5, fc 512-256-128-64) instead of "
               "the 16x16 one; ANDP only");
  app.add_option("--experiments", m.only_experiments,
                 "Run only these experiments (multitask, stress, switch, "
                 "push, noise, certificate)")
      ->delimiter(',');
  app.add_option("--models", m.only_models, "Run only these models (andp, cnn_bc, dmp)")->delimiter(',');
  app.add_option("--num-systems", m.num_systems, "Ablation: N of the ANDP");
  app.add_option("--epochs", m.epochs, "Ablation: training epochs");
  app.add_option("--learning-rate", m.learning_rate, "Ablation: Adam learning rate of both models");
  app.add_option("--network-xc-noise", m.xc_noise,
                 "Ablation: std [m] of the noise on the network's x_c copy");
  app.add_option("--start-seed-offset", m.start_seed_offset,
                 "Draw the jittered starts from seed + this (default 0, the protocol's): a validation set")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--augment-copies", m.aug_copies, "Ablation: augmented picture copies per sample");
  app.add_option("--augment-shift", m.aug_shift,
                 "Ablation: max picture shift [px] (rotation scales with it)");
  app.add_option("--precision", m.precision, "The networks' training arithmetic: float64 | float32")
      ->check(CLI::IsMember({"float64", "float32"}));
  app.add_option("--batch-parts", m.batch_parts, "Split each training batch into this many parallel parts")
      ->check(CLI::Range(1, andp::kMaxBatchParts));
}

// --paper-cnn: the paper's 64x64 network, trained for a fixed 150 epochs so that the result does not depend
// on the machine's speed (a wall-clock budget would stop a slow machine earlier, at another model); the
// learning rate is the one chosen on the training data (results/multitask/recipe_selection.md).
void use_paper_cnn(Config& cfg) {
  cfg.image_size = 64;
  cfg.cnn = andp::CnnConfig{};  // the paper's sizes are the defaults
  cfg.paper_cnn = true;
  // 2 x 968 samples (one extra x_c-noise copy), in float32 on both cores (batch split in 2).
  cfg.augment.copies = 1;
  cfg.trainer.learning_rate = 5e-4;
  cfg.trainer.epochs = 150;
  cfg.trainer.precision = andp::Precision::kFloat32;
  cfg.trainer.batch_parts = 2;
  cfg.trainer.max_seconds = 0;
  // No corrective copies: each would add the data once more, i.e. another minute of training.
  cfg.corrective_copies = 0;
  // Every DS evaluation runs the 1693-wide first layer (~150 us): 20 certificate starts per sign, not 300.
  cfg.certificate_starts = 20;
}

// The experiment's configuration: make_config's, the paper network's, then what the command line sets.
Config multitask_config(const MultitaskOptions& m, bool quick) {
  Config cfg = make_config(quick);
  if (!m.xc_scaling.empty()) cfg.xc_scaling = m.xc_scaling;
  if (m.eps_fraction > 0) cfg.eps_fraction = m.eps_fraction;
  if (m.paper_cnn) use_paper_cnn(cfg);
  if (m.learning_rate > 0) cfg.trainer.learning_rate = m.learning_rate;
  if (m.num_systems > 0) cfg.num_systems = m.num_systems;
  if (m.epochs > 0) cfg.trainer.epochs = m.epochs;
  if (m.xc_noise >= 0) cfg.network_xc_noise = m.xc_noise;
  cfg.start_seed_offset = m.start_seed_offset;
  if (!m.learned_metric.empty()) cfg.learned_metric = m.learned_metric == "on";
  if (m.corrective_copies >= 0) cfg.corrective_copies = m.corrective_copies;
  if (m.direction_weight >= 0) cfg.direction_weight = m.direction_weight;
  if (m.aug_copies >= 0) cfg.augment.copies = m.aug_copies;
  if (!m.precision.empty()) cfg.trainer.precision = nlohmann::json(m.precision).get<andp::Precision>();
  if (m.batch_parts > 0) cfg.trainer.batch_parts = m.batch_parts;
  if (m.aug_shift >= 0) {
    cfg.augment.max_rotation_deg *= cfg.augment.max_shift > 0 ? m.aug_shift / cfg.augment.max_shift : 0.0;
    cfg.augment.max_shift = m.aug_shift;
  }
  cfg.data_dir = m.data_dir;
  return cfg;
}

// make_jobs' jobs of the experiments and models --experiments and --models select (all without them).
std::vector<Job> selected_jobs(const Config& cfg, uint64_t seed, const MultitaskOptions& m) {
  std::vector<Job> jobs = make_jobs(cfg, seed);
  auto listed = [](const std::vector<std::string>& list, const std::string& x) {
    return list.empty() || std::find(list.begin(), list.end(), x) != list.end();
  };
  jobs.erase(std::remove_if(jobs.begin(), jobs.end(),
                            [&](const Job& j) {
                              return !listed(m.only_experiments, j.experiment) ||
                                     !listed(m.only_models, j.model);
                            }),
             jobs.end());
  return jobs;
}

// What the jobs of one process share (built by the harness's setup): data, models per seed, the simulated
// world.
struct JobState {
  Config cfg;
  std::vector<Job> jobs;
  std::unique_ptr<Data> data;
  std::map<std::string, andp::ModelFile> models;  // by model_key
  std::unique_ptr<World> world;
};

std::string model_key(const Job& job) { return job.model + std::to_string(job.seed); }

// Measured on the 2-core machine: training the 16x16 ANDP ~56 s per 500 epochs (the paper network's
// ~385 s per 150), the baseline ~18 s (quick: ~13 s); a push run ~4 s, the certificate ~2.5 s, any
// other run ~1.5 s. So the quick run's two models train on two shards, not both on each.
andp::bench::DriverSpec::JobCost job_cost(const Config& cfg, const Job& job) {
  const double epochs = cfg.trainer.epochs;
  const double train = job.model == "andp"  ? (cfg.paper_cnn ? 100.0 / 150 : 56.0 / 500) * epochs
                       : job.model == "dmp" ? 0.0  // fitted with the data, in milliseconds
                                            : (cfg.quick ? 13.0 : 18.0) / 500 * epochs;
  const double run = job.experiment == "push" ? 4.0 : job.experiment == "certificate" ? 2.5 : 1.5;
  return andp::bench::DriverSpec::JobCost{model_key(job), train, run};
}

// Loads the data, trains (or loads from the cache) the models of this process's jobs only and builds the
// world. --save-models: <driver>_<model>_seed<k>.json (the cached file's content).
void set_up_jobs(JobState& st, const std::string& name, const andp::bench::DriverOptions& options,
                 const std::vector<int>& mine) {
  st.data = std::make_unique<Data>(load_data(st.cfg));
  for (const int k : mine) {
    const Job& job = st.jobs.at(k);
    if (job.model == "dmp" || st.models.count(model_key(job))) continue;
    const auto& mf =
        st.models.emplace(model_key(job), train_or_load(st.cfg, *st.data, job.model, job.seed)).first->second;
    andp::bench::save_driver_model(options, name + "_" + job.model + "_seed" + std::to_string(job.seed), mf);
  }
  st.world = std::make_unique<World>(std::string(ANDP_SOURCE_DIR) + "/models/multitask_scene.xml");
}

// One video per experiment: the first seed's ANDP from start 0, the sine (the switch: its line), the noise
// at its highest level; none in quick runs.
bool films(const Config& cfg, const Job& job, uint64_t seed) {
  return !cfg.quick && job.model == "andp" && job.seed == static_cast<int>(seed) && job.start == 0 &&
         job.sign == (job.experiment == "switch" ? 1 : 2) &&
         (job.experiment != "noise" || job.noise_percent == cfg.noise_percent.back());
}

// The pushes of a push job's runs: the paper's pair, then random ones (direction uniform on the sphere,
// magnitude and time uniform in ranges), seeded by the job.
std::vector<std::vector<sim::Push>> push_sets(const Config& cfg, const Job& job) {
  std::vector<std::vector<sim::Push>> sets;
  sets.push_back({sim::Push{0.0, 0.2, Eigen::Vector3d(-50, -100, -80)},
                  sim::Push{5.0, 5.3, Eigen::Vector3d(0, 100, 100)}});
  std::mt19937_64 rng(99991ULL * job.seed + job.sign);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> mag(cfg.push_min, cfg.push_max), when(0.5, 6.0);
  for (int q = 0; q < cfg.random_pushes; ++q) {
    Eigen::Vector3d dir(nd(rng), nd(rng), nd(rng));
    dir.normalize();
    const double t0 = when(rng);
    sets.push_back({sim::Push{t0, t0 + cfg.push_duration, mag(rng) * dir}});
  }
  return sets;
}

// A push job: the unpushed run is the reference path of every pushed run.
void run_pushes(World& w, const Config& cfg, const Data& d, ClosedLoopPolicy& policy, const Job& job,
                const RunSpec& spec_run, json& rec) {
  RunSpec nominal = spec_run;
  nominal.video.clear();
  const RunResult r0 = simulate(w, cfg, policy, nominal, d.tasks, job.seed);
  const std::vector<std::vector<sim::Push>> sets = push_sets(cfg, job);
  json runs = json::array();
  for (size_t q = 0; q < sets.size(); ++q) {
    RunSpec ps = spec_run;
    ps.pushes = sets[q];
    if (q > 0) ps.video.clear();
    const RunResult r = simulate(w, cfg, policy, ps, d.tasks, job.seed);
    json one = {{"kind", q == 0 ? "paper" : "random"},
                {"metrics", run_metrics(cfg, d, r, job.sign)},
                {"pushes", push_metrics(cfg, r, r0, ps.pushes)}};
    if (q == 0) one["trajectory"] = trajectory_json(r);
    runs.push_back(one);
  }
  rec["metrics"] = run_metrics(cfg, d, r0, job.sign);
  rec["pushed_runs"] = runs;
}

// A switch job: the line sign shown, replaced by the sine sign at switch_time.
void run_switch(World& w, const Config& cfg, const Data& d, ClosedLoopPolicy& policy, const Job& job,
                RunSpec spec_run, const andp::bench::DriverOptions& options, json& rec) {
  const int sine = static_cast<int>(std::find(d.tasks.begin(), d.tasks.end(), "sine") - d.tasks.begin());
  const int line = static_cast<int>(std::find(d.tasks.begin(), d.tasks.end(), "line") - d.tasks.begin());
  spec_run.sign = line;
  spec_run.switch_to = sine;
  const RunResult r = simulate(w, cfg, policy, spec_run, d.tasks, job.seed);
  if (options.verbose >= 2) dump_trajectory(options.out_dir + "/trajectories", job_name(job), r);
  rec["sign"] = "line->sine";
  rec["metrics"] = run_metrics(cfg, d, r, sine);
  add_after_switch_metrics(cfg, d, r, sine, rec["metrics"]);
  if (job.start == 0) rec["trajectory"] = trajectory_json(r);
}

// A multitask, stress or noise job: one run with the job's sign shown (noise: on the observed position).
void run_shown_sign(World& w, const Config& cfg, const Data& d, ClosedLoopPolicy& policy, const Job& job,
                    RunSpec spec_run, const andp::bench::DriverOptions& options, json& rec) {
  if (job.experiment == "noise") {
    spec_run.noise_std = job.noise_percent / 100.0 * d.extent;
    rec["noise_percent"] = job.noise_percent;
    rec["noise_std"] = spec_run.noise_std;
  }
  const RunResult r = simulate(w, cfg, policy, spec_run, d.tasks, job.seed);
  if (options.verbose >= 2) dump_trajectory(options.out_dir + "/trajectories", job_name(job), r);
  rec["metrics"] = run_metrics(cfg, d, r, job.sign);
  if (job.start == 0) rec["trajectory"] = trajectory_json(r);
}

// A DMP job (push runs only): the DMP of the job's sign, given rather than seen.
json run_dmp_pushes(JobState& st, const Job& job, json& rec) {
  if (job.experiment != "push") throw std::logic_error("multitask: the DMP runs in the push experiment only");
  const Data& d = *st.data;
  RunSpec spec_run;
  spec_run.experiment = job.experiment;
  spec_run.sign = job.sign;
  spec_run.start = job.start;
  spec_run.jitter = st.cfg.start_jitter;
  DmpLoop policy(d.dmps.at(job.sign));
  run_pushes(*st.world, st.cfg, d, policy, job, spec_run, rec);
  rec["training"] = {{"method", "dmp"},
                     {"dmp", json(andp::DmpConfig{})},
                     {"tau", d.dmps.at(job.sign)->params().tau},
                     {"data", "the trimmed demo of the sign"}};
  return rec;
}

// Job k's record: the certificate of its model, or its closed-loop run(s) with their metrics.
json run_multitask_job(JobState& st, const andp::bench::DriverOptions& options, int k) {
  const Job job = st.jobs.at(k);
  const Config& cfg = st.cfg;
  const Data& d = *st.data;
  World& w = *st.world;
  json rec = {{"seed", job.seed},
              {"model", job.model},
              {"experiment", job.experiment},
              {"sign", d.tasks[job.sign]},
              {"start", job.start}};
  if (job.model == "dmp") return run_dmp_pushes(st, job, rec);
  const andp::ModelFile& mf = st.models.at(model_key(job));
  if (job.experiment == "certificate") {
    rec["sign"] = "all";
    rec["certificate"] = certificate_record(w, cfg, d, mf, job.seed);
    rec["training"] = mf.training;
    if (options.verbose)
      std::cerr << "[multitask] certificate seed " << job.seed << ": "
                << (rec["certificate"]["passed"].get<bool>() ? "passed" : "FAILED") << "\n";
    return rec;
  }
  auto image_policy = mf.make_image_policy();
  ImagePolicyLoop policy(*image_policy);
  const bool video = films(cfg, job, options.seed);
  RunSpec spec_run;
  spec_run.experiment = job.experiment;
  spec_run.sign = job.sign;
  spec_run.start = job.start;
  spec_run.jitter = job.experiment == "stress" ? cfg.stress_jitter : cfg.start_jitter;
  if (video) spec_run.video = options.out_dir + "/" + job.experiment + ".mp4";
  if (job.experiment == "multitask" || job.experiment == "noise" || job.experiment == "stress")
    run_shown_sign(w, cfg, d, policy, job, spec_run, options, rec);
  else if (job.experiment == "switch")
    run_switch(w, cfg, d, policy, job, spec_run, options, rec);
  else
    run_pushes(w, cfg, d, policy, job, spec_run, rec);
  rec["training"] = mf.training;
  if (video) rec["video"] = std::filesystem::path(spec_run.video).filename().string();
  if (options.verbose)
    std::cerr << "[multitask] " << job_name(job) << ": final " << rec["metrics"]["final_distance"]
              << " m, identified " << rec["metrics"]["identified"] << "\n";
  return rec;
}

// The spec: the jobs (every experiment for every seed and model), one job, the summary.
andp::bench::DriverSpec multitask_spec(const MultitaskOptions& m, const andp::bench::DriverOptions& options,
                                       JobState& st) {
  st.cfg = multitask_config(m, options.quick);
  st.jobs = selected_jobs(st.cfg, options.seed, m);
  andp::bench::DriverSpec spec;
  spec.name = st.cfg.paper_cnn ? "multitask_paper_cnn" : "multitask";
  spec.title = st.cfg.paper_cnn
                   ? "Image-conditioned multi-task ANDP with the paper's 64x64 network (simulated Panda)"
                   : "Image-conditioned multi-task ANDP vs plain CNN (simulated Panda)";
  spec.config = st.cfg.to_json();
  spec.num_jobs = static_cast<int>(st.jobs.size());
  // Each shard trains only the models of its jobs (job_cost); the model cache is written atomically.
  spec.may_shard = true;
  spec.job_cost = [&st](int k) { return job_cost(st.cfg, st.jobs.at(k)); };
  spec.setup = [&st, &options, name = spec.name](const std::vector<int>& mine) -> json {
    set_up_jobs(st, name, options, mine);
    return nullptr;
  };
  spec.run_job = [&st, &options](int k) { return run_multitask_job(st, options, k); };
  spec.summarize = [&st](const std::vector<json>& records, const json&, andp::bench::Report& report) {
    summarize_multitask(st.cfg, records, report);
  };
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("LP_NUM_THREADS", "1", 0);
  CLI::App app{
      "Image-conditioned ANDP vs plain CNN on the simulated Panda: multi-task, switch, pushes, noise"};
  andp::bench::DriverOptions options;
  MultitaskOptions multitask;
  add_multitask_options(app, multitask);
  JobState state;
  return andp::bench::run_driver(argc, argv, app, options, [&](const andp::bench::DriverOptions& o) {
    return multitask_spec(multitask, o, state);
  });
}
