#include "andp/methods/andp/image_policy.hpp"

#include <stdexcept>
#include <string>

namespace andp {
namespace {

// The ANDP with the Cnn's head as its network: the same matrices, the head's parameters.
AndpModel make_head_model(const AndpModel& model, const Cnn& cnn) {
  AndpConfig cfg = model.config();
  cfg.state_dim = cnn.head().input_dim();
  AndpModel head(cfg, std::make_unique<Mlp>(cnn.head()), model.attractor());
  Vec p(head.num_params());
  const int m = model.network_offset();
  p.head(m) = model.params().head(m);
  p.tail(cnn.head().num_params()) = model.params().segment(m + cnn.head_offset(), cnn.head().num_params());
  head.set_params(p);
  return head;
}

}  // namespace

AndpImagePolicy::AndpImagePolicy(std::shared_ptr<const AndpModel> model)
    : model_(std::move(model)),
      cnn_(cnn_of(model_->network(), "AndpImagePolicy")),
      head_model_(make_head_model(*model_, cnn_)),
      trunk_ws_(cnn_.make_workspace(1)),
      ws_(head_model_, 1),
      head_in_(Vec::Zero(cnn_.head().input_dim())) {
  const int dc = model_->config().controlled_dim;
  if (cnn_.config().controlled_dim != dc || model_->config().state_dim != dc)
    throw std::invalid_argument("AndpImagePolicy: the cnn's controlled_dim (" +
                                std::to_string(cnn_.config().controlled_dim) +
                                ") and the model's state_dim (" + std::to_string(model_->config().state_dim) +
                                ") must equal d_c (" + std::to_string(dc) + ")");
  pixel_buffer_ = Vec::Zero(cnn_.config().height * cnn_.config().width);
}

void AndpImagePolicy::set_image_pixels(const ConstVecRef& pixels) {
  check_image_pixels(pixels, image_height() * image_width());
  MatRef features(head_in_.head(cnn_.num_features()));
  cnn_.features(model_->params().data() + model_->network_offset(), pixels, *trunk_ws_, features);
  has_image_ = true;
}

void AndpImagePolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  const int dc = controlled_dim();
  if (x.size() != dc || xdot_c.size() != dc)
    throw std::invalid_argument("AndpImagePolicy: evaluate needs x_c and xdot_c of size " +
                                std::to_string(dc));
  require_image();
  head_in_.tail(dc) = x;
  head_model_.forward(x, head_in_, ws_);
  xdot_c = ws_.velocity.col(0);
}

}  // namespace andp
