#include "multitask/multitask.hpp"

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <random>
#include <sstream>

#include "andp/data/demonstrations.hpp"
#include "andp/data/image_dataset.hpp"
#include "andp/data/prepare.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/learn/image_learner.hpp"
#include "code_fingerprint.hpp"
#include "common/eigen_json.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"
#include "tools/multitask_dataset.hpp"

namespace andp::bench::multitask {
namespace {

// FNV-1a, 64 bit: the key must not depend on the standard library's std::hash.
std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

// A cached model is reused only if the same config, the same code and the same build made it: the key holds
// the config, the fingerprint of the learner's sources and build flags, and with ANDP_ARCH=native the CPU.
std::string cache_path(const Config& cfg, const std::string& kind, int seed) {
  std::string key = cfg.to_json().dump() + "|" + ANDP_CODE_FINGERPRINT;
  if (std::string(ANDP_BUILD_DESCRIPTION).find("arch=native") != std::string::npos)
    key += "|" + andp::cpu_model();
  std::ostringstream os;
  os << ANDP_SOURCE_DIR << "/build/multitask_cache/" << kind << "_seed" << seed << "_" << std::hex
     << fnv1a(key) << ".json";
  return os.str();
}

// ANDP_NO_CACHE=1 (scripts/bench.sh --no-cache) retrains every model; the fresh ones replace the cached.
bool cache_allowed() {
  const char* v = std::getenv("ANDP_NO_CACHE");
  if (v == nullptr || std::string(v).empty() || std::string(v) == "0") return true;
  if (std::string(v) == "1") return false;
  throw std::runtime_error("ANDP_NO_CACHE must be 0 or 1, not '" + andp::excerpt(v) + "'");
}

}  // namespace

Config make_config(bool quick) {
  Config c;
  c.quick = quick;
  c.trainer.optimizer = "adam";
  c.trainer.batch_size = 64;
  c.trainer.learning_rate = 3e-3;
  c.trainer.weight_decay = 1e-4;
  c.trainer.validation_fraction = 0.1;
  c.trainer.patience = 0;
  c.trainer.checkpoint_every = 10;
  // Images are area-averaged from the data set's 64x64 to 16x16 (16 -> 14 -> 7 -> 5 -> 2: 8 x 2 x 2 = 32
  // features), a network small enough to train on every copy of the samples. How it compares with the
  // paper's 64x64 network (--paper-cnn) in time and loss: results/multitask/recipe_selection.md.
  c.image_size = 16;
  c.cnn = andp::CnnConfig{};
  c.cnn.height = c.cnn.width = 16;
  c.cnn.channels = {4, 8};
  c.cnn.kernel = 3;
  // Four copies of every sample, each with its own draw of noise on the network's x_c (2 cm per axis): a
  // small gain in task identification, kept because it costs only training time. The copies' pictures stay
  // as recorded (max_shift 0): the sign's place in the picture is a useful cue of where the hand is, and
  // warping them made things worse. The measurements: results/multitask/recipe_selection.md.
  c.augment.copies = 3;
  c.augment.max_shift = 0.0;
  c.augment.max_rotation_deg = 0.0;
  c.network_xc_noise = 0.02;
  c.cnn.fc_hidden = {128, 64};
  c.bc_fc = {128, 64, 32};
  c.trainer.epochs = 500;  // of 4 x 968 samples (the copies); quick mode trains the same models
  // No wall-clock budget: a budget made a busy or slow machine train fewer epochs and so another model
  // (results/multitask/recipe_selection.md). The epoch count alone fixes the model.
  c.trainer.max_seconds = 0;
  if (quick) {  // the CI regression run: the same ANDP recipe on one seed; fewer runs, a smaller baseline
    c.seeds = 1;
    c.starts = 2;
    c.stress_starts = 0;
    c.random_pushes = 1;
    c.noise_percent = {3.0};
    c.bc_fc = {32, 32};
    c.certificate_starts = 100;
  } else {
    c.starts = 3;
  }
  return c;
}

Data load_data(const Config& cfg) {
  if (andp::tools::record_multitask_dataset_once(cfg.data_dir, andp::tools::MultitaskRecorderConfig{}))
    std::cerr << "[multitask] recorded the data set into " << cfg.data_dir << "\n";
  andp::MultitaskDataset ds = andp::load_multitask_dataset(cfg.data_dir);
  Data d;
  d.tasks = ds.task_names;
  Vec lo = Vec::Constant(3, 1e9), hi = Vec::Constant(3, -1e9);
  for (const auto& demo : ds.demos.demos) {
    d.demo_paths.push_back(demo.x);
    d.demo_times.push_back(demo.t);
    lo = lo.cwiseMin(demo.x.rowwise().minCoeff());
    hi = hi.cwiseMax(demo.x.rowwise().maxCoeff());
  }
  d.extent = (hi - lo).maxCoeff();
  // Trimming drops the motionless tails and their images; the attractor is the recorded ends (prepare()).
  const andp::PreparedData td = andp::prepare(ds.demos, 3, andp::VelocityConfig{});
  d.attractor = td.attractor;
  for (const auto& demo : td.demos.demos)
    d.dmps.push_back(std::make_shared<const andp::DmpModel>(
        andp::DmpModel::fit(demo.x.topRows(3), demo.xdot, demo.t, std::vector<int>(demo.samples(), 0),
                            d.attractor, andp::DmpConfig{}, nullptr)));
  const andp::ImageMatrix im = andp::load_images(td.demos);  // read after trimming: columns match td.x
  std::vector<int> keep;
  for (int s = 0; s < td.x.cols(); s += cfg.sample_stride) keep.push_back(s);
  const int n = static_cast<int>(keep.size()), px = cfg.image_size * cfg.image_size;
  andp::validate(cfg.augment);
  const int total = n * (1 + cfg.augment.copies);  // originals first, then copy 1 of every sample, ...
  d.xc.resize(3, total);
  d.xdot.resize(3, total);
  d.pixels.resize(px, total);
  std::mt19937_64 rng(cfg.augment.seed);
  andp::GreyPicture warped;
  for (int k = 0; k < n; ++k) {
    const int s = keep[k];
    const andp::GreyImage grey = im.image(s);
    const bool warp = cfg.augment.max_shift > 0 || cfg.augment.max_rotation_deg > 0;
    const Vec col = andp::network_pixels(grey, cfg.image_size, cfg.image_size);
    for (int copy = 0; copy <= cfg.augment.copies; ++copy) {
      const int j = copy * n + k;
      d.xc.col(j) = td.x.col(s).head(3);
      d.xdot.col(j) = td.xdot.col(s);
      if (copy > 0 && warp) {
        andp::random_rigid_warp(grey, cfg.augment, rng, warped);
        d.pixels.col(j) = andp::network_pixels(warped.view(), cfg.image_size, cfg.image_size);
      } else {
        d.pixels.col(j) = col;
      }
    }
  }
  return d;
}

andp::ModelFile train_or_load(const Config& cfg, const Data& data, const std::string& kind, int seed) {
  const std::string path = cache_path(cfg, kind, seed);
  if (cache_allowed() && std::filesystem::exists(path)) return andp::load_model(path);
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  andp::ImageLearnerConfig lc;
  lc.cnn = cfg.cnn;
  lc.num_systems = cfg.num_systems;
  lc.eps_fraction = cfg.eps_fraction;
  lc.xc_scaling = cfg.xc_scaling;
  lc.network_xc_noise = cfg.network_xc_noise;
  lc.learned_metric = cfg.learned_metric;
  lc.corrective_copies = cfg.corrective_copies;
  lc.direction_weight = cfg.direction_weight;
  lc.seed = static_cast<uint64_t>(seed);
  andp::TrainerConfig tc = cfg.trainer;
  tc.seed = static_cast<uint64_t>(seed);
  // The driver's "cnn_bc" is the registry's bc on images, with the baseline's own head.
  const andp::Method& method = andp::find_method(kind == "cnn_bc" ? "bc" : kind);
  if (method.name == "bc") lc.cnn.fc_hidden = cfg.bc_fc;
  andp::MethodConfig mc;
  mc.image = lc;
  mc.trainer = tc;
  andp::MethodFit fit = method.train(
      andp::MethodData{data.xc, data.xdot, data.attractor, data.pixels, andp::Vec(), {}}, mc, &std::cerr);
  const andp::TrainResult& result = fit.training.value();
  andp::ModelFile file;
  file.model = fit.model;
  file.state_names = {"x", "y", "z"};
  const Vec lo = data.xc.rowwise().minCoeff(), hi = data.xc.rowwise().maxCoeff();
  file.training = {
      {"data", {{"source", cfg.data_dir}, {"box_lo", nlohmann::json(lo)}, {"box_hi", nlohmann::json(hi)}}},
      {"learner", json(lc)},
      {"trainer", json(tc)},
      {"samples", data.xc.cols()},
      {"result",
       {{"train_loss", result.train_loss},
        {"validation_loss", result.validation_loss},
        {"epochs", result.epochs},
        {"seconds", result.seconds},
        {"stop_reason", result.stop_reason}}}};
  andp::save_model(path, file);
  return file;
}

// Jobs of the seeds interleaved (seed 1 job 0, seed 2 job 0, seed 1 job 1, ...): every seed has the same
// jobs, so `--shard i/n` with n = seeds gives each shard one seed and it trains only that seed's models
// (scripts/bench.sh runs one shard per core).
std::vector<Job> make_jobs(const Config& cfg, uint64_t base_seed) {
  std::vector<std::vector<Job>> per_seed(cfg.seeds);
  for (int s = 0; s < cfg.seeds; ++s)
    for (const std::string model : {"andp", "cnn_bc"}) {
      if (cfg.paper_cnn && model == "cnn_bc") continue;
      const int seed = static_cast<int>(base_seed) + s;
      auto& jobs = per_seed[s];
      for (int sign = 0; sign < 3; ++sign)
        for (int st = 0; st < cfg.starts; ++st) jobs.push_back({seed, model, "multitask", sign, st});
      for (int sign = 0; sign < 3; ++sign)
        for (int st = 1; st <= cfg.stress_starts; ++st) jobs.push_back({seed, model, "stress", sign, st});
      for (int st = 0; st < cfg.starts; ++st) jobs.push_back({seed, model, "switch", 1, st});
      for (int sign = 0; sign < 3; ++sign) jobs.push_back({seed, model, "push", sign, 0});
      for (double pct : cfg.noise_percent)
        for (int sign = 0; sign < 3; ++sign) jobs.push_back({seed, model, "noise", sign, 0, pct});
      if (model == "andp") jobs.push_back({seed, model, "certificate"});
    }
  // The time-indexed baseline in the push experiment, after the image models' jobs (whose order the
  // committed tables follow).
  for (int s = 0; s < cfg.seeds && !cfg.paper_cnn; ++s)
    for (int sign = 0; sign < 3; ++sign)
      per_seed[s].push_back({static_cast<int>(base_seed) + s, "dmp", "push", sign, 0});
  std::vector<Job> jobs;
  for (size_t k = 0; cfg.seeds > 0 && k < per_seed[0].size(); ++k)
    for (const auto& seed_jobs : per_seed) jobs.push_back(seed_jobs[k]);
  return jobs;
}

std::string job_name(const Job& j) {
  std::ostringstream os;
  os << j.experiment << " " << j.model << " seed " << j.seed << " sign " << j.sign << " start " << j.start;
  if (j.noise_percent > 0) os << " noise " << j.noise_percent << "%";
  return os.str();
}

}  // namespace andp::bench::multitask
