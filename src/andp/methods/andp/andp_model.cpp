#include "andp/methods/andp/andp_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "andp/core/limits.hpp"
#include "andp/methods/andp/image_policy.hpp"
#include "common/eigen_json.hpp"

namespace andp {

AndpWorkspace::AndpWorkspace(const AndpModel& model, int max_batch, Precision precision)
    : capacity(max_batch) {
  const auto& cfg = model.config();
  const int n = cfg.num_systems, d = cfg.controlled_dim;
  net = model.network().make_workspace(max_batch, precision);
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
  if (cfg.learned_metric) {
    metric.resize(d, d);
    metric_inv.resize(d, d);
    grad_metric.resize(d, d);
    y.resize(d, max_batch);
    velocity_y.resize(d, max_batch);
    grad_y.resize(d, max_batch);
  }
  grad_e_y.resize(d, max_batch);
}

int metric_num_params(int dim) { return dim * (dim + 1) / 2; }

void build_metric(const double* p, int dim, MatRef r) {
  r.setZero();
  for (int row = 0; row < dim; ++row)
    for (int c = 0; c <= row; ++c, ++p) r(row, c) = row == c ? softplus(*p) + kMetricDiagonalFloor : *p;
}

void metric_backward(const double* p, int dim, const ConstMatRef& grad_r, double* grad) {
  for (int row = 0; row < dim; ++row)
    for (int c = 0; c <= row; ++c, ++p, ++grad)
      *grad += row == c ? grad_r(row, c) / (1.0 + std::exp(-*p)) : grad_r(row, c);  // softplus' = sigmoid
}

namespace {
// R^-1 of a lower-triangular R with a positive diagonal, without allocating.
void invert_lower(const Mat& r, Mat& inv) {
  inv.setIdentity(r.rows(), r.cols());
  r.triangularView<Eigen::Lower>().solveInPlace(inv);
}
}  // namespace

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
  rebuild_cache();
}

void AndpModel::rebuild_cache() {
  const int d = cfg_.controlled_dim;
  matrices_.build(params_.data(), a_all_);
  metric_.resize(d, d);
  if (cfg_.learned_metric)
    build_metric(params_.data() + metric_offset(), d, metric_);
  else
    metric_.setIdentity();
  invert_lower(metric_, metric_inv_);
}

AndpModel::AndpModel(const AndpModel& o)
    : Model(o),
      RegressionModel(o),
      cfg_(o.cfg_),
      network_(o.network_->clone()),
      matrices_(o.matrices_),
      attractor_(o.attractor_),
      params_(o.params_),
      a_all_(o.a_all_),
      metric_(o.metric_),
      metric_inv_(o.metric_inv_) {}

void AndpModel::set_params(const Vec& params) {
  if (params.size() != num_params())
    throw std::invalid_argument("andp: expected " + std::to_string(num_params()) + " parameters, got " +
                                std::to_string(params.size()));
  if (!params.allFinite()) throw std::invalid_argument("andp: parameters contain NaN or Inf");
  params_ = params;
  rebuild_cache();
}

void AndpModel::initialize(double rate, double eps_fraction, std::mt19937_64& rng) {
  if (!(rate > 0.0) || !std::isfinite(rate)) rate = 1.0;
  if (!(eps_fraction > 0.0) || eps_fraction >= 1.0)
    throw std::invalid_argument("andp: eps_fraction must be in (0, 1)");
  cfg_.eps = eps_fraction * rate;
  matrices_ = StableMatrices(cfg_.controlled_dim, cfg_.num_systems, cfg_.eps);
  Vec p(num_params());
  matrices_.init_params(p.data(), rate, 0.05, rng);
  if (cfg_.learned_metric) {  // R = I: training starts from the Euclidean V
    double* m = p.data() + metric_offset();
    for (int row = 0; row < cfg_.controlled_dim; ++row)
      for (int c = 0; c <= row; ++c) *m++ = row == c ? softplus_inverse(1.0 - kMetricDiagonalFloor) : 0.0;
  }
  network_->init_params(p.data() + network_offset(), rng);
  set_params(p);
}

