#include "andp/learn/trainer.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "andp/core/nlopt_minimizer.hpp"
#include "andp/learn/adam.hpp"

namespace andp {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Split {
  std::vector<int> train, validation;
};

Split split_samples(int m, double fraction, std::mt19937_64& rng) {
  std::vector<int> all(m);
  std::iota(all.begin(), all.end(), 0);
  std::shuffle(all.begin(), all.end(), rng);
  const int n_val = (fraction > 0 && m >= 10) ? std::max(1, static_cast<int>(std::round(fraction * m))) : 0;
  Split s;
  s.validation.assign(all.begin(), all.begin() + n_val);
  s.train.assign(all.begin() + n_val, all.end());
  std::sort(s.validation.begin(), s.validation.end());
  return s;
}

// Tracks the best parameters by validation loss (training loss when there is no split).
struct BestTracker {
  double best = std::numeric_limits<double>::infinity();
  Vec params;
  double train_at_best = 0;
  bool offer(double score, double train_loss, const Vec& p) {
    if (!(score < best)) return false;
    best = score;
    params = p;
    train_at_best = train_loss;
    return true;
  }
};

}  // namespace

namespace {

// State the stages of a chain share: the split, the best parameters so far and the result being built.
struct Run {
  Objective& objective;
  const TrainerConfig& cfg;
  std::ostream* log;
  Clock::time_point t0;
  std::mt19937_64 rng;
  Split split;
  Vec mask;
  BestTracker tracker;
  TrainResult result;

  double score(const Vec& p, double train_loss) {
    return split.validation.empty() ? train_loss : objective.evaluate(p, split.validation, nullptr);
  }
};

// AdamW over shuffled mini-batches of the training split, with early stopping on the validation loss; leaves
// p at the best parameters by validation.
void adam_stage(Run& run, Vec& p) {
  const TrainerConfig& cfg = run.cfg;
  if (cfg.epochs <= 0) return;
  AdamW adam(p.size(), {cfg.learning_rate, cfg.weight_decay, cfg.beta1, cfg.beta2, cfg.adam_eps});
  Vec g;
  std::vector<int> order = run.split.train, batch;
  int since_best = 0;
  for (int epoch = 1; epoch <= cfg.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), run.rng);
    double epoch_loss = 0;
    for (size_t start = 0; start < order.size(); start += cfg.batch_size) {
      const size_t end = std::min(order.size(), start + cfg.batch_size);
      batch.assign(order.begin() + start, order.begin() + end);
      const double loss = run.objective.evaluate(p, batch, &g);
      if (!std::isfinite(loss) || !g.allFinite())
        throw std::runtime_error("train: loss became non-finite at Adam epoch " + std::to_string(epoch) +
                                 " (lower the learning rate)");
      epoch_loss += loss * static_cast<double>(end - start);
      adam.step(g, run.mask, &p);
    }
    epoch_loss /= static_cast<double>(order.size());
    const double val = run.score(p, epoch_loss);
    run.result.train_curve.push_back(epoch_loss);
    run.result.validation_curve.push_back(val);
    run.result.curve_stage.push_back("adam");
    run.result.curve_step.push_back(epoch);
    run.result.epochs = epoch;
    since_best = run.tracker.offer(val, epoch_loss, p) ? 0 : since_best + 1;
    if (run.log && cfg.print_every > 0 && (epoch % cfg.print_every == 0 || epoch == 1))
      *run.log << "[train] adam epoch " << std::setw(5) << epoch << "/" << cfg.epochs << "  train "
               << std::scientific << std::setprecision(3) << epoch_loss << "  val " << val
               << std::defaultfloat << "  (" << std::fixed << std::setprecision(1) << seconds_since(run.t0)
               << " s)\n"
               << std::defaultfloat << std::flush;
    if (cfg.patience > 0 && since_best >= cfg.patience) {
      run.result.stop_reason =
          "early stop: no validation improvement in " + std::to_string(cfg.patience) + " epochs";
      break;
    }
    if (cfg.max_seconds > 0 && seconds_since(run.t0) > cfg.max_seconds) {
      run.result.stop_reason = "time budget";
      break;
    }
    if (stop_requested()) {
      run.result.stop_reason = "interrupted";
      break;
    }
  }
  p = run.tracker.params;
}

