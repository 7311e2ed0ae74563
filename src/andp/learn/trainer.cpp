#include "andp/learn/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlopt.hpp>

namespace andp {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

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

struct LbfgsContext {
  Objective* objective;
  const std::vector<int>* samples;
  Vec mask;
  double l2;
  int evals = 0;
  int log_every;
  std::ostream* log;
  Clock::time_point t0;
  double max_seconds;
  Vec grad, p;
  BestTracker* tracker;
  const std::vector<int>* validation;
  TrainResult* result;
};

double lbfgs_objective(unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<LbfgsContext*>(data);
  c.p = Eigen::Map<const Vec>(x, n);
  double loss = c.objective->evaluate(c.p, *c.samples, grad ? &c.grad : nullptr);
  const double penalty = 0.5 * c.l2 * (c.mask.array() * c.p.array().square()).sum();
  if (grad) {
    c.grad.array() += c.l2 * c.mask.array() * c.p.array();
    Eigen::Map<Vec>(grad, n) = c.grad;
  }
  ++c.evals;
  if (!std::isfinite(loss)) return loss;
  if (c.log_every > 0 && c.evals % c.log_every == 0) {
    const double val = c.validation->empty() ? loss : c.objective->evaluate(c.p, *c.validation, nullptr);
    c.tracker->offer(val, loss, c.p);
    c.result->train_curve.push_back(loss);
    c.result->validation_curve.push_back(val);
    if (c.log)
      *c.log << "[train] lbfgs eval " << std::setw(5) << c.evals << "  train " << std::scientific
             << std::setprecision(3) << loss << "  val " << val << std::defaultfloat << "  ("
             << std::fixed << std::setprecision(1) << seconds_since(c.t0) << " s)\n"
             << std::defaultfloat << std::flush;
  }
  if (c.max_seconds > 0 && seconds_since(c.t0) > c.max_seconds) throw nlopt::forced_stop();
  return loss + penalty;
}

}  // namespace

nlohmann::json to_json(const TrainerConfig& c) {
  return {{"optimizer", c.optimizer},         {"epochs", c.epochs},
          {"batch_size", c.batch_size},       {"learning_rate", c.learning_rate},
          {"weight_decay", c.weight_decay},   {"beta1", c.beta1},
          {"beta2", c.beta2},                 {"adam_eps", c.adam_eps},
          {"lbfgs_max_evals", c.lbfgs_max_evals}, {"lbfgs_ftol_rel", c.lbfgs_ftol_rel},
          {"validation_fraction", c.validation_fraction}, {"patience", c.patience},
          {"max_seconds", c.max_seconds},     {"seed", c.seed},
          {"log_every", c.log_every}};
}

TrainerConfig trainer_config_from_json(const nlohmann::json& j) {
  TrainerConfig c;
  auto get = [&](const char* key, auto& field) {
    if (j.contains(key)) field = j.at(key).get<std::decay_t<decltype(field)>>();
  };
  get("optimizer", c.optimizer);
  get("epochs", c.epochs);
  get("batch_size", c.batch_size);
  get("learning_rate", c.learning_rate);
  get("weight_decay", c.weight_decay);
  get("beta1", c.beta1);
  get("beta2", c.beta2);
  get("adam_eps", c.adam_eps);
  get("lbfgs_max_evals", c.lbfgs_max_evals);
  get("lbfgs_ftol_rel", c.lbfgs_ftol_rel);
  get("validation_fraction", c.validation_fraction);
  get("patience", c.patience);
  get("max_seconds", c.max_seconds);
  get("seed", c.seed);
  get("log_every", c.log_every);
  return c;
}

std::string describe(const TrainerConfig& c) {
  std::ostringstream os;
  os << "optimizer=" << c.optimizer << " epochs=" << c.epochs << " batch=" << c.batch_size
     << " lr=" << c.learning_rate << " weight_decay=" << c.weight_decay << " lbfgs_max_evals=" << c.lbfgs_max_evals
     << " validation=" << c.validation_fraction << " patience=" << c.patience << " seed=" << c.seed;
  return os.str();
}

