#include "andp/core/stable_matrices.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include "andp/core/limits.hpp"

namespace andp {

double softplus(double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::abs(x))); }
double softplus_inverse(double y) { return y > 30.0 ? y : std::log(std::expm1(y)); }

StableMatrices::StableMatrices(int dim, int count, double eps) : dim_(dim), count_(count), eps_(eps) {
  if (dim < 1 || count < 1) throw std::invalid_argument("stable matrices: dim and count must be >= 1");
  check_size_limit(dim, kMaxControlledDim, "stable matrices: dim");
  check_size_limit(count, kMaxSystems, "stable matrices: count (systems N)");
  if (!(eps > 0.0) || !std::isfinite(eps)) throw std::invalid_argument("stable matrices: eps must be > 0");
}

// Layout per matrix: the lower triangle of L row by row (diagonal entries are softplus pre-images),
// then the strictly lower triangle of S row by row.
void StableMatrices::init_params(double* params, double rate, double noise, std::mt19937_64& rng) const {
  if (!(rate > eps_)) rate = 2.0 * eps_;
  std::normal_distribution<double> n01(0.0, 1.0);
  const double diag = softplus_inverse(std::sqrt(rate - eps_));
  for (int i = 0; i < count_; ++i) {
    double* p = params + i * params_per_matrix();
    for (int r = 0; r < dim_; ++r)
      for (int c = 0; c <= r; ++c) *p++ = (r == c ? diag : 0.0) + noise * n01(rng);
    for (int r = 1; r < dim_; ++r)
      for (int c = 0; c < r; ++c) *p++ = noise * n01(rng);
  }
}

void StableMatrices::build(const double* params, MatRef a_all) const {
  if (a_all.rows() != dim_ || a_all.cols() != dim_ * count_)
    throw std::invalid_argument("stable matrices: output block has the wrong size");
  // Fixed maximum dimension keeps this allocation-free: the controlled state is a pose at most.
  constexpr int kMaxDim = kMaxControlledDim;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDim, kMaxDim> l(dim_, dim_);
  for (int i = 0; i < count_; ++i) {
    const double* p = params + i * params_per_matrix();
    l.setZero();
    for (int r = 0; r < dim_; ++r)
      for (int c = 0; c <= r; ++c) {
        l(r, c) = (r == c) ? softplus(*p) : *p;
        ++p;
      }
    auto a = a_all.middleCols(i * dim_, dim_);
    a.noalias() = l * l.transpose();
    a.diagonal().array() += eps_;
    for (int r = 1; r < dim_; ++r)
      for (int c = 0; c < r; ++c) {
        a(r, c) += *p;
        a(c, r) -= *p;
        ++p;
      }
  }
}

void StableMatrices::backward(const double* params, const ConstMatRef& grad_a_all, double* grad) const {
  constexpr int kMaxDim = kMaxControlledDim;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDim, kMaxDim> l(dim_, dim_), gl(dim_, dim_);
  for (int i = 0; i < count_; ++i) {
    const double* p = params + i * params_per_matrix();
    double* g = grad + i * params_per_matrix();
    l.setZero();
    const double* q = p;
    for (int r = 0; r < dim_; ++r)
      for (int c = 0; c <= r; ++c, ++q) l(r, c) = (r == c) ? softplus(*q) : *q;
    const auto ga = grad_a_all.middleCols(i * dim_, dim_);
    // d/dL of <G, L L^T> = (G + G^T) L
    gl.noalias() = (ga + ga.transpose()) * l;
    for (int r = 0; r < dim_; ++r)
      for (int c = 0; c <= r; ++c, ++p, ++g) {
        const double sig = 1.0 / (1.0 + std::exp(-*p));  // softplus'
        *g += (r == c) ? gl(r, c) * sig : gl(r, c);
      }
    for (int r = 1; r < dim_; ++r)
      for (int c = 0; c < r; ++c, ++g) *g += ga(r, c) - ga(c, r);
  }
}

}  // namespace andp