// Full-batch L-BFGS (NLopt) on the training split with an L2 penalty of weight_decay on the decayed
// parameters; every checkpoint_every evaluations the point is scored on the validation split and offered to
// the tracker, and NLopt's final point is offered at the end. What is printed never changes either.
void lbfgs_stage(Run& run, Vec& p) {
  const TrainerConfig& cfg = run.cfg;
  if (cfg.lbfgs_max_evals <= 0) return;
  const Eigen::Index n = p.size();
  Vec x, grad;
  int evals = 0;
  auto f = [&](const double* xp, double* gp, bool* stop) {
    x = Eigen::Map<const Vec>(xp, n);
    const double loss = run.objective.evaluate(x, run.split.train, gp ? &grad : nullptr);
    const double penalty = 0.5 * cfg.weight_decay * (run.mask.array() * x.array().square()).sum();
    if (gp) {
      grad.array() += cfg.weight_decay * run.mask.array() * x.array();
      Eigen::Map<Vec>(gp, n) = grad;
    }
    ++evals;
    if (!std::isfinite(loss)) return loss;
    if (cfg.checkpoint_every > 0 && evals % cfg.checkpoint_every == 0) {
      const double val = run.score(x, loss);
      run.tracker.offer(val, loss, x);
      run.result.train_curve.push_back(loss);
      run.result.validation_curve.push_back(val);
      run.result.curve_stage.push_back("lbfgs");
      run.result.curve_step.push_back(evals);
      if (run.log && cfg.print_every > 0)
        *run.log << "[train] lbfgs eval " << std::setw(5) << evals << "  train " << std::scientific
                 << std::setprecision(3) << loss << "  val " << val << std::defaultfloat << "  ("
                 << std::fixed << std::setprecision(1) << seconds_since(run.t0) << " s)\n"
                 << std::defaultfloat << std::flush;
    }
    *stop = (cfg.max_seconds > 0 && seconds_since(run.t0) > cfg.max_seconds) || stop_requested();
    return loss + penalty;
  };
  NloptSettings settings;
  settings.max_evals = cfg.lbfgs_max_evals;
  settings.ftol_rel = cfg.lbfgs_ftol_rel;
  const NloptOutcome out = nlopt_minimize(f, p, settings);
  run.result.stop_reason = !out.forced ? out.stop_reason : stop_requested() ? "interrupted" : "time budget";
  if (out.x.allFinite()) {
    const double train_loss = run.objective.evaluate(out.x, run.split.train, nullptr);
    if (std::isfinite(train_loss)) run.tracker.offer(run.score(out.x, train_loss), train_loss, out.x);
  }
  run.result.evaluations = out.evaluations;
}

// The optimisers a TrainerConfig::optimizer names, run in order on one parameter vector (a chain, as
// limbo's Chained<Adam, NLOpt>).
using Stage = void (*)(Run&, Vec&);
std::vector<Stage> chain(const std::string& optimizer) {
  if (optimizer == "adam") return {adam_stage};
  if (optimizer == "lbfgs") return {lbfgs_stage};
  if (optimizer == "adam+lbfgs") return {adam_stage, lbfgs_stage};
  throw std::invalid_argument("train: unknown optimizer '" + optimizer + "' (adam, lbfgs, adam+lbfgs)");
}

}  // namespace

namespace {
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "request_stop() must be safe in a signal handler");
}  // namespace

void request_stop() { g_stop_requested.store(true); }
void clear_stop_request() { g_stop_requested.store(false); }
bool stop_requested() { return g_stop_requested.load(); }

nlohmann::json summary_json(const TrainResult& r) {
  return {{"train_loss", r.train_loss}, {"validation_loss", r.validation_loss},
          {"epochs", r.epochs},         {"lbfgs_evaluations", r.evaluations},
          {"seconds", r.seconds},       {"stop_reason", r.stop_reason}};
}

std::string loss_curve_csv(const TrainResult& r) {
  std::ostringstream os;
  os << "stage,step,train_loss,validation_loss\n" << std::setprecision(17);
  for (size_t k = 0; k < r.train_curve.size(); ++k)
    os << (k < r.curve_stage.size() ? r.curve_stage[k] : "") << ","
       << (k < r.curve_step.size() ? r.curve_step[k] : 0) << "," << r.train_curve[k] << ","
       << (k < r.validation_curve.size() ? r.validation_curve[k] : r.train_curve[k]) << "\n";
  return os.str();
}

