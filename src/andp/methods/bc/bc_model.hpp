#pragma once
// The behaviour-cloning baseline: a network regressing the velocity directly, xdot_c = s .* net(input),
// s the per-dimension RMS of the training velocities, with no dynamical-system structure. Trained the same
// way as an ANDP, it shows what the stability guarantee buys: nothing keeps it from drifting or diverging
// away from the demonstrations. Any WeightNetwork: an Mlp on the state (BcPolicy), or a Cnn on
// [picture; x_c] (BcImagePolicy, the multi-task experiment's plain-CNN baseline).
#include <memory>

#include "andp/core/cnn.hpp"
#include "andp/core/weight_network.hpp"
#include "andp/methods/image_input.hpp"
#include "andp/methods/model.hpp"

namespace andp {

// The output scale s of a BC model trained on the velocities xdot (d_c x N): their RMS per dimension, so the
// network works on O(1) numbers, floored at 1e-6 of the largest so that a dimension that never moves keeps
// a positive scale.
Vec bc_output_scale(const Mat& xdot);

class BcModel final : public Model, public RegressionModel {
 public:
  // A state network maps the state (state_dim) to the controlled velocity; a Cnn reads [picture; x_c] and
  // then state_dim == controlled_dim == the cnn's controlled_dim. Throws std::invalid_argument otherwise.
  BcModel(int state_dim, int controlled_dim, std::unique_ptr<WeightNetwork> network, const Vec& output_scale,
          const Vec& attractor);
  BcModel(const BcModel& other);
  BcModel& operator=(const BcModel&) = delete;
  // Reads the fields write_fields() wrote (also the object "cnn_bc" of older image-baseline files); throws
  // std::runtime_error naming the field.
  static std::shared_ptr<BcModel> from_fields(const nlohmann::json& file, int state_dim, int controlled_dim);

  // Model
  std::string kind() const override { return "bc"; }
  int state_dim() const override { return state_dim_; }
  int controlled_dim() const override { return controlled_dim_; }
  const Vec& attractor() const override {
    return attractor_;
  }  // for reporting only: nothing makes BC converge
  bool needs_image() const override { return network_->kind() == "cnn"; }
  std::unique_ptr<VelocityField> make_policy() const override;             // BcPolicy
  std::unique_ptr<ImageVelocityField> make_image_policy() const override;  // BcImagePolicy
  void write_fields(nlohmann::json& file) const override;

  const WeightNetwork& network() const { return *network_; }
  WeightNetwork& mutable_network() { return *network_; }
  const Vec& output_scale() const { return output_scale_; }
  int num_params() const override { return network_->num_params(); }
  const Vec& params() const { return params_; }
  void set_params(const Vec& params);
  void initialize(std::mt19937_64& rng);

  // RegressionModel: net_in is the network's input (the state, or [picture; x_c]); xc is not used.
  Vec decay_mask() const override;
  std::unique_ptr<TrainWorkspace> make_train_workspace(int max_batch, Precision precision) const override;
  void forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in, TrainWorkspace& ws,
                     MatRef pred) const override;
  void backward_train(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                      double* grad) const override;

 private:
  int state_dim_, controlled_dim_;
  std::unique_ptr<WeightNetwork> network_;
  Vec output_scale_, attractor_, params_;
};

class BcPolicy final : public VelocityField {
 public:
  explicit BcPolicy(std::shared_ptr<const BcModel> model);  // the network must read the state
  int state_dim() const override { return model_->state_dim(); }
  int controlled_dim() const override { return model_->controlled_dim(); }
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }

 private:
  std::shared_ptr<const BcModel> model_;
  std::unique_ptr<NetworkWorkspace> ws_;
  Mat out_;
};

// The Cnn's trunk once per picture, its head once per control step.
class BcImagePolicy final : public ImageVelocityField {
 public:
  explicit BcImagePolicy(std::shared_ptr<const BcModel> model);  // the network must be a Cnn
  int state_dim() const override { return model_->controlled_dim(); }
  int controlled_dim() const override { return model_->controlled_dim(); }
  int image_height() const override { return cnn_.config().height; }
  int image_width() const override { return cnn_.config().width; }
  void set_image_pixels(const ConstVecRef& pixels) override;
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }

 private:
  std::shared_ptr<const BcModel> model_;
  const Cnn& cnn_;
  std::unique_ptr<NetworkWorkspace> trunk_ws_, head_ws_;
  Vec head_in_;
  Mat out_;
};

}  // namespace andp
