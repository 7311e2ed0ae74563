#pragma once
// One-step velocity regression, the training loss of the paper, plus optional direction and relative terms:
//   L = (1/M) sum_s [ sum_d lambda_d (f_d(x_s) - v_{d,s})^2 + c (1 - cos(f(x_s), v_s))
//                     + c_r |f(x_s) - v_s|^2 / (|v_s|^2 + delta^2) ]
// evaluated on any subset of samples (mini-batches, validation) in chunks of bounded memory. The direction
// term (c = direction_weight, 0 = off) and the relative term (c_r = relative_weight, 0 = off) weigh slow
// samples, whose squared error is tiny, as much as fast ones; the relative term is the magnitude part of
// the SEDS error metric, with delta = kRelativeSpeedFloor x the targets' rms speed so that a target at rest
// does not dominate.
#include <memory>
#include <vector>

#include "andp/core/types.hpp"
#include "andp/methods/model.hpp"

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

// Samples per chunk of the objective: the state networks' default, and the image BC's (a CNN's activations
// are large). The image ANDP keeps the default (its recipes were measured with it).
inline constexpr int kObjectiveChunk = 512;
inline constexpr int kImageObjectiveChunk = 256;
inline constexpr int kMaxBatchParts = 64;  // TrainerConfig::batch_parts
inline constexpr double kRelativeSpeedFloor = 0.05;

// The weights of the optional terms (0 = off, the plain squared error).
struct RegressionTerms {
  double direction_weight = 0;
  double relative_weight = 0;
};

// The velocity regression of any RegressionModel (ANDP, BC on a state or an image network): gathers columns
// of (xc, net_in, target) into preallocated chunk buffers and runs the model's batched forward/backward on
// each chunk. The chunk size bounds the memory (and fixes the summation order of the loss).
//
// `parts` > 1 splits every chunk into that many contiguous parts of (nearly) equal size, each run on its own
// core with its own workspace, loss and gradient; the parts' sums are added in part order at the end. The
// result depends on `parts` (the summation order), never on how many cores run them: the same bits on a
// 1-core and a 16-core machine. parts = 1 is the plain serial evaluation. `precision` is the networks'
// arithmetic (Precision): kFloat32 trains about twice as fast, on other bits.
class RegressionObjective final : public Objective {
 public:
  // The model and the matrices are referenced, not copied: they must outlive the objective.
  RegressionObjective(const RegressionModel& model, const Mat& xc, const Mat& net_in, const Mat& target,
                      const Vec& dim_weights, int chunk = kObjectiveChunk, int parts = 1,
                      Precision precision = Precision::kFloat64);
  ~RegressionObjective() override;
  int num_params() const override { return model_.num_params(); }
  int num_samples() const override { return static_cast<int>(target_.cols()); }
  double evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) override;
  Vec decay_mask() const override { return model_.decay_mask(); }
  void set_direction_weight(double c);           // c >= 0
  void set_terms(const RegressionTerms& terms);  // each weight >= 0
  int parts() const { return static_cast<int>(parts_.size()); }

 private:
  // One part's buffers, sized for its share of a chunk.
  struct Part {
    std::unique_ptr<TrainWorkspace> ws;
    Mat xc_buf, in_buf, target_buf, pred_buf, grad_buf;
    Vec grad;  // the part's gradient over all chunks (part 0 adds into the caller's vector instead)
    double loss = 0.0;
  };
  // Loss (and, with grad, gradient) of samples[first, first + n) into part.loss and grad.
  void evaluate_part(const Vec& params, const std::vector<int>& samples, size_t first, int n, double inv_m,
                     Part& part, double* grad);

  const RegressionModel& model_;
  const Mat& xc_;
  const Mat& net_in_;
  const Mat& target_;
  Vec dim_weights_;
  double direction_weight_ = 0.0;
  double relative_weight_ = 0.0;
  double relative_floor_sq_ = 0.0;  // delta^2
  int chunk_;
  std::vector<Part> parts_;
  std::unique_ptr<class WorkerPool> pool_;
};

}  // namespace andp
