#include "andp/learn/rollout_loss.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace andp {
namespace {

void check_rollout_inputs(const RegressionModel& model, const RolloutDemos& d, const Vec& dim_weights,
                          const RolloutLossConfig& cfg) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("rollout loss: " + what); };
  if (!model.has_input_gradient()) fail("the model offers no input gradient");
  const Eigen::Index m = d.xc.cols(), dc = model.controlled_dim();
  if (d.xc.rows() != dc || dim_weights.size() != dc) fail("positions and weights need d_c rows");
  if (d.net_in.cols() != m || d.t.size() != m || static_cast<Eigen::Index>(d.demo_of_sample.size()) != m)
    fail("xc, net_in, t and demo_of_sample need the same number of samples");
  if (d.xc_row < 0 || d.xc_row + dc > d.net_in.rows()) fail("xc_row places x_c outside the network input");
  if (!d.xc.allFinite() || !d.t.allFinite()) fail("the demos contain NaN or Inf");
  if (cfg.steps < 1 || cfg.steps > 1000) fail("steps must be in [1, 1000], got " + std::to_string(cfg.steps));
  if (cfg.stride < 1) fail("stride must be >= 1, got " + std::to_string(cfg.stride));
  if (!(cfg.weight >= 0) || !std::isfinite(cfg.weight)) fail("weight must be finite and >= 0");
  if (cfg.chunk < 1) fail("chunk must be >= 1");
}

}  // namespace

RolloutLossObjective::RolloutLossObjective(Objective& base, const RegressionModel& model,
                                           const RolloutDemos& demos, const Vec& dim_weights,
                                           const RolloutLossConfig& cfg)
    : base_(base), model_(model), demos_(demos), dim_weights_(dim_weights), cfg_(cfg) {
  check_rollout_inputs(model, demos, dim_weights, cfg);
  const int m = static_cast<int>(demos.xc.cols());
  if (m > base.num_samples())
    throw std::invalid_argument("rollout loss: more demo samples than the base objective has");
  // A window takes up to K steps of r samples and stops at its demo's last sample (its last step may be
  // shorter): every sample but a demo's last starts one, so demos of any length train.
  window_steps_.assign(m, 0);
  window_end_.assign(m, 0);
  for (int s = m - 1; s >= 0; --s) {
    const bool last = s + 1 == m || demos.demo_of_sample[s + 1] != demos.demo_of_sample[s];
    window_end_[s] = last ? s : window_end_[s + 1];
  }
  for (int s = 0; s < m; ++s) {
    int k = 0;
    while (k < cfg.steps && sample_at(s, k) < window_end_[s] &&
           demos.t[sample_at(s, k + 1)] > demos.t[sample_at(s, k)])
      ++k;
    window_steps_[s] = k;
    num_windows_ += k > 0;
  }
  if (num_windows_ == 0)
    throw std::invalid_argument("rollout loss: no demo has two samples with increasing times");
  const int dc = model.controlled_dim(), cap = cfg.chunk;
  for (int k = 0; k < cfg.steps; ++k) ws_.push_back(model.make_train_workspace(cap, Precision::kFloat64));
  residual_.assign(cfg.steps, Mat(dc, cap));
  step_h_.resize(cfg.steps, cap);
  x_.resize(dc, cap);
  v_.resize(dc, cap);
  adjoint_.resize(dc, cap);
  grad_v_.resize(dc, cap);
  grad_xc_.resize(dc, cap);
  in_.resize(demos.net_in.rows(), cap);
  grad_in_.resize(demos.net_in.rows(), cap);
  starts_.reserve(m);
}

RolloutLossObjective::~RolloutLossObjective() = default;

double RolloutLossObjective::evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) {
  double loss = base_.evaluate(params, samples, grad);
  if (cfg_.weight > 0) loss += rollout_loss(params, samples, grad);
  return loss;
}

double RolloutLossObjective::rollout_loss(const Vec& params, const std::vector<int>& samples, Vec* grad) {
  starts_.clear();
  const int m = static_cast<int>(window_steps_.size());
  double steps = 0;
  for (int s : samples)
    if (s >= 0 && s < m && window_steps_[s] > 0) {
      starts_.push_back(s);
      steps += window_steps_[s];
    }
  if (starts_.empty()) return 0.0;
  if (grad && grad->size() != num_params()) grad->setZero(num_params());
  const double scale = cfg_.weight / steps;
  double loss = 0;
  for (size_t first = 0; first < starts_.size(); first += cfg_.chunk) {
    const int n = static_cast<int>(std::min<size_t>(cfg_.chunk, starts_.size() - first));
    loss += evaluate_chunk(params, starts_, first, n, scale, grad ? grad->data() : nullptr);
  }
  return loss;
}

double RolloutLossObjective::evaluate_chunk(const Vec& params, const std::vector<int>& starts, size_t first,
                                            int n, double scale, double* grad) {
  const int dc = model_.controlled_dim(), row = demos_.xc_row;
  auto x = x_.leftCols(n);
  auto in = in_.leftCols(n);
  auto v = v_.leftCols(n);
  for (int b = 0; b < n; ++b) {
    const int s = starts[first + b];
    x.col(b) = demos_.xc.col(s);
    in.col(b) = demos_.net_in.col(s);
  }
  double loss = 0;
  for (int k = 0; k < cfg_.steps; ++k) {
    in.middleRows(row, dc) = x;
    model_.forward_train(params, x, in, *ws_[k], v);
    auto res = residual_[k].leftCols(n);
    for (int b = 0; b < n; ++b) {
      const int s = starts[first + b];
      if (k >= window_steps_[s]) {  // the window has ended: the state stays, nothing is scored
        step_h_(k, b) = 0;
        res.col(b).setZero();
        continue;
      }
      const double h = demos_.t[sample_at(s, k + 1)] - demos_.t[sample_at(s, k)];
      step_h_(k, b) = h;
      x.col(b) += h * v.col(b);
      res.col(b) = x.col(b) - demos_.xc.col(sample_at(s, k + 1));
    }
    loss += scale * (res.array().square().colwise() * dim_weights_.array()).sum();
  }
  if (!grad) return loss;
  // Adjoint of x_{k+1} = x_k + h f(x_k): a_k = dL/dx_k = a_{k+1} + J_k^T (h a_{k+1}) + (direct term at x_k),
  // and the parameters collect (df/dtheta)^T (h a_{k+1}) at every step.
  auto a = adjoint_.leftCols(n);
  a.setZero();
  auto gv = grad_v_.leftCols(n);
  auto gxc = grad_xc_.leftCols(n);
  auto gin = grad_in_.leftCols(n);
  for (int k = cfg_.steps - 1; k >= 0; --k) {
    a += (2.0 * scale) * (residual_[k].leftCols(n).array().colwise() * dim_weights_.array()).matrix();
    gv = (a.array().rowwise() * step_h_.row(k).head(n).array()).matrix();
    model_.backward_train_inputs(params, gv, *ws_[k], grad, gxc, gin);
    a += gxc + gin.middleRows(row, dc);
  }
  return loss;
}

}  // namespace andp
