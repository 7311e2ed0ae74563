#pragma once
// The image-conditioned ANDP of the multi-task experiment: the ANDP whose weight network is a Cnn. The
// convolutional trunk runs once per camera picture (set_image), the fully connected head and the linear
// systems once per control step (evaluate); see methods/image_input.hpp.
#include <memory>

#include "andp/core/cnn.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/image_input.hpp"

namespace andp {

class AndpImagePolicy final : public ImageVelocityField {
 public:
  // The model's network must be a Cnn whose controlled_dim equals the model's d_c, and state_dim == d_c.
  explicit AndpImagePolicy(std::shared_ptr<const AndpModel> model);
  int state_dim() const override { return model_->config().controlled_dim; }
  int controlled_dim() const override { return model_->config().controlled_dim; }
  int image_height() const override { return cnn_.config().height; }
  int image_width() const override { return cnn_.config().width; }
  void set_image_pixels(const ConstVecRef& pixels) override;
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }
  Vec last_weights() const { return ws_.weights.col(0); }  // mixing weights of the last evaluate()
  const AndpModel& model() const { return *model_; }

 private:
  std::shared_ptr<const AndpModel> model_;
  const Cnn& cnn_;
  AndpModel head_model_;  // same A_i, the Cnn's head as the weight network: input [features; x_c]
  std::unique_ptr<NetworkWorkspace> trunk_ws_;
  AndpWorkspace ws_;
  Vec head_in_;
};

}  // namespace andp
