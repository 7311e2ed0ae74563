#include "andp/andp_model.hpp"

#include <algorithm>
#include <stdexcept>

namespace andp {

AndpWorkspace::AndpWorkspace(const AndpModel& model, int max_batch) : capacity(max_batch) {
  const auto& cfg = model.config();
  const int n = cfg.num_systems, d = cfg.controlled_dim;
  net = model.network().make_workspace(max_batch);
  net_in.resize(model.network().input_dim(), max_batch);
  logits.resize(n, max_batch);
  weights.resize(n, max_batch);
  error.resize(d, max_batch);
  u.assign(n, Mat(d, max_batch));
  velocity.resize(d, max_batch);
  grad_logits.resize(n, max_batch);
  grad_weights.resize(n, max_batch);
  a_all.resize(d, d * n);
  grad_a.resize(d, d * n);
}

AndpModel::AndpModel(const AndpConfig& cfg, std::unique_ptr<WeightNetwork> network, const Vec& attractor)
    : cfg_(cfg), network_(std::move(network)), attractor_(attractor) {
  if (!network_) throw std::invalid_argument("andp: a weight network is required");
  if (cfg_.controlled_dim < 1 || cfg_.controlled_dim > cfg_.state_dim)
    throw std::invalid_argument("andp: controlled_dim must be in 1..state_dim");
  if (cfg_.num_systems < 1) throw std::invalid_argument("andp: num_systems must be >= 1");
  if (network_->output_dim() != cfg_.num_systems)
    throw std::invalid_argument("andp: the network outputs " + std::to_string(network_->output_dim()) +
                                " weights but num_systems is " + std::to_string(cfg_.num_systems));
  if (attractor_.size() != cfg_.controlled_dim || !attractor_.allFinite())
    throw std::invalid_argument("andp: the attractor must have controlled_dim finite entries");
  matrices_ = StableMatrices(cfg_.controlled_dim, cfg_.num_systems, cfg_.eps);
  params_ = Vec::Zero(num_params());
  a_all_ = Mat::Zero(cfg_.controlled_dim, cfg_.controlled_dim * cfg_.num_systems);
  matrices_.build(params_.data(), a_all_);
}

AndpModel::AndpModel(const AndpModel& o)
    : cfg_(o.cfg_), network_(o.network_->clone()), matrices_(o.matrices_), attractor_(o.attractor_),
      params_(o.params_), a_all_(o.a_all_) {}

void AndpModel::set_params(const Vec& params) {
  if (params.size() != num_params())
    throw std::invalid_argument("andp: expected " + std::to_string(num_params()) + " parameters, got " +
                                std::to_string(params.size()));
  if (!params.allFinite()) throw std::invalid_argument("andp: parameters contain NaN or Inf");
  params_ = params;
  matrices_.build(params_.data(), a_all_);
}

void AndpModel::initialize(double rate, double eps_fraction, std::mt19937_64& rng) {
  if (!(rate > 0.0) || !std::isfinite(rate)) rate = 1.0;
  if (!(eps_fraction > 0.0) || eps_fraction >= 1.0)
    throw std::invalid_argument("andp: eps_fraction must be in (0, 1)");
  cfg_.eps = eps_fraction * rate;
  matrices_ = StableMatrices(cfg_.controlled_dim, cfg_.num_systems, cfg_.eps);
  Vec p(num_params());
  matrices_.init_params(p.data(), rate, 0.05, rng);
  network_->init_params(p.data() + network_offset(), rng);
  set_params(p);
}

void AndpModel::forward(const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const {
  forward_core(params_.data(), a_all_, xc, net_in, ws);
}

void AndpModel::forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                              AndpWorkspace& ws) const {
  matrices_.build(params.data(), ws.a_all);
  forward_core(params.data(), ws.a_all, xc, net_in, ws);
}

void AndpModel::forward_core(const double* params, const Mat& a_all, const ConstMatRef& xc,
                             const ConstMatRef& net_in, AndpWorkspace& ws) const {
  const int n = static_cast<int>(xc.cols());
  const int d = cfg_.controlled_dim;
  if (xc.rows() != d || net_in.cols() != n || n > ws.capacity)
    throw std::invalid_argument("andp: forward dimensions do not match the model or workspace");
  ws.batch = n;
  auto logits = ws.logits.leftCols(n);
  network_->forward(params + network_offset(), net_in, *ws.net, logits);
  // Softmax with the max subtracted: weights are positive and sum to one for any logits.
  auto w = ws.weights.leftCols(n);
  // Column by column: a rowwise broadcast of a colwise reduction would allocate a temporary.
  for (int s = 0; s < n; ++s) {
    w.col(s) = (logits.col(s).array() - logits.col(s).maxCoeff()).exp().matrix();
    w.col(s) /= w.col(s).sum();
  }
  auto e = ws.error.leftCols(n);
  e = (-xc).colwise() + attractor_;
  auto v = ws.velocity.leftCols(n);
  v.setZero();
  for (int i = 0; i < cfg_.num_systems; ++i) {
    auto ui = ws.u[i].leftCols(n);
    ui.noalias() = a_all.middleCols(i * d, d) * e;
    v.array() += ui.array().rowwise() * w.row(i).array();
  }
}

void AndpModel::backward_train(const Vec& params, const ConstMatRef& grad_v, AndpWorkspace& ws, double* grad) const {
  const int n = ws.batch, d = cfg_.controlled_dim;
  if (grad_v.rows() != d || grad_v.cols() != n)
    throw std::invalid_argument("andp: backward dimensions do not match the last forward");
  auto w = ws.weights.leftCols(n);
  auto e = ws.error.leftCols(n);
  auto gw = ws.grad_weights.leftCols(n);
  for (int i = 0; i < cfg_.num_systems; ++i) {
    auto ui = ws.u[i].leftCols(n);
    gw.row(i) = (grad_v.array() * ui.array()).colwise().sum().matrix();
    // dL/dA_i = sum_s w_i(s) g(s) e(s)^T
    ws.grad_a.middleCols(i * d, d).noalias() = (grad_v.array().rowwise() * w.row(i).array()).matrix() * e.transpose();
  }
  matrices_.backward(params.data(), ws.grad_a, grad);
  // Softmax backward: dlogit = w .* (dw - <w, dw>)
  auto gl = ws.grad_logits.leftCols(n);
  gl = (w.array() * (gw.rowwise() - (w.array() * gw.array()).colwise().sum().matrix()).array()).matrix();
  network_->backward(params.data() + network_offset(), gl, *ws.net, grad + network_offset());
}

AndpStatePolicy::AndpStatePolicy(std::shared_ptr<const AndpModel> model) : model_(std::move(model)), ws_(*model_, 1) {
  if (model_->network().input_dim() != model_->config().state_dim)
    throw std::invalid_argument("andp: a state policy needs a network whose input is the full state");
}

void AndpStatePolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  const int d = model_->config().controlled_dim;
  if (x.size() != state_dim() || xdot_c.size() != d)
    throw std::invalid_argument("andp: evaluate got a state of the wrong dimension");
  model_->forward(x.head(d), x, ws_);
  xdot_c = ws_.velocity.col(0);
}

