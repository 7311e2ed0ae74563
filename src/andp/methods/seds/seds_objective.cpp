#include "andp/methods/seds/seds_objective.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace andp::seds_detail {
namespace {

// The inverse of y = scale x / sqrt(1 + |x|^2), y first shrunk to 0.99 scale if it is longer.
Mat unsquash(Mat y, double scale) {
  const double n = y.norm(), limit = 0.99 * scale;
  if (n > limit) y *= limit / n;
  return y / std::sqrt(scale * scale - y.squaredNorm());
}

// dJ/dx of y = scale x / n, n = sqrt(1 + |x|^2), from g = dJ/dy: scale (g / n - x (x . g) / n^3).
Mat squash_gradient(const Mat& g, const Mat& x, double scale, double n) {
  return scale * (g / n - x * ((x.array() * g.array()).sum() / (n * n * n)));
}

}  // namespace

MseObjective::MseObjective(const Mat& x, const Mat& v, int components, double delta, double max_rate,
                           bool direct)
    : x_(x), v_(v), d_(static_cast<int>(x.rows())), components_(components), delta_(delta), direct_(direct) {
  const int d = d_;
  if (max_rate > 0 && !direct) {
    // |B B^T + delta/2 I|_2 <= |B|_F^2 + delta/2 < max_rate / 2, and |C - C^T|_2 <= sqrt(2) |C|_F < max_rate
    // / 2.
    if (!(0.5 * max_rate > 0.5 * delta))
      throw std::invalid_argument("seds fit: max_rate_factor leaves no room above min_eigen_margin");
    b_scale_ = std::sqrt(0.5 * max_rate - 0.5 * delta);
    c_scale_ = 0.5 * max_rate / std::sqrt(2.0);
  }
  b_raw_.assign(components, Mat::Zero(d, d));
  c_raw_.assign(components, Mat::Zero(d, d));
  b_norm_.setOnes(components);
  c_norm_.setOnes(components);
  per_component_ = 1 + d + d * (d + 1) / 2 + d * (d + 1) / 2 + d * (d - 1) / 2;
  l_.assign(components, Mat::Zero(d, d));
  a_.assign(components, Mat::Zero(d, d));
  b_.assign(components, Mat::Zero(d, d));
  grad_l_.assign(components, Mat::Zero(d, d));
  grad_a_.assign(components, Mat::Zero(d, d));
  sum_log_diag_.setZero(components);
  logits_.setZero(components);
  means_.setZero(d, components);
  z_.setZero(d, components);
  w_.setZero(d, components);
  y_.setZero(d, components);
  grad_m_.setZero(d, components);
  s_.setZero(components);
  h_.setZero(components);
  e_.setZero(d);
  f_.setZero(d);
  grad_logit_.setZero(components);
}

void MseObjective::unpack(const double* p) {
  const int d = d_;
  for (int k = 0; k < components_; ++k) {
    const double* q = p + k * per_component_;
    logits_[k] = *q++;
    for (int i = 0; i < d; ++i) means_(i, k) = *q++;
    Mat& l = l_[k];
    sum_log_diag_[k] = 0;
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) {
        if (i == j) {
          sum_log_diag_[k] += *q;
          l(i, i) = std::exp(*q++);
        } else {
          l(i, j) = *q++;
        }
      }
    if (direct_) {
      for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j) a_[k](i, j) = *q++;
      continue;
    }
    Mat& u = b_raw_[k];
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) u(i, j) = *q++;
    Mat& w = c_raw_[k];
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < i; ++j) w(i, j) = *q++;
    Mat& b = b_[k];
    Mat c = w;
    if (b_scale_ > 0) {
      b_norm_[k] = std::sqrt(1 + u.squaredNorm());
      c_norm_[k] = std::sqrt(1 + w.squaredNorm());
      b = (b_scale_ / b_norm_[k]) * u;
      c *= c_scale_ / c_norm_[k];
    } else {
      b = u;
    }
    Mat& a = a_[k];
    a.noalias() = -b * b.transpose();
    a.diagonal().array() -= 0.5 * delta_;
    a += c - c.transpose();
  }
}

Mat MseObjective::raw_b(const Mat& b) const { return b_scale_ > 0 ? unsquash(b, b_scale_) : b; }
Mat MseObjective::raw_c(const Mat& c) const { return c_scale_ > 0 ? unsquash(c, c_scale_) : c; }

Mat MseObjective::a_matrix(const double* p, int k) const {
  auto* self = const_cast<MseObjective*>(this);  // unpack only writes scratch
  self->unpack(p);
  return a_[k];
}