void check_config(const TrainerConfig& cfg) {
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("trainer config: " + what);
  };
  require(cfg.batch_size >= 1, "batch_size must be >= 1, got " + std::to_string(cfg.batch_size));
  require(cfg.epochs >= 0, "epochs must be >= 0, got " + std::to_string(cfg.epochs));
  require(cfg.learning_rate > 0 && std::isfinite(cfg.learning_rate), "learning_rate must be finite and > 0");
  require(cfg.weight_decay >= 0 && std::isfinite(cfg.weight_decay), "weight_decay must be finite and >= 0");
  require(cfg.beta1 >= 0 && cfg.beta1 < 1 && cfg.beta2 >= 0 && cfg.beta2 < 1,
          "beta1 and beta2 must be in [0, 1)");
  require(cfg.adam_eps > 0 && std::isfinite(cfg.adam_eps), "adam_eps must be finite and > 0");
  require(cfg.lbfgs_max_evals >= 1,
          "lbfgs_max_evals must be >= 1, got " + std::to_string(cfg.lbfgs_max_evals));
  require(cfg.lbfgs_ftol_rel >= 0 && std::isfinite(cfg.lbfgs_ftol_rel),
          "lbfgs_ftol_rel must be finite and >= 0");
  // At most 90 %: the rest is what the model is fitted on.
  require(cfg.validation_fraction >= 0 && cfg.validation_fraction <= 0.9,
          "validation_fraction must be in [0, 0.9], got " + std::to_string(cfg.validation_fraction));
  require(cfg.patience >= 0, "patience must be >= 0 (0 = off), got " + std::to_string(cfg.patience));
  require(cfg.max_seconds >= 0 && std::isfinite(cfg.max_seconds),
          "max_seconds must be finite and >= 0 (0 = none)");
  require(cfg.checkpoint_every >= 0, "checkpoint_every must be >= 0 (0 = the final point only)");
  require(cfg.print_every >= 0, "print_every must be >= 0");
  require(cfg.batch_parts >= 1 && cfg.batch_parts <= kMaxBatchParts,
          "batch_parts must be in [1, " + std::to_string(kMaxBatchParts) + "], got " +
              std::to_string(cfg.batch_parts));
}

TrainResult train(Objective& objective, const Vec& initial, const TrainerConfig& cfg, std::ostream* log) {
  if (initial.size() != objective.num_params())
    throw std::invalid_argument("train: initial parameters have the wrong size");
  const std::vector<Stage> stages = chain(cfg.optimizer);
  check_config(cfg);
  Run run{objective, cfg, log, Clock::now(), std::mt19937_64(cfg.seed), {}, {}, {}, {}};
  run.split = split_samples(objective.num_samples(), cfg.validation_fraction, run.rng);
  if (run.split.train.empty()) throw std::invalid_argument("train: no training samples left after the split");
  run.mask = objective.decay_mask();
  run.result.stop_reason = "finished";

  Vec p = initial;
  for (Stage stage : stages) {
    if (stop_requested()) break;  // an interrupted chain skips its later stages
    stage(run, p);
  }
  if (stop_requested()) run.result.stop_reason = "interrupted";

  BestTracker& tracker = run.tracker;
  TrainResult& result = run.result;
  if (tracker.params.size() == 0)
    tracker.offer(run.score(p, 0), objective.evaluate(p, run.split.train, nullptr), p);
  result.params = tracker.params;
  result.train_loss = objective.evaluate(result.params, run.split.train, nullptr);
  result.validation_loss = run.split.validation.empty() ? result.train_loss : tracker.best;
  result.seconds = seconds_since(run.t0);
  if (log && cfg.print_every > 0)
    *log << "[train] done in " << std::fixed << std::setprecision(2) << result.seconds << " s: train "
         << std::scientific << std::setprecision(3) << result.train_loss << " val " << result.validation_loss
         << std::defaultfloat << " (" << result.stop_reason << ")\n";
  return result;
}

}  // namespace andp
