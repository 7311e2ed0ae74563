#include "andp/methods/lpvds/lpvds.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "andp/core/gemm_blocking.hpp"
#include "andp/core/gmm.hpp"
#include "andp/methods/lpvds/joint_lyapunov.hpp"
#include "andp/methods/lpvds/lpv_regression.hpp"
#include "andp/methods/lpvds/pqlf.hpp"
#include "common/eigen_json.hpp"

namespace andp {

namespace {

double lyapunov_eigenvalue(const Mat& a, const Mat& p) {
  const Mat c = a.transpose() * p + p * a;
  return Eigen::SelfAdjointEigenSolver<Mat>(0.5 * (c + c.transpose()), Eigen::EigenvaluesOnly)
      .eigenvalues()
      .maxCoeff();
}

void validate_config(const LpvdsConfig& c) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("lpvds fit: config." + what);
  };
  need(c.max_components >= 1, "max_components must be >= 1");
  need(c.components >= 0, "components must be >= 0 (0 = chosen by BIC)");
  need(c.replicates >= 1, "replicates must be >= 1");
  need(c.em_iterations >= 1, "em_iterations must be >= 1");
  need(c.gmm_subsample >= 1, "gmm_subsample must be >= 1");
  need(std::isfinite(c.epsilon) && c.epsilon > 0, "epsilon must be finite and > 0");
  need(c.lyapunov == "joint" || c.lyapunov == "pqlf",
       "lyapunov must be \"joint\" (P with the systems) or \"pqlf\" (P from the P-QLF step), not \"" +
           c.lyapunov + "\"");
  need(c.joint_max_evals >= 1, "joint_max_evals must be >= 1");
}

void validate_data(const Mat& x, const Mat& xdot, const Vec& attractor) {
  const Eigen::Index d = x.rows();
  if (d == 0 || x.cols() == 0) throw std::invalid_argument("lpvds fit: x is empty");
  if (xdot.rows() != d || xdot.cols() != x.cols())
    throw std::invalid_argument("lpvds fit: x is " + std::to_string(d) + " x " + std::to_string(x.cols()) +
                                ", xdot " + std::to_string(xdot.rows()) + " x " +
                                std::to_string(xdot.cols()));
  if (attractor.size() != d)
    throw std::invalid_argument("lpvds fit: the attractor has " + std::to_string(attractor.size()) +
                                " entries, x has " + std::to_string(d) + " rows");
  if (!x.allFinite() || !xdot.allFinite() || !attractor.allFinite())
    throw std::invalid_argument("lpvds fit: x, xdot or the attractor has a non-finite entry");
}

Mat every_nth_column(const Mat& m, int n) {
  Mat out(m.rows(), (m.cols() + n - 1) / n);
  for (Eigen::Index c = 0; c < out.cols(); ++c) out.col(c) = m.col(c * n);
  return out;
}

}  // namespace

LpvdsModel::LpvdsModel(const Mat& p, LinearMixture mixture) : p_(p), mixture_(std::move(mixture)) {
  const int d = mixture_.dim();
  if (p_.rows() != d || p_.cols() != d)
    throw std::invalid_argument("lpvds: P must be " + std::to_string(d) + " x " + std::to_string(d));
  if (!p_.allFinite() || (p_ - p_.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, p_.norm()))
    throw std::invalid_argument("lpvds: P must be finite and symmetric");
  if (!(Eigen::SelfAdjointEigenSolver<Mat>(p_, Eigen::EigenvaluesOnly).eigenvalues().minCoeff() > 0))
    throw std::invalid_argument("lpvds: P is not positive definite");
  for (int k = 0; k < num_components(); ++k) {
    const double lam = lyapunov_eigenvalue(mixture_.components()[k].a, p_);
    if (!(lam < 0))
      throw std::invalid_argument("lpvds: component " + std::to_string(k) + ": lambda_max(A^T P + P A) = " +
                                  std::to_string(lam) + " >= 0: the model would not be stable");
  }
}

double LpvdsModel::max_lyapunov_eigenvalue() const {
  double worst = -std::numeric_limits<double>::infinity();
  for (const auto& c : mixture_.components()) worst = std::max(worst, lyapunov_eigenvalue(c.a, p_));
  return worst;
}

