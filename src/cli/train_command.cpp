#include <csignal>
#include <iostream>
#include <memory>

#include "andp/core/limits.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/prepare.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/io/model_io.hpp"
#include "andp/learn/learner.hpp"
#include "commands.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"
#include "option_checks.hpp"

namespace andp::cli {
namespace {

struct TrainOptions {
  std::string demos, out, kind = "andp", attractor, activation = "relu";
  int controlled_dim = 0;
  std::vector<int> hidden;
  LearnerConfig learner;
  TrainerConfig trainer;
  VelocityConfig velocity;
  bool no_trim = false, quiet = false;
};

// Ctrl-C during training: the trainer stops at its next epoch or evaluation and the best model so far is
// saved (stop_reason "interrupted"); a second Ctrl-C ends the program at once.
extern "C" void on_interrupt(int) {
  request_stop();
  std::signal(SIGINT, SIG_DFL);
}

// "<out>.loss.csv" beside the model ("model.json" -> "model.loss.csv").
std::string loss_curve_path(const std::string& model_path) {
  const std::string stem = model_path.size() > 5 && model_path.compare(model_path.size() - 5, 5, ".json") == 0
                               ? model_path.substr(0, model_path.size() - 5)
                               : model_path;
  return stem + ".loss.csv";
}

int run_train(TrainOptions& o) {
  require_distinct_output(o.out, "--out", {o.demos});
  DemoSet set = load_demo_csv(o.demos);
  const int d = set.state_dim();
  const int dc = o.controlled_dim > 0 ? o.controlled_dim : d;
  if (dc > d)
    throw std::runtime_error("--controlled-dim " + std::to_string(dc) + " exceeds the " + std::to_string(d) +
                             " state columns of " + o.demos);
  // The attractor (default: the mean recorded end point) is taken before trimming; see prepare().
  o.velocity.trim_motionless = !o.no_trim;
  const PreparedData data = prepare(
      set, dc, o.velocity,
      o.attractor.empty() ? std::nullopt : std::optional<Vec>(parse_vector(o.attractor, "--attractor", dc)));
  const Vec& attractor = data.attractor;
  if (!o.hidden.empty()) o.learner.hidden = o.hidden;
  o.learner.activation = activation_from_string(o.activation);
  if (o.quiet) o.trainer.log_every = 0;
  std::ostream* log = o.quiet ? nullptr : &std::cerr;
  if (log)
    *log << "[data] " << o.demos << ": " << set.demos.size() << " demos, " << data.x.cols()
         << " samples, d=" << d << ", d_c=" << dc << "\n";
  for (const auto& w : data.warnings) std::cerr << "[data] warning: " << o.demos << ": " << w << "\n";
  if (set.has_image_column || !set.extra_image_names.empty())
    std::cerr << "[data] warning: " << o.demos << ": its image column(s) are not read: andp train fits a "
              << "state model (image models are trained by the multi-task driver)\n";

  const Method* method = nullptr;
  try {
    method = &find_method(o.kind);
  } catch (const std::invalid_argument&) {
    throw std::runtime_error("--kind must be " + method_names_text() + ", not '" + excerpt(o.kind) + "'");
  }
  MethodConfig mc;
  mc.learner = o.learner;
  mc.trainer = o.trainer;
  mc.seds.seed = o.trainer.seed;
  clear_stop_request();
  const auto previous = std::signal(SIGINT, on_interrupt);
  const MethodFit fit = method->train(MethodData{data.x, data.xdot, attractor, Mat()}, mc, log);
  std::signal(SIGINT, previous);
  const bool interrupted = stop_requested();
  ModelFile file;
  file.model = fit.model;
  file.state_names = set.state_names;
  const Vec lo = data.x.rowwise().minCoeff(), hi = data.x.rowwise().maxCoeff();
  file.training = {{"learner", nlohmann::json(o.learner)},
                   {"trainer", nlohmann::json(o.trainer)},
                   {"velocity", nlohmann::json(o.velocity)},
                   {"data",
                    {{"source", o.demos},
                     {"demos", set.demos.size()},
                     {"samples", data.x.cols()},
                     {"box_lo", to_std_vector(lo)},
                     {"box_hi", to_std_vector(hi)}}},
                   {"result", fit.training ? summary_json(*fit.training) : fit.summary}};
  file.provenance = to_json(collect_run_info());
  save_model(o.out, file);
  if (fit.training) write_file_atomic(loss_curve_path(o.out), loss_curve_csv(*fit.training));
  if (interrupted) {
    std::cout << "interrupted: wrote the best model so far to " << o.out << "\n";
    return 130;  // the shell's code for a SIGINT
  }
  std::cout << "wrote " << o.out << " (" << o.kind;
  if (fit.training)
    std::cout << ", train loss " << fit.training->train_loss << ", validation loss "
              << fit.training->validation_loss;
  else
    std::cout << ", fit " << fit.summary.dump();
  std::cout << ", " << fit.seconds << " s)\n";
  return 0;
}

}  // namespace

void register_train(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<TrainOptions>();
  auto* cmd =
      app.add_subcommand("train", "Train an ANDP, or the BC or SEDS baseline (--kind), from a demo CSV");
  cmd->add_option("--demos", o->demos, "Demonstration CSV (docs/demo_format.md)")->required();
  cmd->add_option("-o,--out", o->out, "Model file to write (JSON)")->required();
  std::string model_help;
  for (const auto& m : methods())
    model_help += (model_help.empty() ? "" : "; ") + m.name + ": " + m.description;
  cmd->add_option("--kind", o->kind, model_help)->capture_default_str();
  // -m/--model names a model file in every other command; here it used to be the kind.
  auto* old_kind = cmd->add_option("--model", o->kind)->group("");
  cmd->add_option("--controlled-dim", o->controlled_dim,
                  "Number of leading state columns that are controlled (default: all)")
      ->check(CLI::Range(1, kMaxStateDim));
  cmd->add_option("--attractor", o->attractor,
                  "Attractor x* as comma-separated values (default: mean demo end point)");
  cmd->add_option("--systems", o->learner.num_systems, "Number N of linear systems")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxSystems));
  cmd->add_option("--hidden", o->hidden, "Hidden layer sizes, e.g. --hidden 32 32")
      ->delimiter(',')
      ->check(CLI::Range(1, kMaxLayerWidth));
  cmd->add_option("--eps-fraction", o->learner.eps_fraction,
                  "Floor of the symmetric parts, fraction of the data's rate")
      ->capture_default_str()
      ->check(positive_finite());
  cmd->add_option("--activation", o->activation, "relu, tanh, elu or softplus")
      ->capture_default_str()
      ->check(CLI::IsMember({"relu", "tanh", "elu", "softplus"}));
  cmd->add_option("--loss-weighting", o->learner.loss_weighting, "inverse_variance or uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"inverse_variance", "uniform"}));
  cmd->add_option("--optimizer", o->trainer.optimizer, "adam, lbfgs or adam+lbfgs")
      ->capture_default_str()
      ->check(CLI::IsMember({"adam", "lbfgs", "adam+lbfgs"}));
  constexpr int kMaxCount = 10'000'000;
  cmd->add_option("--epochs", o->trainer.epochs, "Adam epochs")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxCount));
  cmd->add_option("--batch", o->trainer.batch_size, "Mini-batch size")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxCount));
  cmd->add_option("--lr", o->trainer.learning_rate, "Adam learning rate")
      ->capture_default_str()
      ->check(positive_finite());
  cmd->add_option("--weight-decay", o->trainer.weight_decay, "Decoupled weight decay")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd->add_option("--lbfgs-evals", o->trainer.lbfgs_max_evals, "L-BFGS evaluations")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxCount));
  cmd->add_option("--validation", o->trainer.validation_fraction, "Validation fraction, in [0, 0.9]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  cmd->add_option("--patience", o->trainer.patience, "Early-stopping patience in epochs (0 = off)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxCount));
  cmd->add_option("--max-seconds", o->trainer.max_seconds, "Wall-clock budget (0 = none)")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd->add_option("--seed", o->trainer.seed, "Seed of the split, shuffling and initialisation")
      ->capture_default_str();
  cmd->add_option("--smoothing", o->velocity.smoothing_window,
                  "Moving-average window before differencing (odd)")
      ->capture_default_str()
      ->check(odd_positive());
  cmd->add_flag("--no-trim", o->no_trim, "Keep motionless head/tail samples");
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->callback([o, old_kind, &commands] {
    if (old_kind->count() > 0)
      throw CLI::ValidationError("--model",
                                 "the method is now chosen with --kind (andp, bc, seds); -m/--model "
                                 "names a model file in the other commands");
    o->learner.seed = o->trainer.seed;
    commands.selected = [o] { return run_train(*o); };
  });
}

}  // namespace andp::cli
