#include "andp/learn/objective.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "andp/learn/worker_pool.hpp"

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
                                         const Mat& target, const Vec& dim_weights, int chunk, int parts,
                                         Precision precision)
    : model_(model), xc_(xc), net_in_(net_in), target_(target), dim_weights_(dim_weights), chunk_(chunk) {
  if (xc.cols() != target.cols() || net_in.cols() != target.cols() || xc.rows() != target.rows() ||
      dim_weights.size() != target.rows() || target.rows() != model.controlled_dim())
    throw std::invalid_argument("objective: data matrices have inconsistent sizes");
  if (target.cols() < 1) throw std::invalid_argument("objective: no training samples");
  if (chunk_ < 1) throw std::invalid_argument("objective: the chunk size must be >= 1");
  if (parts < 1 || parts > chunk_)
    throw std::invalid_argument("objective: parts must be in [1, chunk = " + std::to_string(chunk_) +
                                "], got " + std::to_string(parts));
  const int part_cap = (chunk_ + parts - 1) / parts;
  parts_.resize(parts);
  for (Part& part : parts_) {
    part.ws = model_.make_train_workspace(part_cap, precision);
    part.xc_buf.resize(xc.rows(), part_cap);
    part.in_buf.resize(net_in.rows(), part_cap);
    part.target_buf.resize(target.rows(), part_cap);
    part.pred_buf.resize(target.rows(), part_cap);
    part.grad_buf.resize(target.rows(), part_cap);
  }
  for (int p = 1; p < parts; ++p) parts_[p].grad.resize(model_.num_params());
  pool_ = std::make_unique<WorkerPool>(WorkerPool::threads_for(parts));
  const double rms_speed = std::sqrt(target.colwise().squaredNorm().mean());
  relative_floor_sq_ = std::max(1e-300, std::pow(kRelativeSpeedFloor * rms_speed, 2));
}

RegressionObjective::~RegressionObjective() = default;

void RegressionObjective::set_direction_weight(double c) {
  if (!(c >= 0.0) || !std::isfinite(c))
    throw std::invalid_argument("objective: direction_weight must be >= 0");
  direction_weight_ = c;
}

void RegressionObjective::set_terms(const RegressionTerms& terms) {
  set_direction_weight(terms.direction_weight);
  if (!(terms.relative_weight >= 0.0) || !std::isfinite(terms.relative_weight))
    throw std::invalid_argument("objective: relative_weight must be >= 0");
  relative_weight_ = terms.relative_weight;
}

void RegressionObjective::evaluate_part(const Vec& params, const std::vector<int>& samples, size_t first,
                                        int n, double inv_m, Part& part, double* grad) {
  for (int k = 0; k < n; ++k) {
    const int s = samples[first + k];
    part.xc_buf.col(k) = xc_.col(s);
    part.in_buf.col(k) = net_in_.col(s);
    part.target_buf.col(k) = target_.col(s);
  }
  auto pred = part.pred_buf.leftCols(n);
  model_.forward_train(params, part.xc_buf.leftCols(n), part.in_buf.leftCols(n), *part.ws, pred);
  auto diff = part.grad_buf.leftCols(n);
  diff = pred - part.target_buf.leftCols(n);
  part.loss += (diff.array().square().colwise() * dim_weights_.array()).sum() * inv_m;
  if (grad) diff = (2.0 * inv_m) * (diff.array().colwise() * dim_weights_.array()).matrix();
  if (relative_weight_ > 0) {
    // c_r |p - t|^2 / (|t|^2 + delta^2); diff holds p - t, or its scaled gradient when grad is set.
    for (int k = 0; k < n; ++k) {
      const auto t = part.target_buf.col(k);
      const double w = relative_weight_ * inv_m / (t.squaredNorm() + relative_floor_sq_);
      const auto p = pred.col(k);
      part.loss += w * (p - t).squaredNorm();
      if (grad) diff.col(k) += (2.0 * w) * (p - t);
    }
  }
  if (direction_weight_ > 0) {
    // 1 - cos(p, t); d cos / dp = (t / |t| - cos p / |p|) / |p|. Motionless targets or predictions add 0.
    for (int k = 0; k < n; ++k) {
      const auto p = pred.col(k);
      const auto t = part.target_buf.col(k);
      const double np = p.norm(), nt = t.norm();
      if (!(np > 0) || !(nt > 0)) continue;
      const double cos = p.dot(t) / (np * nt);
      part.loss += direction_weight_ * (1.0 - cos) * inv_m;
      if (grad) diff.col(k) -= (direction_weight_ * inv_m / np) * (t / nt - cos * p / np);
    }
  }
  if (grad) model_.backward_train(params, diff, *part.ws, grad);
}

double RegressionObjective::evaluate(const Vec& params, const std::vector<int>& samples, Vec* grad) {
  if (samples.empty()) throw std::invalid_argument("objective: empty sample set");
  if (grad) grad->setZero(num_params());
  const int n_parts = parts();
  const double inv_m = 1.0 / static_cast<double>(samples.size());
  for (Part& part : parts_) part.loss = 0.0;
  for (size_t start = 0; start < samples.size(); start += chunk_) {
    const int n = static_cast<int>(std::min<size_t>(chunk_, samples.size() - start));
    auto job = [&](int p) {
      Part& part = parts_[p];
      if (grad && p > 0 && start == 0) part.grad.setZero();
      const int lo = static_cast<int>(static_cast<std::int64_t>(n) * p / n_parts);
      const int hi = static_cast<int>(static_cast<std::int64_t>(n) * (p + 1) / n_parts);
      if (hi > lo)
        evaluate_part(params, samples, start + lo, hi - lo, inv_m, part,
                      grad ? (p == 0 ? grad->data() : part.grad.data()) : nullptr);
    };
    pool_->run(n_parts, job);
  }
  if (grad && n_parts > 1) {
    // grad = g_0 + g_1 + ... in part order for every entry; the entries are split among the threads.
    const Eigen::Index size = grad->size();
    auto reduce = [&](int slice) {
      const Eigen::Index lo = size * slice / n_parts, hi = size * (slice + 1) / n_parts;
      for (int p = 1; p < n_parts; ++p) grad->segment(lo, hi - lo) += parts_[p].grad.segment(lo, hi - lo);
    };
    pool_->run(n_parts, reduce);
  }
  double loss = parts_[0].loss;
  for (int p = 1; p < n_parts; ++p) loss += parts_[p].loss;
  return loss;
}

}  // namespace andp