LpvdsModel LpvdsModel::fit(const Mat& x, const Mat& xdot, const Vec& attractor, const LpvdsConfig& cfg,
                           LpvdsResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  fix_gemm_blocking();  // the EM sums over all samples: the same on every CPU
  validate_config(cfg);
  validate_data(x, xdot, attractor);
  const Mat x_rel = x.colwise() - attractor;
  LpvdsResult res;

  // 1. The GMM over positions.
  std::mt19937_64 rng(cfg.seed);
  EmOptions em;
  em.iterations = cfg.em_iterations;
  em.context = "lpvds fit";
  const Mat z = every_nth_column(x_rel, cfg.gmm_subsample);
  Gmm gmm;
  if (cfg.components > 0) {
    gmm = fit_gmm_best(z, cfg.components, cfg.replicates, em, rng).gmm;
  } else {
    GmmSelection sel = select_gmm(z, cfg.max_components, cfg.replicates, em, rng);
    res.bic = sel.bic;
    gmm = std::move(sel.best.gmm);
  }
  const int K = gmm.num_components();
  res.components = K;
  Mat logp, resp;
  gmm_log_densities(gmm, x_rel, &logp, em.context);
  gmm_responsibilities(logp, gmm.priors, &resp);

  // 2. P.
  PqlfOptions po;
  po.eigen_floor = cfg.pqlf_eigen_floor;
  po.weight = cfg.pqlf_weight;
  po.max_evals = cfg.pqlf_max_evals;
  PqlfResult pr;
  Mat p = learn_pqlf(x_rel, xdot, po, &pr);
  p = 0.5 * (p + p.transpose());
  res.pqlf_objective = pr.objective;
  res.qlf_objective = pr.initial_objective;
  res.pqlf_violating_fraction = pr.violating_fraction;
  res.pqlf_stop_reason = pr.stop_reason;
  if (cfg.lyapunov == "joint") {
    JointLyapunovOptions jo;
    jo.epsilon = cfg.epsilon;
    jo.max_evals = cfg.joint_max_evals;
    JointLyapunovResult jr;
    p = fit_joint_lyapunov(x_rel, xdot, resp.transpose(), {Mat::Identity(x.rows(), x.rows()), p}, jo, &jr);
    res.joint_objectives = jr.per_start;
    res.joint_stop_reason = jr.stop_reason;
  }

  // 3. The systems.
  LpvRegressionResult rr;
  const std::vector<Mat> a = fit_lpv_systems(x_rel, xdot, resp.transpose(), p, cfg.epsilon, &rr);
  std::vector<MixtureComponent> comps(K);
  for (int k = 0; k < K; ++k) {
    comps[k].prior = gmm.priors[k];
    comps[k].mean = gmm.means.col(k);
    comps[k].covariance = 0.5 * (gmm.covs[k] + gmm.covs[k].transpose());
    comps[k].a = a[k];
  }
  LpvdsModel model(p, LinearMixture(attractor, std::move(comps), "lpvds fit"));
  res.final_mse = model.mixture().mean_squared_error(x, xdot);
  res.duality_gap = rr.duality_gap;
  res.newton_steps = rr.newton_steps;
  res.max_lyapunov_eigenvalue = model.max_lyapunov_eigenvalue();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (result) *result = res;
  return model;
}

nlohmann::json LpvdsModel::to_json() const {
  nlohmann::json j = mixture_.to_json("lpvds");
  j["p"] = p_;
  return j;
}

LpvdsModel LpvdsModel::from_json(const nlohmann::json& j) {
  LinearMixture m = LinearMixture::from_json(j, "lpvds");
  const Mat p =
      mixture_json::read_square(mixture_json::field(j, "p", "model", "lpvds"), m.dim(), "model.p", "lpvds");
  try {
    return LpvdsModel(p, std::move(m));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("lpvds json: ") + e.what());
  }
}

void LpvdsModel::write_fields(nlohmann::json& file) const { file["lpvds"] = to_json(); }

std::shared_ptr<LpvdsModel> LpvdsModel::from_fields(const nlohmann::json& j, int d, int dc) {
  if (d != dc)
    throw std::runtime_error("an lpvds model controls its whole state: state_dim must equal controlled_dim");
  if (!j.contains("lpvds")) throw std::runtime_error("missing field 'lpvds'");
  auto model = std::make_shared<LpvdsModel>(from_json(j.at("lpvds")));
  if (model->dim() != d)
    throw std::runtime_error("field 'lpvds.dim' is " + std::to_string(model->dim()) + " but state_dim is " +
                             std::to_string(d));
  return model;
}

std::unique_ptr<VelocityField> LpvdsModel::make_policy() const {
  return std::make_unique<LpvdsPolicy>(self<LpvdsModel>());
}

std::unique_ptr<ImageVelocityField> LpvdsModel::make_image_policy() const {
  require_image_model();  // throws: an LPV-DS model reads no image
  return nullptr;
}

LpvdsPolicy::LpvdsPolicy(std::shared_ptr<const LpvdsModel> model) : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("lpvds policy: null model");
  r_.resize(model_->dim());
  z_.resize(model_->dim());
  s_.resize(model_->num_components());
}

void LpvdsPolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  if (x.size() != model_->dim() || xdot_c.size() != model_->dim())
    throw std::invalid_argument("lpvds policy: evaluate got x of size " + std::to_string(x.size()) +
                                " and xdot of size " + std::to_string(xdot_c.size()) + ", expected " +
                                std::to_string(model_->dim()));
  model_->mixture().evaluate(x.data(), xdot_c.data(), r_.data(), z_.data(), s_.data());
}

}  // namespace andp
