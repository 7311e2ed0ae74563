#include "andp/methods/seds/seds.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "andp/core/gemm_blocking.hpp"
#include "andp/core/limits.hpp"
#include "andp/core/nlopt_minimizer.hpp"
#include "common/json_file.hpp"

namespace andp {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

std::string str(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

double max_sym_eigenvalue(const Mat& a) {
  const Mat s = a + a.transpose();
  Eigen::SelfAdjointEigenSolver<Mat> eig(s, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().maxCoeff();
}

// Finds the first non-finite entry of m; returns false if all are finite.
bool first_non_finite(const Mat& m, Eigen::Index* row, Eigen::Index* col) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) {
        *row = r;
        *col = c;
        return true;
      }
  return false;
}

// h_k(x) and f(x) for one state: the shared core of SedsPolicy::evaluate and SedsModel::predict.
// r, z (d) and s (K) are caller-owned scratch; out (d) receives xdot.
void evaluate_model(const SedsModel& m, const double* x, double* out, double* r, double* z, double* s) {
  const int d = m.dim();
  const int K = m.num_components();
  const auto& comps = m.components();
  const auto& chol = m.cholesky_factors();
  const Vec& c = m.log_constants();
  const double* xs = m.attractor().data();
  for (int i = 0; i < d; ++i) r[i] = x[i] - xs[i];
  double smax = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < K; ++k) {
    const Mat& l = chol[k];
    const double* mu = comps[k].mean.data();
    double q = 0;
    for (int i = 0; i < d; ++i) {  // forward substitution L z = r - mu
      double acc = r[i] - mu[i];
      for (int j = 0; j < i; ++j) acc -= l(i, j) * z[j];
      z[i] = acc / l(i, i);
      q += z[i] * z[i];
    }
    s[k] = c[k] - 0.5 * q;
    smax = std::max(smax, s[k]);
  }
  double total = 0;
  for (int k = 0; k < K; ++k) {
    s[k] = std::exp(s[k] - smax);  // log-sum-exp: the largest weight is exp(0) = 1, never all zero
    total += s[k];
  }
  for (int i = 0; i < d; ++i) out[i] = 0;
  for (int k = 0; k < K; ++k) {
    const double h = s[k] / total;
    const Mat& a = comps[k].a;
    for (int j = 0; j < d; ++j) {
      const double hr = h * r[j];
      for (int i = 0; i < d; ++i) out[i] += a(i, j) * hr;
    }
  }
}

// ---- GMM over the joint [x; v] (normalised) -------------------------------------------------------------

struct Gmm {
  Vec priors;             // K
  Mat means;              // D x K
  std::vector<Mat> covs;  // D x D
};

// k-means++ seeding then Lloyd iterations; returns the labels of the final assignment.
std::vector<int> kmeans(const Mat& z, int K, std::mt19937_64& rng, Mat* centres) {
  const Eigen::Index n = z.cols();
  centres->resize(z.rows(), K);
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  centres->col(0) = z.col(pick(rng));
  Vec d2 = (z.colwise() - centres->col(0)).colwise().squaredNorm().transpose();
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  for (int k = 1; k < K; ++k) {
    const double sum = d2.sum();
    if (!(sum > 0))
      throw std::invalid_argument("seds fit: the data have fewer distinct samples than the " +
                                  std::to_string(K) + " components");
    double u = unif(rng) * sum;
    Eigen::Index chosen = n - 1;
    for (Eigen::Index t = 0; t < n; ++t) {
      u -= d2[t];
      if (u <= 0 && d2[t] > 0) {
        chosen = t;
        break;
      }
    }
    if (!(d2[chosen] > 0)) {  // round-off at the end of the scan: take the last sample with positive weight
      for (Eigen::Index t = n - 1; t >= 0; --t)
        if (d2[t] > 0) {
          chosen = t;
          break;
        }
    }
    centres->col(k) = z.col(chosen);
    d2 = d2.cwiseMin((z.colwise() - centres->col(k)).colwise().squaredNorm().transpose());
  }
  std::vector<int> label(n, -1);
  for (int iter = 0; iter < 50; ++iter) {
    bool changed = false;
    for (Eigen::Index t = 0; t < n; ++t) {
      Eigen::Index best;
      (centres->colwise() - z.col(t)).colwise().squaredNorm().minCoeff(&best);
      if (label[t] != best) {
        label[t] = static_cast<int>(best);
        changed = true;
      }
    }
    if (!changed) break;
    Mat sum = Mat::Zero(z.rows(), K);
    Vec cnt = Vec::Zero(K);
    for (Eigen::Index t = 0; t < n; ++t) {
      sum.col(label[t]) += z.col(t);
      cnt[label[t]] += 1;
    }
    for (int k = 0; k < K; ++k)
      if (cnt[k] > 0) centres->col(k) = sum.col(k) / cnt[k];  // an empty cluster keeps its centre
  }
  return label;
}

