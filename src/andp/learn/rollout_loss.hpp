#pragma once
// A multi-step loss through the integrator. From a demo state the policy is rolled out K explicit Euler
// steps, each `stride` demo samples long (the demo's own time step, h = t_{s+(k+1)r} - t_{s+kr}), and the
// distance to the demo at the same samples is penalised:
//   L_roll = (1 / sum_s K_s) sum_{s in W} sum_{k=1..K_s} sum_d lambda_d (x_k^s - y_{s+kr})_d^2,
//   x_0^s = y_s,  x_{k+1}^s = x_k^s + h_{s,k} f(x_k^s),
// where W is the set of window starts among the samples evaluated and K_s = min(K, the steps left before
// the end of the demo of s): a window stops at its demo's last sample (its last step may be shorter than r
// samples), so every sample but a demo's last starts one. Unlike the one-step velocity regression, the loss
// sees where the field's own errors carry the state, which is what a rollout metric (DTW, time to converge)
// scores. The gradient runs back through the rollout (the adjoint of the Euler steps), so it needs the
// model's input gradient (RegressionModel::has_input_gradient).
//
// RolloutLossObjective adds weight x L_roll to a base objective (the velocity regression) evaluated on the
// same sample indices, so the trainer's mini-batches, validation split and checkpoints are unchanged: the
// first columns of the base objective's samples are the demo samples, later ones (corrective copies) are
// never window starts.
#include <algorithm>
#include <memory>
#include <vector>

#include "andp/learn/objective.hpp"

namespace andp {

struct RolloutLossConfig {
  int steps = 10;               // K, Euler steps per window
  int stride = 1;               // r, demo samples per step
  double weight = 0;            // of L_roll against the base objective
  int chunk = kObjectiveChunk;  // windows per pass (bounds the memory: K workspaces of this many columns)
};

// The demo samples the windows are cut from, referenced (they must outlive the objective).
struct RolloutDemos {
  const Mat& xc;      // d_c x M0 positions y (the rolled-out coordinates)
  const Mat& net_in;  // input_dim x M0 network inputs; rows [xc_row, xc_row + d_c) are replaced by x_k
  int xc_row;         // 0 for a state network (its input is x = [x_c; x_nc], x_nc held at the start's value)
  const Vec& t;       // M0 sample times [s]
  const std::vector<int>& demo_of_sample;  // M0
};

class RolloutLossObjective final : public Objective {
 public:
  // dim_weights: lambda_d (d_c). Throws std::invalid_argument for inconsistent sizes, a model without input
  // gradients, a bad config, or demos too short for a single window.
  RolloutLossObjective(Objective& base, const RegressionModel& model, const RolloutDemos& demos,
                       const Vec& dim_weights, const RolloutLossConfig& cfg);
  ~RolloutLossObjective() override;
  int num_params() const override { return base_.num_params(); }
  int num_samples() const override { return base_.num_samples(); }
  Vec decay_mask() const override { return base_.decay_mask(); }
  double evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) override;

  // L_roll alone over the windows among `samples` (0 if there are none); grad, if non-null, is ADDED to.
  double rollout_loss(const Vec& params, const std::vector<int>& samples, Vec* grad);
  int num_windows() const { return num_windows_; }

 private:
  double evaluate_chunk(const Vec& params, const std::vector<int>& starts, size_t first, int n, double scale,
                        double* grad);

  Objective& base_;
  const RegressionModel& model_;
  RolloutDemos demos_;
  Vec dim_weights_;
  RolloutLossConfig cfg_;
  // The demo sample a window from s has reached after k steps: s + k r, at most its demo's last.
  int sample_at(int s, int k) const { return std::min(s + k * cfg_.stride, window_end_[s]); }
  std::vector<int> window_steps_;  // K_s per demo sample (0: starts no window)
  std::vector<int> window_end_;    // the last sample of each sample's demo
  int num_windows_ = 0;
  std::vector<std::unique_ptr<TrainWorkspace>> ws_;  // one per step
  std::vector<Mat> residual_;                        // K of d_c x chunk: x_k - y
  Mat step_h_;                                       // K x chunk: the step lengths
  Mat x_, in_, v_, adjoint_, grad_v_, grad_xc_, grad_in_;
  std::vector<int> starts_;
};

}  // namespace andp
