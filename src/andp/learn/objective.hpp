#pragma once
// One-step velocity regression, the training loss of the paper, plus an optional direction term:
//   L = (1/M) sum_s [ sum_d lambda_d (f_d(x_s) - v_{d,s})^2 + c (1 - cos(f(x_s), v_s)) ]
// evaluated on any subset of samples (mini-batches, validation) in chunks of bounded memory. The direction
// term (c = direction_weight, 0 = off) weighs slow samples, whose squared error is tiny, as much as fast
// ones.
#include <vector>

#include "andp/core/velocity_field.hpp"

namespace andp {

// What an optimiser sees: a differentiable mean loss over indexable samples.
class Objective {
 public:
  virtual ~Objective() = default;
  virtual int num_params() const = 0;
  virtual int num_samples() const = 0;
  // Mean loss over `samples`; if grad is non-null it receives the gradient (resized to num_params()).
  virtual double evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) = 0;
  virtual Vec decay_mask() const = 0;  // 1 where weight decay applies
};

// Per-dimension weights lambda_d: "uniform" (1 / mean over d of mean v_d^2) or "inverse_variance"
// (1 / mean v_d^2, so that a slow dimension such as z in the robot demos counts as much as a fast one).
// Either way the loss is dimensionless: 1 means an error as large as the velocities themselves.
Vec velocity_dimension_weights(const ConstMatRef& xdot, const std::string& scheme);

// Shared machinery: gathers columns of (xc, net_in, target) into preallocated chunk buffers and calls the
// model-specific forward/backward on each chunk.
class RegressionObjective : public Objective {
 public:
  // The matrices are referenced, not copied: they must outlive the objective.
  RegressionObjective(const Mat& xc, const Mat& net_in, const Mat& target, const Vec& dim_weights,
                      int chunk = 512);
  int num_samples() const override { return static_cast<int>(target_.cols()); }
  double evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) override;
  void set_direction_weight(double c);  // c >= 0

 protected:
  // Writes the prediction for the chunk into `prediction` (d_c x n); if grad_pred is given afterwards via
  // backward_chunk, adds dL/dparams.
  virtual void forward_chunk(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                             MatRef prediction) = 0;
  virtual void backward_chunk(const Vec& params, const ConstMatRef& grad_prediction, double* grad) = 0;
  int chunk_size() const { return chunk_; }

 private:
  const Mat& xc_;
  const Mat& net_in_;
  const Mat& target_;
  Vec dim_weights_;
  double direction_weight_ = 0.0;
  int chunk_;
  Mat xc_buf_, in_buf_, target_buf_, pred_buf_, grad_buf_;
};

}  // namespace andp