// Log-densities log N(z_t | mu_k, Sigma_k) into logp (N x K). Sigma_k must be SPD (regularised).
void gmm_log_densities(const Gmm& g, const Mat& z, Mat* logp) {
  const int K = static_cast<int>(g.priors.size());
  const Eigen::Index D = z.rows();
  logp->resize(z.cols(), K);
  for (int k = 0; k < K; ++k) {
    Eigen::LLT<Mat> llt(g.covs[k]);
    if (llt.info() != Eigen::Success)
      throw std::runtime_error("seds fit: EM covariance of component " + std::to_string(k) +
                               " is not positive definite");
    const Mat lo = llt.matrixL();
    const double logdet = 2.0 * lo.diagonal().array().log().sum();
    Mat r = z.colwise() - g.means.col(k);
    llt.matrixL().solveInPlace(r);
    logp->col(k) = (-0.5 * (r.colwise().squaredNorm().array() + logdet + D * kLog2Pi)).matrix().transpose();
  }
}

// Responsibilities (N x K, rows sum to 1) from log-densities and priors; returns the mean log-likelihood.
double responsibilities(const Mat& logp, const Vec& priors, Mat* resp) {
  *resp = logp;
  for (Eigen::Index k = 0; k < resp->cols(); ++k) resp->col(k).array() += std::log(priors[k]);
  double ll = 0;
  for (Eigen::Index t = 0; t < resp->rows(); ++t) {
    const double m = resp->row(t).maxCoeff();
    resp->row(t) = (resp->row(t).array() - m).exp();
    const double s = resp->row(t).sum();
    resp->row(t) /= s;
    ll += m + std::log(s);
  }
  return ll / static_cast<double>(resp->rows());
}