AndpObjective::AndpObjective(const AndpModel& model, const Mat& xc, const Mat& net_in, const Mat& target,
                             const Vec& dim_weights)
    : RegressionObjective(xc, net_in, target, dim_weights), model_(model), ws_(model, chunk_size()) {}

Vec AndpObjective::decay_mask() const {
  Vec mask = Vec::Zero(model_.num_params());  // no decay on the A_i: shrinking them slows convergence
  model_.network().decay_mask(mask.data() + model_.network_offset());
  return mask;
}

void AndpObjective::forward_chunk(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                                  MatRef pred) {
  model_.forward_train(params, xc, net_in, ws_);
  pred = ws_.velocity.leftCols(xc.cols());
}

void AndpObjective::backward_chunk(const Vec& params, const ConstMatRef& grad_pred, double* grad) {
  model_.backward_train(params, grad_pred, ws_, grad);
}

double estimate_convergence_rate(const ConstMatRef& xc, const ConstMatRef& xdot, const Vec& attractor) {
  std::vector<double> rates;
  const double extent = (xc.colwise() - attractor).colwise().norm().maxCoeff();
  for (int s = 0; s < xc.cols(); ++s) {
    const double dist = (xc.col(s) - attractor).norm();
    const double speed = xdot.col(s).norm();
    if (dist > 1e-3 * extent && speed > 0) rates.push_back(speed / dist);
  }
  if (rates.empty()) return 1.0;
  std::nth_element(rates.begin(), rates.begin() + rates.size() / 2, rates.end());
  return rates[rates.size() / 2];
}

}  // namespace andp
