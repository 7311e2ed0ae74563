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
#include "andp/core/gmm.hpp"
#include "andp/core/limits.hpp"
#include "andp/core/nlopt_minimizer.hpp"
#include "common/json_file.hpp"

namespace andp {

namespace {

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
    : mixture_(attractor, std::move(components), "seds") {
  for (int k = 0; k < num_components(); ++k) {
    const double lam = max_sym_eigenvalue(mixture_.components()[k].a);
    if (!(lam < 0))
      throw std::invalid_argument("seds: component " + std::to_string(k) + ": lambda_max(A + A^T) = " +
                                  number_excerpt(lam) + " >= 0: the model would not be stable");
  }
}

Vec SedsModel::max_symmetric_eigenvalues() const {
  Vec lam(num_components());
  for (int k = 0; k < num_components(); ++k) lam[k] = max_sym_eigenvalue(components()[k].a);
  return lam;
}

Mat SedsModel::predict(const Mat& x) const {
  if (x.rows() != dim())
    throw std::invalid_argument("seds predict: x has " + std::to_string(x.rows()) +
                                " rows, the model has dim " + std::to_string(dim()));
  return mixture_.predict(x);
}

SedsModel SedsModel::fit(const Mat& x, const Mat& xdot, const Vec& attractor, const SedsConfig& cfg,
                         SedsResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  fix_gemm_blocking();  // the EM and likelihood products over all samples: the same sums on every CPU
  // ---- validation
  if (cfg.components < 0)
    throw std::invalid_argument("seds fit: config.components = " + std::to_string(cfg.components) +
                                " must be >= 1 (or 0: chosen by BIC)");
  if (cfg.components == 0 && (cfg.max_components < 1 || cfg.replicates < 1))
    throw std::invalid_argument("seds fit: config.max_components and config.replicates must be >= 1");
  if (cfg.em_iterations < 0 || cfg.max_evals < 0)
    throw std::invalid_argument("seds fit: config.em_iterations and config.max_evals must be >= 0");
  if (!(std::isfinite(cfg.min_eigen_margin) && cfg.min_eigen_margin > 0))
    throw std::invalid_argument("seds fit: config.min_eigen_margin = " +
                                number_excerpt(cfg.min_eigen_margin) + " must be finite and > 0");
  if (!(std::isfinite(cfg.max_rate_factor) && cfg.max_rate_factor >= 0))
    throw std::invalid_argument("seds fit: config.max_rate_factor = " + number_excerpt(cfg.max_rate_factor) +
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
  auto check_samples = [&](int K) {
    const Eigen::Index need = static_cast<Eigen::Index>(K) * (2 * d + 1);
    if (n < need)
      throw std::invalid_argument("seds fit: " + std::to_string(n) + " samples are too few for " +
                                  std::to_string(K) + " components in " + std::to_string(d) +
                                  "-D (need at least K (2d + 1) = " + std::to_string(need) + ")");
  };
  check_samples(std::max(cfg.components, 1));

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
  EmOptions em;
  em.iterations = cfg.em_iterations;
  em.context = "seds fit";
  SedsResult res;
  GmmFit joint;
  if (cfg.components > 0) {
    joint = fit_gmm(zjoint, cfg.components, em, rng);
  } else {
    GmmSelection sel = select_gmm(zjoint, cfg.max_components, cfg.replicates, em, rng);
    res.bic = std::move(sel.bic);
    joint = std::move(sel.best);
  }
  const Gmm& g = joint.gmm;
  const int K = g.num_components();
  check_samples(K);
  res.components = K;
  const int em_run = joint.iterations;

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
  gmm_log_densities(gx, xn, &logp, em.context);
  gmm_responsibilities(logp, gx.priors, &resp);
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
  res.initial_mse = to_model(p, nullptr).mixture().mean_squared_error(x, xdot);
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
    if (!std::isfinite(fitted->mixture().mean_squared_error(x, xdot))) fitted.reset();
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
                             number_excerpt(cfg.min_eigen_margin) + " after projection");
  res.final_mse = model.mixture().mean_squared_error(x, xdot);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (result) *result = res;
  return model;
}

// ---- JSON -------------------------------------------------------------------------------------------------

nlohmann::json SedsModel::to_json() const { return mixture_.to_json("seds"); }

SedsModel SedsModel::from_json(const nlohmann::json& j) {
  const LinearMixture m = LinearMixture::from_json(j, "seds");
  try {
    return SedsModel(m.attractor(), m.components());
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
  model_->mixture().evaluate(x.data(), xdot_c.data(), r_.data(), z_.data(), s_.data());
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