Gmm fit_gmm(const Mat& z, int K, int em_iterations, std::mt19937_64& rng, int* iterations_run) {
  const Eigen::Index D = z.rows(), n = z.cols();
  const Vec mean_all = z.rowwise().mean();
  const Mat centred_all = z.colwise() - mean_all;
  const Mat cov_all = centred_all * centred_all.transpose() / static_cast<double>(n);
  // Diagonal regularisation relative to the data scale: keeps every covariance SPD (collapsed components,
  // samples on a line) without changing well-posed ones.
  const double reg = 1e-6 * cov_all.trace() / static_cast<double>(D) + 1e-12;
  const Mat reg_eye = reg * Mat::Identity(D, D);

  Mat centres;
  const std::vector<int> label = kmeans(z, K, rng, &centres);
  Gmm g;
  g.priors = Vec::Zero(K);
  g.means = centres;
  g.covs.assign(K, Mat::Zero(D, D));
  for (Eigen::Index t = 0; t < n; ++t) {
    const Vec r = z.col(t) - centres.col(label[t]);
    g.covs[label[t]] += r * r.transpose();
    g.priors[label[t]] += 1;
  }
  for (int k = 0; k < K; ++k) {
    if (g.priors[k] >= 2)
      g.covs[k] = g.covs[k] / g.priors[k] + reg_eye;
    else
      g.covs[k] = cov_all / K + reg_eye;  // a (near-)empty cluster starts broad, EM moves it
    g.priors[k] = std::max(g.priors[k], 1.0) / static_cast<double>(n);
  }
  g.priors /= g.priors.sum();

  Mat logp, resp;
  double prev = -std::numeric_limits<double>::infinity();
  int it = 0;
  for (; it < em_iterations; ++it) {
    gmm_log_densities(g, z, &logp);
    const double ll = responsibilities(logp, g.priors, &resp);
    if (ll - prev < 1e-9 * std::max(1.0, std::abs(ll))) break;
    prev = ll;
    const Vec nk = resp.colwise().sum().transpose();
    for (int k = 0; k < K; ++k) {
      if (nk[k] < 1e-8 * static_cast<double>(n)) {
        // A dead component: restart it at the worst-explained sample rather than divide by ~0.
        Eigen::Index worst;
        const Vec best_ll = logp.rowwise().maxCoeff();
        best_ll.minCoeff(&worst);
        g.means.col(k) = z.col(worst);
        g.covs[k] = cov_all / K + reg_eye;
        g.priors[k] = 1.0 / static_cast<double>(n);
        continue;
      }
      g.means.col(k) = z * resp.col(k) / nk[k];
      const Mat r = z.colwise() - g.means.col(k);
      g.covs[k] = (r * resp.col(k).asDiagonal() * r.transpose()) / nk[k] + reg_eye;
      g.priors[k] = nk[k] / static_cast<double>(n);
    }
    g.priors /= g.priors.sum();
  }
  *iterations_run = it;
  return g;
}

// Packs a normalised starting point for the optimiser from priors, x-means, x-covariances and A_k (projected
// onto {A : A + A^T <= -delta I} if needed).
Vec pack_params(const Vec& priors, const Mat& means, const std::vector<Mat>& covs, const std::vector<Mat>& as,
                double delta, const seds_detail::MseObjective& objective) {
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
    // B = 0 saddle of B B^T, where the gradient would vanish.
    const Mat& a = as[k];
    const Mat p_sym = -0.5 * (a + a.transpose()) - 0.5 * delta * Mat::Identity(d, d);
    Eigen::SelfAdjointEigenSolver<Mat> eig(p_sym);
    const Vec lam = eig.eigenvalues().cwiseMax(1e-2);
    const Mat bb = eig.eigenvectors() * lam.asDiagonal() * eig.eigenvectors().transpose();
    const Mat b = objective.raw_b(Eigen::LLT<Mat>(0.5 * (bb + bb.transpose())).matrixL());
    for (int i = 0; i < d; ++i)
      for (int j = 0; j <= i; ++j) *q++ = b(i, j);
    const Mat skew = objective.raw_c((0.5 * (a - a.transpose())).triangularView<Eigen::StrictlyLower>());
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < i; ++j) *q++ = skew(i, j);
  }
  return p;
}

double mean_squared_error(const SedsModel& m, const Mat& x, const Mat& v) {
  return (m.predict(x) - v).colwise().squaredNorm().mean();
}

}  // namespace

// ---- MseObjective -----------------------------------------------------------------------------------------

