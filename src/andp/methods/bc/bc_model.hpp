#pragma once
// The behaviour-cloning baseline: the same MLP regressing the velocity directly, xdot_c = s .* MLP(x), with no
// dynamical-system structure. Trained the same way as an ANDP, it shows what the stability guarantee buys:
// nothing keeps it from drifting or diverging away from the demonstrations.
#include <memory>

#include "andp/core/mlp.hpp"
#include "andp/learn/objective.hpp"

namespace andp {

class BcModel {
 public:
  BcModel(int state_dim, int controlled_dim, const Mlp& network, const Vec& output_scale, const Vec& attractor);
  int state_dim() const { return state_dim_; }
  int controlled_dim() const { return controlled_dim_; }
  const Mlp& network() const { return network_; }
  Mlp& mutable_network() { return network_; }
  const Vec& output_scale() const { return output_scale_; }
  const Vec& attractor() const { return attractor_; }  // for reporting only: nothing makes BC converge to it
  int num_params() const { return network_.num_params(); }
  const Vec& params() const { return params_; }
  void set_params(const Vec& params);
  void initialize(std::mt19937_64& rng);

 private:
  int state_dim_, controlled_dim_;
  Mlp network_;
  Vec output_scale_, attractor_, params_;
};

class BcPolicy final : public VelocityField {
 public:
  explicit BcPolicy(std::shared_ptr<const BcModel> model);
  int state_dim() const override { return model_->state_dim(); }
  int controlled_dim() const override { return model_->controlled_dim(); }
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }

 private:
  std::shared_ptr<const BcModel> model_;
  std::unique_ptr<NetworkWorkspace> ws_;
  Mat out_;
};

class BcObjective final : public RegressionObjective {
 public:
  BcObjective(const BcModel& model, const Mat& x, const Mat& target, const Vec& dim_weights);
  int num_params() const override { return model_.num_params(); }
  Vec decay_mask() const override;

 private:
  void forward_chunk(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in, MatRef pred) override;
  void backward_chunk(const Vec& params, const ConstMatRef& grad_pred, double* grad) override;
  const BcModel& model_;
  std::unique_ptr<NetworkWorkspace> ws_;
  Mat out_, grad_out_;
};

}  // namespace andp