void AndpModel::forward(const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const {
  forward_core(params_.data(), a_all_, metric_, metric_inv_, xc, net_in, ws);
}

void AndpModel::forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                              AndpWorkspace& ws) const {
  matrices_.build(params.data(), ws.a_all);
  if (cfg_.learned_metric) {
    build_metric(params.data() + metric_offset(), cfg_.controlled_dim, ws.metric);
    invert_lower(ws.metric, ws.metric_inv);
    forward_core(params.data(), ws.a_all, ws.metric, ws.metric_inv, xc, net_in, ws);
  } else {
    forward_core(params.data(), ws.a_all, metric_, metric_inv_, xc, net_in, ws);
  }
}

void AndpModel::forward_core(const double* params, const Mat& a_all, const Mat& metric, const Mat& metric_inv,
                             const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const {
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
  const bool learned = cfg_.learned_metric;
  if (learned) ws.y.leftCols(n).noalias() = metric.triangularView<Eigen::Lower>() * e;
  const auto ye = learned ? ws.y.leftCols(n) : ws.error.leftCols(n);  // what the systems act on
  auto vy = learned ? ws.velocity_y.leftCols(n) : ws.velocity.leftCols(n);
  vy.setZero();
  for (int i = 0; i < cfg_.num_systems; ++i) {
    auto ui = ws.u[i].leftCols(n);
    ui.noalias() = a_all.middleCols(i * d, d) * ye;
    vy.array() += ui.array().rowwise() * w.row(i).array();
  }
  if (learned) ws.velocity.leftCols(n).noalias() = metric_inv.triangularView<Eigen::Lower>() * vy;
}

void AndpModel::backward_train(const Vec& params, const ConstMatRef& grad_v, AndpWorkspace& ws, double* grad,
                               MatRef* grad_xc, MatRef* grad_net_in) const {
  const int n = ws.batch, d = cfg_.controlled_dim;
  if (grad_v.rows() != d || grad_v.cols() != n)
    throw std::invalid_argument("andp: backward dimensions do not match the last forward");
  if ((grad_xc && (grad_xc->rows() != d || grad_xc->cols() != n)) ||
      (grad_net_in && (grad_net_in->rows() != network_->input_dim() || grad_net_in->cols() != n)))
    throw std::invalid_argument("andp: input gradient buffers do not match the last forward");
  auto w = ws.weights.leftCols(n);
  auto gw = ws.grad_weights.leftCols(n);
  const bool learned = cfg_.learned_metric;
  // With a learned metric the systems act on y = R e and v = R^-1 v_y: the loss gradient reaches the
  // systems as g_y = R^-T g.
  if (learned)
    ws.grad_y.leftCols(n).noalias() = ws.metric_inv.transpose().triangularView<Eigen::Upper>() * grad_v;
  const ConstMatRef gy = learned ? ConstMatRef(ws.grad_y.leftCols(n)) : grad_v;
  const auto ye = learned ? ws.y.leftCols(n) : ws.error.leftCols(n);
  for (int i = 0; i < cfg_.num_systems; ++i) {
    auto ui = ws.u[i].leftCols(n);
    gw.row(i) = (gy.array() * ui.array()).colwise().sum().matrix();
    // dL/dA_i = sum_s w_i(s) g_y(s) y(s)^T
    ws.grad_a.middleCols(i * d, d).noalias() =
        (gy.array().rowwise() * w.row(i).array()).matrix() * ye.transpose();
  }
  matrices_.backward(params.data(), ws.grad_a, grad);
  if (learned || grad_xc) {
    // dL/dy = sum_i w_i A_i^T g_y (y = e without a learned metric).
    auto gey = ws.grad_e_y.leftCols(n);
    gey.setZero();
    for (int i = 0; i < cfg_.num_systems; ++i) {
      gey.noalias() +=
          ws.a_all.middleCols(i * d, d).transpose() * (gy.array().rowwise() * w.row(i).array()).matrix();
    }
    if (learned) {
      // dL/dR = (dL/dy) e^T - g_y v^T.
      ws.grad_metric.noalias() = gey * ws.error.leftCols(n).transpose();
      ws.grad_metric.noalias() -= gy * ws.velocity.leftCols(n).transpose();
      metric_backward(params.data() + metric_offset(), d, ws.grad_metric, grad + metric_offset());
    }
    // e = x* - x_c: dL/dx_c = -dL/de = -R^T dL/dy.
    if (grad_xc && learned)
      grad_xc->noalias() = -(ws.metric.transpose().triangularView<Eigen::Upper>() * gey);
    else if (grad_xc)
      *grad_xc = -gey;
  }
  // Softmax backward: dlogit = w .* (dw - <w, dw>)
  auto gl = ws.grad_logits.leftCols(n);
  gl = (w.array() * (gw.rowwise() - (w.array() * gw.array()).colwise().sum().matrix()).array()).matrix();
  network_->backward(params.data() + network_offset(), gl, *ws.net, grad + network_offset(), grad_net_in);
}

AndpStatePolicy::AndpStatePolicy(std::shared_ptr<const AndpModel> model)
    : model_(std::move(model)), ws_(*model_, 1) {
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

Vec AndpModel::decay_mask() const {
  Vec mask = Vec::Zero(num_params());
  network_->decay_mask(mask.data() + network_offset());
  return mask;
}

std::unique_ptr<TrainWorkspace> AndpModel::make_train_workspace(int max_batch, Precision precision) const {
  return std::make_unique<AndpWorkspace>(*this, max_batch, precision);
}

void AndpModel::forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                              TrainWorkspace& ws, MatRef pred) const {
  auto& w = dynamic_cast<AndpWorkspace&>(ws);
  forward_train(params, xc, net_in, w);
  pred = w.velocity.leftCols(xc.cols());
}

void AndpModel::backward_train(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                               double* grad) const {
  backward_train(params, grad_pred, dynamic_cast<AndpWorkspace&>(ws), grad);
}

void AndpModel::backward_train_inputs(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                                      double* grad, MatRef grad_xc, MatRef grad_net_in) const {
  backward_train(params, grad_pred, dynamic_cast<AndpWorkspace&>(ws), grad, &grad_xc, &grad_net_in);
}

std::unique_ptr<VelocityField> AndpModel::make_policy() const {
  require_state_model();
  return std::make_unique<AndpStatePolicy>(self<AndpModel>());
}

std::unique_ptr<ImageVelocityField> AndpModel::make_image_policy() const {
  require_image_model();
  return std::make_unique<AndpImagePolicy>(self<AndpModel>());
}

void AndpModel::write_fields(nlohmann::json& j) const {
  j["andp"] = {{"num_systems", cfg_.num_systems},
               {"eps", cfg_.eps},
               {"learned_metric", cfg_.learned_metric},
               {"attractor", nlohmann::json(attractor_)}};
  j["network"] = network_->to_json();
  j["num_params"] = num_params();
  j["params"] = nlohmann::json(params_);
}

std::shared_ptr<AndpModel> AndpModel::from_fields(const nlohmann::json& j, int d, int dc) {
  auto network = read_network_field(j);
  const int num_params = read_json_int(j, "num_params", 0, static_cast<int>(kMaxParams));
  const Vec params = read_json_vector(j, "params", num_params);
  if (!j.contains("andp")) throw std::runtime_error("missing field 'andp'");
  const auto& a = j.at("andp");
  AndpConfig cfg;
  cfg.state_dim = d;
  cfg.controlled_dim = dc;
  cfg.num_systems = read_json_int(a, "num_systems", 1, kMaxSystems);
  if (!a.contains("eps") || !a.at("eps").is_number())
    throw std::runtime_error("field 'andp.eps' must be a number");
  cfg.eps = a.at("eps").get<double>();
  if (!(cfg.eps > 0) || !std::isfinite(cfg.eps)) throw std::runtime_error("field 'andp.eps' must be > 0");
  if (a.contains("learned_metric")) {  // absent in files written before the metric existed: R = I
    if (!a.at("learned_metric").is_boolean())
      throw std::runtime_error("field 'andp.learned_metric' must be true or false");
    cfg.learned_metric = a.at("learned_metric").get<bool>();
  }
  const Vec attractor = read_json_vector(a, "attractor", dc);
  auto model = std::make_shared<AndpModel>(cfg, std::move(network), attractor);
  if (model->num_params() != num_params)
    throw std::runtime_error("field 'num_params' is " + std::to_string(num_params) +
                             " but the architecture has " + std::to_string(model->num_params()));
  model->set_params(params);
  return model;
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