TrainResult train(Objective& objective, const Vec& initial, const TrainerConfig& cfg, std::ostream* log) {
  if (initial.size() != objective.num_params())
    throw std::invalid_argument("train: initial parameters have the wrong size");
  if (cfg.optimizer != "adam" && cfg.optimizer != "lbfgs" && cfg.optimizer != "adam+lbfgs")
    throw std::invalid_argument("train: unknown optimizer '" + cfg.optimizer + "' (adam, lbfgs, adam+lbfgs)");
  if (cfg.batch_size < 1 || cfg.epochs < 0 || !(cfg.learning_rate > 0))
    throw std::invalid_argument("train: batch_size >= 1, epochs >= 0 and learning_rate > 0 are required");
  const auto t0 = Clock::now();
  std::mt19937_64 rng(cfg.seed);
  const Split split = split_samples(objective.num_samples(), cfg.validation_fraction, rng);
  if (split.train.empty()) throw std::invalid_argument("train: no training samples left after the split");
  const Vec mask = objective.decay_mask();
  auto score = [&](const Vec& p, double train_loss) {
    return split.validation.empty() ? train_loss : objective.evaluate(p, split.validation, nullptr);
  };

  TrainResult result;
  BestTracker tracker;
  Vec p = initial;
  result.stop_reason = "finished";

  if (cfg.optimizer != "lbfgs" && cfg.epochs > 0) {
    Vec m = Vec::Zero(p.size()), v = Vec::Zero(p.size()), g;
    std::vector<int> order = split.train, batch;
    int since_best = 0;
    long step = 0;
    for (int epoch = 1; epoch <= cfg.epochs; ++epoch) {
      std::shuffle(order.begin(), order.end(), rng);
      double epoch_loss = 0;
      for (size_t start = 0; start < order.size(); start += cfg.batch_size) {
        const size_t end = std::min(order.size(), start + cfg.batch_size);
        batch.assign(order.begin() + start, order.begin() + end);
        const double loss = objective.evaluate(p, batch, &g);
        if (!std::isfinite(loss) || !g.allFinite())
          throw std::runtime_error("train: loss became non-finite at Adam epoch " + std::to_string(epoch) +
                                   " (lower the learning rate)");
        epoch_loss += loss * static_cast<double>(end - start);
        ++step;
        m = cfg.beta1 * m + (1 - cfg.beta1) * g;
        v = cfg.beta2 * v + (1 - cfg.beta2) * g.cwiseProduct(g);
        const double c1 = 1 - std::pow(cfg.beta1, step), c2 = 1 - std::pow(cfg.beta2, step);
        p.array() -= cfg.learning_rate * ((m.array() / c1) / ((v.array() / c2).sqrt() + cfg.adam_eps) +
                                          cfg.weight_decay * mask.array() * p.array());
      }
      epoch_loss /= static_cast<double>(order.size());
      const double val = score(p, epoch_loss);
      result.train_curve.push_back(epoch_loss);
      result.validation_curve.push_back(val);
      result.epochs = epoch;
      since_best = tracker.offer(val, epoch_loss, p) ? 0 : since_best + 1;
      if (log && cfg.log_every > 0 && (epoch % cfg.log_every == 0 || epoch == 1))
        *log << "[train] adam epoch " << std::setw(5) << epoch << "/" << cfg.epochs << "  train " << std::scientific
             << std::setprecision(3) << epoch_loss << "  val " << val << std::defaultfloat << "  (" << std::fixed
             << std::setprecision(1) << seconds_since(t0) << " s)\n"
             << std::defaultfloat << std::flush;
      if (cfg.patience > 0 && since_best >= cfg.patience) {
        result.stop_reason = "early stop: no validation improvement in " + std::to_string(cfg.patience) + " epochs";
        break;
      }
      if (cfg.max_seconds > 0 && seconds_since(t0) > cfg.max_seconds) {
        result.stop_reason = "time budget";
        break;
      }
    }
    p = tracker.params;
  }

  if (cfg.optimizer != "adam" && cfg.lbfgs_max_evals > 0) {
    LbfgsContext ctx{&objective, &split.train, mask, cfg.weight_decay, 0, cfg.log_every, log, t0,
                     cfg.max_seconds, Vec(), Vec(), &tracker, &split.validation, &result};
    nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(p.size()));
    opt.set_min_objective(lbfgs_objective, &ctx);
    opt.set_maxeval(cfg.lbfgs_max_evals);
    opt.set_ftol_rel(cfg.lbfgs_ftol_rel);
    std::vector<double> x(p.data(), p.data() + p.size());
    double f = 0;
    try {
      const auto code = opt.optimize(x, f);
      result.stop_reason = "lbfgs: " + std::string(code == nlopt::MAXEVAL_REACHED ? "max evaluations"
                                                   : code == nlopt::FTOL_REACHED  ? "converged (ftol)"
                                                                                  : "converged");
    } catch (const nlopt::forced_stop&) {
      result.stop_reason = "time budget";
    } catch (const nlopt::roundoff_limited&) {
      result.stop_reason = "lbfgs: roundoff limited";
    } catch (const std::runtime_error& e) {
      // NLopt reports a failed line search as a generic failure; the best point so far is kept.
      result.stop_reason = std::string("lbfgs stopped: ") + e.what();
    }
    // NLopt leaves its best point in x, also when it stops with an exception.
    const Vec final_p = Eigen::Map<const Vec>(x.data(), static_cast<Eigen::Index>(x.size()));
    if (final_p.allFinite()) {
      const double train_loss = objective.evaluate(final_p, split.train, nullptr);
      if (std::isfinite(train_loss)) tracker.offer(score(final_p, train_loss), train_loss, final_p);
    }
    result.evaluations = ctx.evals;
  }

  if (tracker.params.size() == 0) tracker.offer(score(p, 0), objective.evaluate(p, split.train, nullptr), p);
  result.params = tracker.params;
  result.train_loss = objective.evaluate(result.params, split.train, nullptr);
  result.validation_loss = split.validation.empty() ? result.train_loss : tracker.best;
  result.seconds = seconds_since(t0);
  if (log && cfg.log_every > 0)
    *log << "[train] done in " << std::fixed << std::setprecision(2) << result.seconds << " s: train "
         << std::scientific << std::setprecision(3) << result.train_loss << " val " << result.validation_loss
         << std::defaultfloat << " (" << result.stop_reason << ")\n";
  return result;
}

}  // namespace andp
