#pragma once
// From demonstration arrays to a trained policy: builds the network with input normalisation fitted on the
// data, initialises the linear systems at the data's convergence rate, and runs the trainer.
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "andp/core/mlp.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/learn/rollout_loss.hpp"
#include "andp/learn/trainer.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "common/config_json.hpp"

namespace andp {

// The defaults are the ONE recipe of the suite (LASA, the 2-D drivers, `andp train`), chosen by 4-fold
// cross-validation inside the LASA training demos 1-4 (results/lasa/recipe_selection.md): among the
// candidates whose held-out rollouts all converged and whose every fit reached 1 % of the data's extent from
// 99 % of random starts within 3x the longest demo, the one with the lowest held-out errors.
struct LearnerConfig {
  int num_systems = 8;                 // N (ANDP only)
  std::vector<int> hidden = {16, 16};  // hidden layer sizes of Psi (ANDP) or of the BC regressor
  Activation activation = Activation::kRelu;
  std::string loss_weighting = "inverse_variance";  // or "uniform"
  // Floor of every symmetric part, as a fraction of the data's convergence rate: the slowest the policy can
  // ever approach the attractor (time constant 1 / (eps_fraction * rate)). Higher = faster guaranteed
  // convergence far from the data, less freedom to follow slow segments.
  double eps_fraction = 0.2;
  // Learn the Lyapunov metric P = R^T R with the systems (AndpModel): V = e^T P e instead of |e|^2 (ANDP
  // only). Needed where the demos' Euclidean distance to the target grows for a while.
  bool learned_metric = true;
  double direction_weight = 1.0;  // weight of the (1 - cos) term of the loss (objective.hpp); 0 = off
  double relative_weight = 0.0;   // weight of the relative squared error term (objective.hpp); 0 = off
  // Radial squash of the network's normalised input (mlp.hpp), in standard deviations; 0 = off. Far from
  // the data the mix is then the one learned at its edge, which keeps convergence from far starts fast.
  double input_radius = 2.0;
  // Corrective copies (ANDP only): each copy adds every sample again with x_c displaced by Gaussian noise of
  // corrective_noise x the data's std per dimension, and the target velocity v + corrective_gain x rate x
  // (x_c - x_c'), i.e. the demo's velocity plus a pull back onto the demo at corrective_gain x the data's
  // convergence rate. A field trained on them funnels a rollout that drifts off the demonstrations back
  // onto them. 0 = off.
  int corrective_copies = 2;
  double corrective_noise = 0.1;
  double corrective_gain = 4.0;
  // The multi-step loss through the integrator (learn/rollout_loss.hpp, ANDP only): rollout_weight x the
  // mean squared position error of rollout_steps Euler steps of rollout_stride demo samples each, from every
  // demo sample, in units of the demos' position variance (loss_weighting). 0 = off. Needs the samples'
  // times and demos (train_andp's `times`).
  double rollout_weight = 1.0;
  int rollout_steps = 10;
  int rollout_stride = 10;
  uint64_t seed = 1;  // network initialisation
};
ANDP_CONFIG_JSON(LearnerConfig, num_systems, hidden, activation, loss_weighting, eps_fraction, learned_metric,
                 direction_weight, relative_weight, input_radius, corrective_copies, corrective_noise,
                 corrective_gain, rollout_weight, rollout_steps, rollout_stride, seed)

template <typename Model>
struct Learned {
  std::shared_ptr<Model> model;
  TrainResult result;
};

// Trains `model` on `objective` from its current parameters and keeps the best ones found.
template <typename Model>
Learned<Model> train_model(std::shared_ptr<Model> model, Objective& objective, const TrainerConfig& tc,
                           std::ostream* log) {
  Learned<Model> out;
  out.result = train(objective, model->params(), tc, log);
  model->set_params(out.result.params);
  out.model = std::move(model);
  return out;
}

// The multi-step loss of a fit: its demo samples (the first columns of the training data) and settings.
struct RolloutTerm {
  const RolloutDemos* demos = nullptr;  // nullptr = no rollout loss
  RolloutLossConfig config;
};

// The part every ANDP learner shares: initialise the systems at the data's rate (eps = eps_fraction x rate),
// train on (xc, net_in) -> xdot, plus the rollout loss where `rollout` names demos, and keep the best
// parameters. `tag` prefixes the log lines.
Learned<AndpModel> fit_andp(std::shared_ptr<AndpModel> model, const Mat& xc, const Mat& net_in,
                            const Mat& xdot, double eps_fraction, const std::string& loss_weighting,
                            uint64_t seed, const TrainerConfig& tc, std::ostream* log, const std::string& tag,
                            const RegressionTerms& terms = {}, const RolloutTerm& rollout = {});

// The time and the demo of every column of a fit's data (MethodData::t, demo_of_sample), which the rollout
// loss cuts its windows from; empty where the caller has none.
struct SampleTimes {
  Vec t;
  std::vector<int> demo_of_sample;
};
// Every sample's time and demo index, in the order stack() concatenates the demos.
SampleTimes sample_times(const DemoSet& set);

// The training samples plus `copies` corrective copies (LearnerConfig::corrective_copies): x (d x M) and
// xdot (d_c x M) first, then each copy with x_c displaced and the pull-back added to the velocity.
struct CorrectiveSamples {
  Mat x, xdot;
};
CorrectiveSamples add_corrective_samples(const Mat& x, const Mat& xdot, const Vec& attractor, int copies,
                                         double noise, double gain, uint64_t seed);

// x: d x M states, xdot: d_c x M velocities of the first d_c state entries, attractor: d_c.
// Throws std::invalid_argument if lc.rollout_weight > 0 and `times` is empty.
Learned<AndpModel> train_andp(const Mat& x, const Mat& xdot, const Vec& attractor, const LearnerConfig& lc,
                              const TrainerConfig& tc, std::ostream* log, const SampleTimes& times = {});
Learned<BcModel> train_bc(const Mat& x, const Mat& xdot, const Vec& attractor, const LearnerConfig& lc,
                          const TrainerConfig& tc, std::ostream* log);

}  // namespace andp
