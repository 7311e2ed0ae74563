#include "andp/learn/objective.hpp"

#include <algorithm>
#include <stdexcept>

namespace andp {

Vec velocity_dimension_weights(const ConstMatRef& xdot, const std::string& scheme) {
  const int d = static_cast<int>(xdot.rows());
  Vec ms = xdot.array().square().rowwise().mean();
  // Both schemes divide by a mean square velocity so the loss is dimensionless (a fraction of the data's
  // velocity variance): learning rates and tolerances then do not depend on the units of the demos.
  if (scheme == "uniform") return Vec::Constant(d, 1.0 / std::max(1e-300, ms.mean()));
  if (scheme != "inverse_variance")
    throw std::invalid_argument("unknown loss weighting '" + scheme +
                                "' (expected uniform or inverse_variance)");
  const double floor = std::max(1e-12, 1e-4 * ms.maxCoeff());  // a motionless dimension must not explode
  return ms.cwiseMax(floor).cwiseInverse();
}

RegressionObjective::RegressionObjective(const RegressionModel& model, const Mat& xc, const Mat& net_in,
                                         const Mat& target, const Vec& dim_weights, int chunk)
    : model_(model), xc_(xc), net_in_(net_in), target_(target), dim_weights_(dim_weights), chunk_(chunk) {
  if (xc.cols() != target.cols() || net_in.cols() != target.cols() || xc.rows() != target.rows() ||
      dim_weights.size() != target.rows() || target.rows() != model.controlled_dim())
    throw std::invalid_argument("objective: data matrices have inconsistent sizes");
  if (target.cols() < 1) throw std::invalid_argument("objective: no training samples");
  if (chunk_ < 1) throw std::invalid_argument("objective: the chunk size must be >= 1");
  ws_ = model_.make_train_workspace(chunk_);
  xc_buf_.resize(xc.rows(), chunk_);
  in_buf_.resize(net_in.rows(), chunk_);
  target_buf_.resize(target.rows(), chunk_);
  pred_buf_.resize(target.rows(), chunk_);
  grad_buf_.resize(target.rows(), chunk_);
}

void RegressionObjective::set_direction_weight(double c) {
  if (!(c >= 0.0) || !std::isfinite(c))
    throw std::invalid_argument("objective: direction_weight must be >= 0");
  direction_weight_ = c;
}

double RegressionObjective::evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) {
  if (samples.empty()) throw std::invalid_argument("objective: empty sample set");
  if (grad) grad->setZero(num_params());
  const double inv_m = 1.0 / static_cast<double>(samples.size());
  double loss = 0.0;
  for (size_t start = 0; start < samples.size(); start += chunk_) {
    const int n = static_cast<int>(std::min<size_t>(chunk_, samples.size() - start));
    for (int k = 0; k < n; ++k) {
      const int s = samples[start + k];
      xc_buf_.col(k) = xc_.col(s);
      in_buf_.col(k) = net_in_.col(s);
      target_buf_.col(k) = target_.col(s);
    }
    auto pred = pred_buf_.leftCols(n);
    model_.forward_train(params, xc_buf_.leftCols(n), in_buf_.leftCols(n), *ws_, pred);
    auto diff = grad_buf_.leftCols(n);
    diff = pred - target_buf_.leftCols(n);
    loss += (diff.array().square().colwise() * dim_weights_.array()).sum() * inv_m;
    if (grad) diff = (2.0 * inv_m) * (diff.array().colwise() * dim_weights_.array()).matrix();
    if (direction_weight_ > 0) {
      // 1 - cos(p, t); d cos / dp = (t / |t| - cos p / |p|) / |p|. Motionless targets or predictions add 0.
      for (int k = 0; k < n; ++k) {
        const auto p = pred.col(k);
        const auto t = target_buf_.col(k);
        const double np = p.norm(), nt = t.norm();
        if (!(np > 0) || !(nt > 0)) continue;
        const double cos = p.dot(t) / (np * nt);
        loss += direction_weight_ * (1.0 - cos) * inv_m;
        if (grad) diff.col(k) -= (direction_weight_ * inv_m / np) * (t / nt - cos * p / np);
      }
    }
    if (grad) model_.backward_train(params, diff, *ws_, grad->data());
  }
  return loss;
}

}  // namespace andp