void MseObjective::clear_gradient() {
  for (int k = 0; k < components_; ++k) {
    grad_l_[k].setZero();
    grad_a_[k].setZero();
  }
  grad_m_.setZero();
  grad_logit_.setZero();
}

void MseObjective::responsibilities(Eigen::Index t) {
  const int d = d_, K = components_;
  const double* x = x_.col(t).data();
  double smax = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < K; ++k) {
    const Mat& l = l_[k];
    double* z = z_.col(k).data();
    double q = 0;
    for (int i = 0; i < d; ++i) {
      double acc = x[i] - means_(i, k);
      for (int j = 0; j < i; ++j) acc -= l(i, j) * z[j];
      z[i] = acc / l(i, i);
      q += z[i] * z[i];
    }
    s_[k] = logits_[k] - sum_log_diag_[k] - 0.5 * q;
    smax = std::max(smax, s_[k]);
  }
  double total = 0;
  for (int k = 0; k < K; ++k) {
    h_[k] = std::exp(s_[k] - smax);
    total += h_[k];
  }
  h_ /= total;
}

void MseObjective::accumulate_gradient(Eigen::Index t) {
  const int d = d_;
  const double ef = e_.dot(f_);
  for (int k = 0; k < components_; ++k) {
    grad_a_[k].noalias() += (h_[k] * e_) * x_.col(t).transpose();
    const double g = h_[k] * (e_.dot(y_.col(k)) - ef);  // dJ_t / ds_k
    grad_logit_[k] += g;
    // w = L^{-T} z = Sigma^{-1} (x - mu): d(-|z|^2/2)/dmu = w, d(-|z|^2/2)/dL = w z^T (lower part).
    const Mat& l = l_[k];
    const double* z = z_.col(k).data();
    double* w = w_.col(k).data();
    for (int i = d - 1; i >= 0; --i) {
      double acc = z[i];
      for (int j = i + 1; j < d; ++j) acc -= l(j, i) * w[j];
      w[i] = acc / l(i, i);
    }
    for (int i = 0; i < d; ++i) {
      grad_m_(i, k) += g * w[i];
      for (int j = 0; j <= i; ++j) grad_l_[k](i, j) += g * w[i] * z[j];
    }
  }
}

void MseObjective::write_gradient(double inv_n, double* grad) const {
  const int d = d_;
  for (int k = 0; k < components_; ++k) {
    double* q = grad + k * per_component_;
    *q++ = grad_logit_[k] * inv_n;
    for (int i = 0; i < d; ++i) *q++ = grad_m_(i, k) * inv_n;
    const Mat& l = l_[k];
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) {
        // The -sum log L_ii term of s_k contributes -dJ/ds_k summed over t, i.e. -grad_logit.
        const double gl = grad_l_[k](i, j);
        *q++ = (i == j ? (gl * l(i, i) - grad_logit_[k]) : gl) * inv_n;
      }
    const Mat& ga = grad_a_[k];
    if (direct_) {
      for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j) *q++ = ga(i, j) * inv_n;
      continue;
    }
    Mat gb = (-(ga + ga.transpose()) * b_[k]).triangularView<Eigen::Lower>();  // A = -B B^T + ...
    Mat gc = (ga - ga.transpose()).triangularView<Eigen::StrictlyLower>();     // ... + C - C^T
    if (b_scale_ > 0) {
      gb = squash_gradient(gb, b_raw_[k], b_scale_, b_norm_[k]);
      gc = squash_gradient(gc, c_raw_[k], c_scale_, c_norm_[k]);
    }
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) *q++ = gb(i, j) * inv_n;
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < i; ++j) *q++ = gc(i, j) * inv_n;
  }
}

