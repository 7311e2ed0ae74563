#include "andp/methods/bc/bc_model.hpp"

#include <stdexcept>

namespace andp {

BcModel::BcModel(int state_dim, int controlled_dim, const Mlp& network, const Vec& output_scale,
                 const Vec& attractor)
    : state_dim_(state_dim), controlled_dim_(controlled_dim), network_(network), output_scale_(output_scale),
      attractor_(attractor) {
  if (network_.input_dim() != state_dim || network_.output_dim() != controlled_dim)
    throw std::invalid_argument("bc: the network must map the state (" + std::to_string(state_dim) +
                                ") to the controlled velocity (" + std::to_string(controlled_dim) + ")");
  if (output_scale_.size() != controlled_dim || (output_scale_.array() <= 0).any() || !output_scale_.allFinite())
    throw std::invalid_argument("bc: output_scale must have controlled_dim positive entries");
  if (attractor_.size() != controlled_dim) throw std::invalid_argument("bc: attractor has the wrong size");
  params_ = Vec::Zero(num_params());
}

void BcModel::set_params(const Vec& params) {
  if (params.size() != num_params() || !params.allFinite())
    throw std::invalid_argument("bc: expected " + std::to_string(num_params()) + " finite parameters");
  params_ = params;
}

void BcModel::initialize(std::mt19937_64& rng) {
  Vec p(num_params());
  network_.init_params(p.data(), rng);
  set_params(p);
}

BcPolicy::BcPolicy(std::shared_ptr<const BcModel> model)
    : model_(std::move(model)), ws_(model_->network().make_workspace(1)), out_(model_->controlled_dim(), 1) {}

void BcPolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  if (x.size() != state_dim() || xdot_c.size() != controlled_dim())
    throw std::invalid_argument("bc: evaluate got a state of the wrong dimension");
  model_->network().forward(model_->params().data(), x, *ws_, out_);
  xdot_c = out_.col(0).cwiseProduct(model_->output_scale());
}

BcObjective::BcObjective(const BcModel& model, const Mat& x, const Mat& target, const Vec& dim_weights)
    : RegressionObjective(target, x, target, dim_weights), model_(model) {
  ws_ = model_.network().make_workspace(chunk_size());
  out_.resize(model_.controlled_dim(), chunk_size());
  grad_out_.resize(model_.controlled_dim(), chunk_size());
}

Vec BcObjective::decay_mask() const {
  Vec mask(num_params());
  model_.network().decay_mask(mask.data());
  return mask;
}

void BcObjective::forward_chunk(const Vec& params, const ConstMatRef&, const ConstMatRef& net_in, MatRef pred) {
  auto out = out_.leftCols(net_in.cols());
  model_.network().forward(params.data(), net_in, *ws_, out);
  pred = (out.array().colwise() * model_.output_scale().array()).matrix();
}

void BcObjective::backward_chunk(const Vec& params, const ConstMatRef& grad_pred, double* grad) {
  auto g = grad_out_.leftCols(grad_pred.cols());
  g = (grad_pred.array().colwise() * model_.output_scale().array()).matrix();
  model_.network().backward(params.data(), g, *ws_, grad);
}

}  // namespace andp
