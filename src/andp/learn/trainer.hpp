#pragma once
// Optimisers for an Objective: AdamW with mini-batches (the paper's recipe), full-batch L-BFGS through NLopt
// (far lower loss on small data sets), or Adam followed by L-BFGS. Seeded, with a validation split and early
// stopping; the best parameters by validation loss are returned.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/learn/objective.hpp"
#include "common/config_json.hpp"

namespace andp {

struct TrainerConfig {
  std::string optimizer = "adam+lbfgs";  // "adam", "lbfgs" or "adam+lbfgs"
  int epochs = 150;                      // Adam epochs
  int batch_size = 64;
  double learning_rate = 1e-3;
  double weight_decay = 1e-2;  // decoupled (AdamW); L2 penalty of the same size for L-BFGS
  double beta1 = 0.9, beta2 = 0.999, adam_eps = 1e-8;
  int lbfgs_max_evals = 300;
  double lbfgs_ftol_rel = 1e-10;
  double validation_fraction = 0.1;  // random samples held out (0 = none)
  int patience = 30;                 // Adam epochs without validation improvement before stopping (0 = off)
  double max_seconds = 0;            // wall-clock budget for the whole run (0 = none)
  uint64_t seed = 1;
  // L-BFGS evaluations between checkpoints, where the point is scored on the validation split, offered as
  // the best so far and added to the loss curve (0 = NLopt's final point only). Adam checkpoints every epoch.
  int checkpoint_every = 25;
  // Adam epochs between progress lines (L-BFGS prints at its checkpoints). Only what is printed: it is not a
  // training setting, so it is not serialised and no result depends on it.
  int print_every = 25;
  // Every batch is split into this many parts, each run on its own core (RegressionObjective). It sets the
  // summation order, so the model depends on it and not on the machine's cores; 1 = serial.
  int batch_parts = 1;
  // The networks' arithmetic in every loss and gradient evaluation (Precision): float32 trains the paper's
  // image network about twice as fast as float64 (results/micro/micro_cnn.json), on other bits. The
  // optimiser's state, the parameters and the ANDP's stable systems stay double either way.
  Precision precision = Precision::kFloat64;
};
ANDP_CONFIG_JSON(TrainerConfig, optimizer, epochs, batch_size, learning_rate, weight_decay, beta1, beta2,
                 adam_eps, lbfgs_max_evals, lbfgs_ftol_rel, validation_fraction, patience, max_seconds, seed,
                 checkpoint_every, batch_parts, precision)

struct TrainResult {
  Vec params;  // best parameters (lowest validation loss, or training loss without a split)
  double train_loss = 0, validation_loss = 0;
  int epochs = 0, evaluations = 0;
  double seconds = 0;
  std::string stop_reason;  // "interrupted" after request_stop()
  // One point per Adam epoch, then one per L-BFGS checkpoint (checkpoint_every evaluations).
  std::vector<double> train_curve, validation_curve;
  std::vector<std::string> curve_stage;  // "adam" or "lbfgs", per point
  std::vector<int> curve_step;           // the epoch or the evaluation, per point
};

// Asks every running train() in this process to stop at its next epoch or evaluation and return the best
// parameters so far (stop_reason "interrupted"); safe to call from a signal handler. clear_stop_request()
// re-arms it.
void request_stop();
void clear_stop_request();
bool stop_requested();

// What a model file's training record says of a run: losses, epochs, L-BFGS evaluations, seconds, stop
// reason.
nlohmann::json summary_json(const TrainResult& result);

// The loss curve as CSV: "stage,step,train_loss,validation_loss", one row per curve point.
std::string loss_curve_csv(const TrainResult& result);

// Trains from `initial` and returns the best parameters found. Progress lines go to `log` (nullptr = quiet).
// Throws std::invalid_argument "trainer config: <field> must be ..." for a value out of its range (train()
// calls it first; option parsers call it to reject a bad value before any data is read).
void check_config(const TrainerConfig& cfg);

TrainResult train(Objective& objective, const Vec& initial, const TrainerConfig& cfg, std::ostream* log);

}  // namespace andp