double MseObjective::evaluate(const double* p, double* grad) {
  unpack(p);
  if (grad) clear_gradient();
  double loss = 0;
  const Eigen::Index n = x_.cols();
  for (Eigen::Index t = 0; t < n; ++t) {
    responsibilities(t);
    f_.setZero();
    for (int k = 0; k < components_; ++k) {
      y_.col(k).noalias() = a_[k] * x_.col(t);
      f_ += h_[k] * y_.col(k);
    }
    e_ = f_ - v_.col(t);
    loss += 0.5 * e_.squaredNorm();
    if (grad) accumulate_gradient(t);
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  if (grad) write_gradient(inv_n, grad);
  return loss * inv_n;
}

Vec pack_params(const Vec& priors, const Mat& means, const std::vector<Mat>& covs, const std::vector<Mat>& as,
                double delta, const MseObjective& objective) {
  const int per_component = objective.per_component();
  const int K = static_cast<int>(priors.size());
  const int d = static_cast<int>(means.rows());
  Vec p(K * per_component);
  for (int k = 0; k < K; ++k) {
    double* q = p.data() + k * per_component;
    *q++ = std::log(priors[k]);
    for (int i = 0; i < d; ++i) *q++ = means(i, k);
    Eigen::LLT<Mat> llt(covs[k]);
    const Mat l = llt.matrixL();
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) *q++ = (i == j) ? std::log(l(i, i)) : l(i, j);
    // B B^T = -(A + A^T)/2 - delta/2 I, eigenvalues clamped to a floor: the floor keeps B away from the
    // B = 0 saddle of B B^T, where the gradient would vanish. The direct parameters start at the same A.
    const Mat& a = as[k];
    const Mat p_sym = -0.5 * (a + a.transpose()) - 0.5 * delta * Mat::Identity(d, d);
    Eigen::SelfAdjointEigenSolver<Mat> eig(p_sym);
    const Vec lam = eig.eigenvalues().cwiseMax(1e-2);
    const Mat bb = eig.eigenvectors() * lam.asDiagonal() * eig.eigenvectors().transpose();
    if (objective.direct()) {
      Mat start = 0.5 * (a - a.transpose()) - bb;
      start.diagonal().array() -= 0.5 * delta;
      for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j) *q++ = start(i, j);
      continue;
    }
    const Mat b = objective.raw_b(Eigen::LLT<Mat>(0.5 * (bb + bb.transpose())).matrixL());
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) *q++ = b(i, j);
    const Mat skew = objective.raw_c((0.5 * (a - a.transpose())).triangularView<Eigen::StrictlyLower>());
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < i; ++j) *q++ = skew(i, j);
  }
  return p;
}

std::vector<MixtureComponent> components_of(const MseObjective& objective, const Vec& params, double s_x,
                                            double s_v) {
  const int per = objective.per_component(), K = objective.num_components(), d = objective.dim();
  std::vector<MixtureComponent> comps(K);
  Vec logits(K);
  for (int k = 0; k < K; ++k) logits[k] = params[k * per];
  const double lmax = logits.maxCoeff();
  const Vec w = (logits.array() - lmax).exp();
  for (int k = 0; k < K; ++k) {
    const double* q = params.data() + k * per;
    MixtureComponent& c = comps[k];
    c.prior = w[k] / w.sum();
    c.mean = Eigen::Map<const Vec>(q + 1, d) * s_x;
    Mat l = Mat::Zero(d, d);
    const double* ql = q + 1 + d;
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) l(i, j) = (i == j) ? std::exp(*ql++) : *ql++;
    c.covariance = (s_x * s_x) * l * l.transpose();
    c.covariance = 0.5 * (c.covariance + c.covariance.transpose());
    c.a = objective.a_matrix(params.data(), k) * (s_v / s_x);
  }
  return comps;
}

double max_symmetric_eigenvalue(const Mat& a) {
  const Mat s = a + a.transpose();
  Eigen::SelfAdjointEigenSolver<Mat> eig(s, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().maxCoeff();
}

double symmetric_part_constraint(const MseObjective& objective, const double* p, int k, double* grad) {
  const int d = objective.dim();
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> a(
      p + objective.a_offset(k), d, d);
  const Mat s = a + a.transpose();
  Eigen::SelfAdjointEigenSolver<Mat> eig(s);
  const Vec v = eig.eigenvectors().col(d - 1);  // eigenvalues ascending
  if (grad) {
    std::fill(grad, grad + objective.num_params(), 0.0);
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < d; ++j) grad[objective.a_offset(k) + i * d + j] = 2 * v[i] * v[j];
  }
  return eig.eigenvalues()[d - 1] + objective.delta();
}

bool project_to_feasible(double margin, Mat* a) {
  const double lam = max_symmetric_eigenvalue(*a);
  if (lam <= -margin) return false;
  // A - s I shifts every eigenvalue of A + A^T by -2 s and keeps the skew part (the rotation) unchanged; the
  // tiny extra keeps round-off in the new eigenvalues from landing just above -margin.
  const double shift = 0.5 * (lam + margin) + 1e-12 * std::max(1.0, a->norm());
  a->diagonal().array() -= shift;
  return true;
}

}  // namespace andp::seds_detail