namespace seds_detail {

MseObjective::MseObjective(const Mat& x, const Mat& v, int components, double delta, double max_rate)
    : x_(x), v_(v), d_(static_cast<int>(x.rows())), components_(components), delta_(delta) {
  const int d = d_;
  if (max_rate > 0) {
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

Mat MseObjective::raw_b(const Mat& b) const { return b_scale_ > 0 ? unsquash(b, b_scale_) : b; }
Mat MseObjective::raw_c(const Mat& c) const { return c_scale_ > 0 ? unsquash(c, c_scale_) : c; }

Mat MseObjective::a_matrix(const double* p, int k) const {
  auto* self = const_cast<MseObjective*>(this);  // unpack only writes scratch
  self->unpack(p);
  return a_[k];
}

double MseObjective::evaluate(const double* p, double* grad) {
  const int d = d_, K = components_;
  unpack(p);
  if (grad) {
    for (int k = 0; k < K; ++k) {
      grad_l_[k].setZero();
      grad_a_[k].setZero();
    }
    grad_m_.setZero();
    grad_logit_.setZero();
  }
  double loss = 0;
  const Eigen::Index n = x_.cols();
  for (Eigen::Index t = 0; t < n; ++t) {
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
    f_.setZero();
    for (int k = 0; k < K; ++k) {
      y_.col(k).noalias() = a_[k] * x_.col(t);
      f_ += h_[k] * y_.col(k);
    }
    e_ = f_ - v_.col(t);
    loss += 0.5 * e_.squaredNorm();
    if (!grad) continue;
    const double ef = e_.dot(f_);
    for (int k = 0; k < K; ++k) {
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
  const double inv_n = 1.0 / static_cast<double>(n);
  if (grad) {
    for (int k = 0; k < K; ++k) {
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
  return loss * inv_n;
}

bool project_to_feasible(double margin, Mat* a) {
  const double lam = max_sym_eigenvalue(*a);
  if (lam <= -margin) return false;
  // A - s I shifts every eigenvalue of A + A^T by -2 s and keeps the skew part (the rotation) unchanged; the
  // tiny extra keeps round-off in the new eigenvalues from landing just above -margin.
  const double shift = 0.5 * (lam + margin) + 1e-12 * std::max(1.0, a->norm());
  a->diagonal().array() -= shift;
  return true;
}

}  // namespace seds_detail

// ---- SedsModel ------------------------------------------------------------------------------------------

SedsModel::SedsModel(const Vec& attractor, std::vector<Component> components)
    : attractor_(attractor), components_(std::move(components)) {
  const int d = static_cast<int>(attractor_.size());
  if (d <= 0) throw std::invalid_argument("seds: the attractor is empty");
  if (!attractor_.allFinite()) throw std::invalid_argument("seds: the attractor has a non-finite entry");
  if (components_.empty()) throw std::invalid_argument("seds: a model needs at least one component");
  double prior_sum = 0;
  for (size_t k = 0; k < components_.size(); ++k) {
    const Component& c = components_[k];
    const std::string name = "seds: component " + std::to_string(k) + ": ";
    if (!(std::isfinite(c.prior) && c.prior > 0))
      throw std::invalid_argument(name + "prior " + str(c.prior) + " must be finite and > 0");
    if (c.mean.size() != d)
      throw std::invalid_argument(name + "mean has size " + std::to_string(c.mean.size()) + ", expected " +
                                  std::to_string(d));
    if (c.covariance.rows() != d || c.covariance.cols() != d || c.a.rows() != d || c.a.cols() != d)
      throw std::invalid_argument(name + "covariance and a must be " + std::to_string(d) + " x " +
                                  std::to_string(d));
    if (!c.mean.allFinite() || !c.covariance.allFinite() || !c.a.allFinite())
      throw std::invalid_argument(name + "non-finite entry in mean, covariance or a");
    if ((c.covariance - c.covariance.transpose()).cwiseAbs().maxCoeff() >
        1e-9 * std::max(1.0, c.covariance.cwiseAbs().maxCoeff()))
      throw std::invalid_argument(name + "covariance is not symmetric");
    const double lam = max_sym_eigenvalue(c.a);
    if (!(lam < 0))
      throw std::invalid_argument(name + "lambda_max(A + A^T) = " + str(lam) +
                                  " >= 0: the model would not be stable");
    prior_sum += c.prior;
  }
  if (std::abs(prior_sum - 1.0) > 1e-9)
    throw std::invalid_argument("seds: priors sum to " + str(prior_sum) + ", expected 1");
  chol_.reserve(components_.size());
  log_const_.resize(static_cast<Eigen::Index>(components_.size()));
  for (size_t k = 0; k < components_.size(); ++k) {
    Eigen::LLT<Mat> llt(components_[k].covariance);
    if (llt.info() != Eigen::Success)
      throw std::invalid_argument("seds: component " + std::to_string(k) +
                                  ": covariance is not positive definite");
    chol_.push_back(llt.matrixL());
    const double sld = chol_.back().diagonal().array().log().sum();
    if (!std::isfinite(sld))
      throw std::invalid_argument("seds: component " + std::to_string(k) + ": covariance is singular");
    log_const_[static_cast<Eigen::Index>(k)] = std::log(components_[k].prior) - sld;
  }
}

Vec SedsModel::max_symmetric_eigenvalues() const {
  Vec lam(num_components());
  for (int k = 0; k < num_components(); ++k) lam[k] = max_sym_eigenvalue(components_[k].a);
  return lam;
}

Mat SedsModel::predict(const Mat& x) const {
  if (x.rows() != dim())
    throw std::invalid_argument("seds predict: x has " + std::to_string(x.rows()) +
                                " rows, the model has dim " + std::to_string(dim()));
  Mat out(dim(), x.cols());
  Vec r(dim()), z(dim()), s(num_components());
  for (Eigen::Index t = 0; t < x.cols(); ++t)
    evaluate_model(*this, x.col(t).data(), out.col(t).data(), r.data(), z.data(), s.data());
  return out;
}

SedsModel SedsModel::fit(const Mat& x, const Mat& xdot, const Vec& attractor, const SedsConfig& cfg,
                         SedsResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  fix_gemm_blocking();  // the EM and likelihood products over all samples: the same sums on every CPU
  // ---- validation
  if (cfg.components < 1)
    throw std::invalid_argument("seds fit: config.components = " + std::to_string(cfg.components) +
                                " must be >= 1");
  if (cfg.em_iterations < 0 || cfg.max_evals < 0)
    throw std::invalid_argument("seds fit: config.em_iterations and config.max_evals must be >= 0");
  if (!(std::isfinite(cfg.min_eigen_margin) && cfg.min_eigen_margin > 0))
    throw std::invalid_argument("seds fit: config.min_eigen_margin = " + str(cfg.min_eigen_margin) +
                                " must be finite and > 0");
  if (!(std::isfinite(cfg.max_rate_factor) && cfg.max_rate_factor >= 0))
    throw std::invalid_argument("seds fit: config.max_rate_factor = " + str(cfg.max_rate_factor) +
                                " must be finite and >= 0 (0 = unbounded)");
  if (cfg.objective != "mse")
    throw std::invalid_argument("seds fit: config.objective '" + cfg.objective +
                                "' is not implemented (only \"mse\")");
  const Eigen::Index d = x.rows(), n = x.cols();
  if (d == 0) throw std::invalid_argument("seds fit: x has no rows");
  if (xdot.rows() != d)
    throw std::invalid_argument("seds fit: x has " + std::to_string(d) + " rows, xdot has " +
                                std::to_string(xdot.rows()));
  if (xdot.cols() != n)
    throw std::invalid_argument("seds fit: x has " + std::to_string(n) + " samples (columns), xdot has " +
                                std::to_string(xdot.cols()));
  if (attractor.size() != d)
    throw std::invalid_argument("seds fit: attractor has " + std::to_string(attractor.size()) +
                                " entries, x has " + std::to_string(d) + " rows");
  Eigen::Index br, bc;
  if (first_non_finite(x, &br, &bc))
    throw std::invalid_argument("seds fit: x(" + std::to_string(br) + ", " + std::to_string(bc) +
                                ") is not finite");
  if (first_non_finite(xdot, &br, &bc))
    throw std::invalid_argument("seds fit: xdot(" + std::to_string(br) + ", " + std::to_string(bc) +
                                ") is not finite");
  if (!attractor.allFinite()) throw std::invalid_argument("seds fit: attractor has a non-finite entry");
  const int K = cfg.components;
  const Eigen::Index need = static_cast<Eigen::Index>(K) * (2 * d + 1);
  if (n < need)
    throw std::invalid_argument("seds fit: " + std::to_string(n) + " samples are too few for " +
                                std::to_string(K) + " components in " + std::to_string(d) +
                                "-D (need at least K (2d + 1) = " + std::to_string(need) + ")");

  // ---- normalisation by two scalars (keeps the constraint family: A_raw = (s_v / s_x) A_n)
  const Mat xr = x.colwise() - attractor;
  const double s_x = std::sqrt(xr.colwise().squaredNorm().mean());
  const double s_v = std::sqrt(xdot.colwise().squaredNorm().mean());
  if (!(s_x > 0)) throw std::invalid_argument("seds fit: every sample of x is at the attractor");
  if (!(s_v > 0)) throw std::invalid_argument("seds fit: every velocity in xdot is zero");
  const Mat xn = xr / s_x;
  const Mat vn = xdot / s_v;
  const double delta_n = cfg.min_eigen_margin * s_x / s_v;

  // ---- EM on the joint [x; v]
  std::mt19937_64 rng(cfg.seed);
  Mat zjoint(2 * d, n);
  zjoint << xn, vn;
  int em_run = 0;
  const Gmm g = fit_gmm(zjoint, K, cfg.em_iterations, rng, &em_run);

  // ---- initial A_k: responsibility-weighted least squares through the origin (b_k = 0)
  Vec priors = g.priors;
  Mat means = g.means.topRows(d);
  std::vector<Mat> covs(K), as(K);
  Gmm gx;
  gx.priors = priors;
  gx.means = means;
  gx.covs.resize(K);
  for (int k = 0; k < K; ++k) covs[k] = gx.covs[k] = g.covs[k].topLeftCorner(d, d);
  Mat logp, resp;
  gmm_log_densities(gx, xn, &logp);
  responsibilities(logp, gx.priors, &resp);
  for (int k = 0; k < K; ++k) {
    const Mat xw = xn * resp.col(k).asDiagonal();
    Mat sxx = xw * xn.transpose();
    const Mat svx = vn * xw.transpose();
    sxx.diagonal().array() += 1e-6 * sxx.trace() / static_cast<double>(d) + 1e-12;
    as[k] = sxx.llt().solve(svx.transpose()).transpose();  // A = Svx Sxx^{-1}, Sxx symmetric
  }

  // In normalised units the data's rate s_v / s_x is 1: the bound is max_rate_factor there.
  seds_detail::MseObjective objective(xn, vn, K, delta_n, cfg.max_rate_factor);
  Vec p = pack_params(priors, means, covs, as, delta_n, objective);

  SedsResult res;
  res.em_iterations = em_run;
  auto to_model = [&](const Vec& params, int* projected) {
    std::vector<Component> comps(K);
    const int per = objective.per_component();
    Vec logits(K);
    for (int k = 0; k < K; ++k) logits[k] = params[k * per];
    const double lmax = logits.maxCoeff();
    const Vec w = (logits.array() - lmax).exp();
    for (int k = 0; k < K; ++k) {
      const double* q = params.data() + k * per;
      Component& c = comps[k];
      c.prior = w[k] / w.sum();
      c.mean = Eigen::Map<const Vec>(q + 1, d) * s_x;
      Mat l = Mat::Zero(d, d);
      const double* ql = q + 1 + d;
      for (int i = 0; i < d; ++i)
        for (int j = 0; j <= i; ++j) l(i, j) = (i == j) ? std::exp(*ql++) : *ql++;
      c.covariance = (s_x * s_x) * l * l.transpose();
      c.covariance = 0.5 * (c.covariance + c.covariance.transpose());
      c.a = objective.a_matrix(params.data(), k) * (s_v / s_x);
      // Verify the SEDS constraint in the caller's units; shift the symmetric part if round-off broke it.
      if (seds_detail::project_to_feasible(cfg.min_eigen_margin, &c.a) && projected) ++*projected;
    }
    return SedsModel(attractor, std::move(comps));
  };
  res.initial_mse = mean_squared_error(to_model(p, nullptr), x, xdot);
  const Vec p_initial = p;

  // ---- constrained SEDS optimisation (constraints hold by construction of the parameterisation)
  if (cfg.max_evals > 0) {
    // The best finite point seen is kept (NLopt's final point can be a worse one after a failed line search).
    double best = std::numeric_limits<double>::infinity();
    Vec best_p;
    auto f = [&](const double* xp, double* gp, bool*) {
      const double value = objective.evaluate(xp, gp);
      if (std::isfinite(value) && value < best) {
        best = value;
        best_p = Eigen::Map<const Vec>(xp, p.size());
      }
      return std::isfinite(value) ? value : std::numeric_limits<double>::max();
    };
    NloptSettings settings;
    settings.max_evals = cfg.max_evals;
    settings.hard_eval_limit = true;  // the budget is a hard limit
    settings.ftol_rel = 1e-10;
    settings.xtol_rel = 1e-10;
    const NloptOutcome out = nlopt_minimize(f, p, settings);
    res.stop_reason = out.stop_reason;
    res.evaluations = out.evaluations;
    if (best_p.size() != 0) p = best_p;
  } else {
    res.stop_reason = "no optimisation (max_evals = 0): EM initialisation projected onto the constraints";
  }

  // On nearly collinear data (a straight line) the optimiser can drive a covariance to a degenerate one;
  // the EM initialisation (already inside the constraints) is then the best valid model we have.
  int projected = 0;
  std::optional<SedsModel> fitted;
  try {
    fitted.emplace(to_model(p, &projected));
    if (!std::isfinite(mean_squared_error(*fitted, x, xdot))) fitted.reset();
  } catch (const std::invalid_argument&) {
    fitted.reset();
  }
  if (!fitted) {
    projected = 0;
    fitted.emplace(to_model(p_initial, &projected));
    res.stop_reason += "; optimised covariance degenerate: kept the EM initialisation";
  }
  res.projected_components = projected;
  SedsModel model = std::move(*fitted);
  if (res.projected_components > 0)
    res.stop_reason += "; " + std::to_string(res.projected_components) +
                       " component(s) projected to feasibility (symmetric part shifted)";
  res.feasible = (model.max_symmetric_eigenvalues().array() <= -cfg.min_eigen_margin).all();
  if (!res.feasible)
    throw std::runtime_error("seds fit: the final model violates lambda_max(A + A^T) <= -" +
                             str(cfg.min_eigen_margin) + " after projection");
  res.final_mse = mean_squared_error(model, x, xdot);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (result) *result = res;
  return model;
}

// ---- JSON -------------------------------------------------------------------------------------------------

namespace {

nlohmann::json vec_json(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

nlohmann::json mat_json(const Mat& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vec_json(m.row(r).transpose()));
  return rows;
}

const nlohmann::json& field(const nlohmann::json& j, const std::string& key, const std::string& path) {
  if (!j.is_object()) throw std::runtime_error("seds json: " + path + " is not an object");
  const auto it = j.find(key);
  if (it == j.end()) throw std::runtime_error("seds json: missing field " + path + "." + key);
  return *it;
}

double number(const nlohmann::json& j, const std::string& path) {
  if (!j.is_number()) throw std::runtime_error("seds json: " + path + " is not a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw std::runtime_error("seds json: " + path + " is not finite");
  return v;
}

Vec read_vec(const nlohmann::json& j, Eigen::Index size, const std::string& path) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != size)
    throw std::runtime_error("seds json: " + path + " must be an array of " + std::to_string(size) +
                             " numbers");
  Vec v(size);
  for (Eigen::Index i = 0; i < size; ++i) v[i] = number(j[i], path + "[" + std::to_string(i) + "]");
  return v;
}

Mat read_mat(const nlohmann::json& j, Eigen::Index d, const std::string& path) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != d)
    throw std::runtime_error("seds json: " + path + " must be " + std::to_string(d) + " rows of " +
                             std::to_string(d) + " numbers");
  Mat m(d, d);
  for (Eigen::Index r = 0; r < d; ++r)
    m.row(r) = read_vec(j[r], d, path + "[" + std::to_string(r) + "]").transpose();
  return m;
}

}  // namespace

nlohmann::json SedsModel::to_json() const {
  nlohmann::json comps = nlohmann::json::array();
  for (const Component& c : components_)
    comps.push_back({{"prior", c.prior},
                     {"mean", vec_json(c.mean)},
                     {"covariance", mat_json(c.covariance)},
                     {"a", mat_json(c.a)}});
  return {{"kind", "seds"}, {"dim", dim()}, {"attractor", vec_json(attractor_)}, {"components", comps}};
}

SedsModel SedsModel::from_json(const nlohmann::json& j) {
  const auto& kind = field(j, "kind", "model");
  if (!kind.is_string() || kind.get<std::string>() != "seds")
    throw std::runtime_error("seds json: model.kind must be \"seds\", got " + json_excerpt(kind));
  const auto& dj = field(j, "dim", "model");
  if (!dj.is_number_integer() || dj.get<long long>() < 1 || dj.get<long long>() > kMaxStateDim)
    throw std::runtime_error("seds json: model.dim must be an integer in [1, " +
                             std::to_string(kMaxStateDim) + "], got " + json_excerpt(dj));
  const Eigen::Index d = dj.get<Eigen::Index>();
  const Vec attractor = read_vec(field(j, "attractor", "model"), d, "model.attractor");
  const auto& cj = field(j, "components", "model");
  if (!cj.is_array() || cj.empty())
    throw std::runtime_error("seds json: model.components must be a non-empty array");
  std::vector<Component> comps;
  for (size_t k = 0; k < cj.size(); ++k) {
    const std::string path = "components[" + std::to_string(k) + "]";
    Component c;
    c.prior = number(field(cj[k], "prior", path), path + ".prior");
    c.mean = read_vec(field(cj[k], "mean", path), d, path + ".mean");
    c.covariance = read_mat(field(cj[k], "covariance", path), d, path + ".covariance");
    c.a = read_mat(field(cj[k], "a", path), d, path + ".a");
    comps.push_back(std::move(c));
  }
  try {
    return SedsModel(attractor, std::move(comps));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("seds json: ") + e.what());
  }
}

// ---- SedsPolicy -------------------------------------------------------------------------------------------

SedsPolicy::SedsPolicy(std::shared_ptr<const SedsModel> model) : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("seds policy: null model");
  r_.resize(model_->dim());
  z_.resize(model_->dim());
  s_.resize(model_->num_components());
}

void SedsPolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  if (x.size() != model_->dim() || xdot_c.size() != model_->dim())
    throw std::invalid_argument("seds policy: evaluate got x of size " + std::to_string(x.size()) +
                                " and xdot of size " + std::to_string(xdot_c.size()) + ", expected " +
                                std::to_string(model_->dim()));
  evaluate_model(*model_, x.data(), xdot_c.data(), r_.data(), z_.data(), s_.data());
}

std::unique_ptr<VelocityField> SedsModel::make_policy() const {
  return std::make_unique<SedsPolicy>(self<SedsModel>());
}

std::unique_ptr<ImageVelocityField> SedsModel::make_image_policy() const {
  require_image_model();  // a SEDS model never has one: throws
  return nullptr;
}

void SedsModel::write_fields(nlohmann::json& file) const { file["seds"] = to_json(); }

std::shared_ptr<SedsModel> SedsModel::from_fields(const nlohmann::json& j, int d, int dc) {
  // A SEDS model is a GMM-based DS, no network: its parameters are the "seds" object.
  if (d != dc)
    throw std::runtime_error("a seds model controls its whole state: state_dim must equal controlled_dim");
  if (!j.contains("seds")) throw std::runtime_error("missing field 'seds'");
  auto model = std::make_shared<SedsModel>(from_json(j.at("seds")));
  if (model->dim() != d)
    throw std::runtime_error("field 'seds.dim' is " + std::to_string(model->dim()) + " but state_dim is " +
                             std::to_string(d));
  return model;
}

}  // namespace andp
