#include "andp/methods/seds/seds.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "andp/core/gemm_blocking.hpp"
#include "andp/core/gmm.hpp"
#include "andp/core/limits.hpp"
#include "andp/core/nlopt_minimizer.hpp"
#include "common/json_file.hpp"

namespace andp {

namespace {

using seds_detail::max_symmetric_eigenvalue;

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

void check_config(const SedsConfig& cfg) {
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
  if (cfg.solver != "parameterised" && cfg.solver != "constrained")
    throw std::invalid_argument("seds fit: config.solver '" + cfg.solver +
                                "' must be \"parameterised\" or \"constrained\"");
  if (cfg.objective != "mse")
    throw std::invalid_argument("seds fit: config.objective '" + cfg.objective +
                                "' is not implemented (only \"mse\")");
}

void check_data(const Mat& x, const Mat& xdot, const Vec& attractor) {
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
}

// K components need K (2d + 1) samples.
void check_samples(const Mat& x, int K) {
  const Eigen::Index d = x.rows(), n = x.cols();
  const Eigen::Index need = static_cast<Eigen::Index>(K) * (2 * d + 1);
  if (n < need)
    throw std::invalid_argument("seds fit: " + std::to_string(n) + " samples are too few for " +
                                std::to_string(K) + " components in " + std::to_string(d) +
                                "-D (need at least K (2d + 1) = " + std::to_string(need) + ")");
}

// The data in normalised units: divided by two scalars, which keeps the constraint family
// (A_raw = (s_v / s_x) A_n).
struct NormalisedData {
  Mat x, v;                 // attractor frame
  double s_x = 0, s_v = 0;  // RMS |x - x*|, RMS |xdot|
  double delta = 0;         // the eigenvalue margin in these units
};

NormalisedData normalise(const Mat& x, const Mat& xdot, const Vec& attractor, double min_eigen_margin) {
  NormalisedData nd;
  const Mat xr = x.colwise() - attractor;
  nd.s_x = std::sqrt(xr.colwise().squaredNorm().mean());
  nd.s_v = std::sqrt(xdot.colwise().squaredNorm().mean());
  if (!(nd.s_x > 0)) throw std::invalid_argument("seds fit: every sample of x is at the attractor");
  if (!(nd.s_v > 0)) throw std::invalid_argument("seds fit: every velocity in xdot is zero");
  nd.x = xr / nd.s_x;
  nd.v = xdot / nd.s_v;
  nd.delta = min_eigen_margin * nd.s_x / nd.s_v;
  return nd;
}

// EM on the joint [x; v], K given or chosen by BIC (recorded in res).
GmmFit fit_joint_gmm(const NormalisedData& nd, const SedsConfig& cfg, const EmOptions& em, SedsResult* res) {
  std::mt19937_64 rng(cfg.seed);
  Mat zjoint(2 * nd.x.rows(), nd.x.cols());
  zjoint << nd.x, nd.v;
  if (cfg.components > 0) return fit_gmm(zjoint, cfg.components, em, rng);
  GmmSelection sel = select_gmm(zjoint, cfg.max_components, cfg.replicates, em, rng);
  res->bic = std::move(sel.bic);
  return std::move(sel.best);
}

// The starting point of the optimiser: the joint GMM's x-marginal, and per component A_k by
// responsibility-weighted least squares through the origin (b_k = 0), projected by pack_params.
Vec initial_params(const Gmm& g, const NormalisedData& nd, const EmOptions& em,
                   const seds_detail::MseObjective& objective) {
  const Eigen::Index d = nd.x.rows();
  const int K = g.num_components();
  Vec priors = g.priors;
  Mat means = g.means.topRows(d);
  std::vector<Mat> covs(K), as(K);
  Gmm gx;
  gx.priors = priors;
  gx.means = means;
  gx.covs.resize(K);
  for (int k = 0; k < K; ++k) covs[k] = gx.covs[k] = g.covs[k].topLeftCorner(d, d);
  Mat logp, resp;
  gmm_log_densities(gx, nd.x, &logp, em.context);
  gmm_responsibilities(logp, gx.priors, &resp);
  for (int k = 0; k < K; ++k) {
    const Mat xw = nd.x * resp.col(k).asDiagonal();
    Mat sxx = xw * nd.x.transpose();
    const Mat svx = nd.v * xw.transpose();
    sxx.diagonal().array() += 1e-6 * sxx.trace() / static_cast<double>(d) + 1e-12;
    as[k] = sxx.llt().solve(svx.transpose()).transpose();  // A = Svx Sxx^{-1}, Sxx symmetric
  }
  return seds_detail::pack_params(priors, means, covs, as, nd.delta, objective);
}

// The rate bound of the constrained solver: |A_k|_F^2 - bound (<= 0 within it; |A|_2 <= |A|_F), and its
// gradient (2 A_k on A_k's entries) into grad unless grad is nullptr.
double rate_constraint(const seds_detail::MseObjective& objective, int k, double bound, const double* p,
                       double* grad) {
  const int at = objective.a_offset(k), n = objective.dim() * objective.dim();
  if (grad) {
    std::fill(grad, grad + objective.num_params(), 0.0);
    for (int i = 0; i < n; ++i) grad[at + i] = 2 * p[at + i];
  }
  return Eigen::Map<const Vec>(p + at, n).squaredNorm() - bound;
}

// The constrained solver's problem: lambda_max(A_k + A_k^T) + delta <= 0 per component, and with a rate
// bound |A_k|_F^2 <= max_rate_factor^2 (normalised units, where the data's rate is 1).
void add_constraints(const seds_detail::MseObjective& objective, const SedsConfig& cfg, NloptSettings* s) {
  s->algorithm = "LD_SLSQP";
  s->name = "slsqp";
  s->constraint_tolerance = 1e-12;
  const double bound = cfg.max_rate_factor * cfg.max_rate_factor;
  for (int k = 0; k < objective.num_components(); ++k) {
    s->inequalities.push_back([&objective, k](const double* p, double* grad) {
      return seds_detail::symmetric_part_constraint(objective, p, k, grad);
    });
    if (cfg.max_rate_factor > 0)
      s->inequalities.push_back([&objective, k, bound](const double* p, double* grad) {
        return rate_constraint(objective, k, bound, p, grad);
      });
  }
}

// Whether a direct parameter vector satisfies the constrained solver's problem up to 1e-6 (normalised
// units): SQP's iterates sit on the constraint to within its tolerance, and final_model's projection closes
// what is left (the shift is at most 1e-6).
bool feasible(const seds_detail::MseObjective& objective, const SedsConfig& cfg, const double* p) {
  const double bound = cfg.max_rate_factor * cfg.max_rate_factor;
  for (int k = 0; k < objective.num_components(); ++k) {
    if (seds_detail::symmetric_part_constraint(objective, p, k, nullptr) > 1e-6) return false;
    if (cfg.max_rate_factor > 0 && rate_constraint(objective, k, bound, p, nullptr) > bound * 1e-9)
      return false;
  }
  return true;
}

// L-BFGS (or, constrained, SLSQP) from p within cfg.max_evals evaluations (the constraints hold by
// construction of the parameterisation); returns the best finite point seen, p itself when there was none.
Vec optimise(seds_detail::MseObjective& objective, const Vec& p, const SedsConfig& cfg, SedsResult* res) {
  if (cfg.max_evals == 0) {
    res->stop_reason = "no optimisation (max_evals = 0): EM initialisation projected onto the constraints";
    return p;
  }
  // The best finite point seen is kept (NLopt's final point can be a worse one after a failed line search).
  double best = std::numeric_limits<double>::infinity();
  Vec best_p;
  auto f = [&](const double* xp, double* gp, bool*) {
    const double value = objective.evaluate(xp, gp);
    if (std::isfinite(value) && value < best && (!objective.direct() || feasible(objective, cfg, xp))) {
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
  if (objective.direct()) add_constraints(objective, cfg, &settings);
  const NloptOutcome out = nlopt_minimize(f, p, settings);
  res->stop_reason = out.stop_reason;
  res->evaluations = out.evaluations;
  return best_p.size() != 0 ? best_p : p;
}

}  // namespace

// ---- SedsModel ------------------------------------------------------------------------------------------

SedsModel::SedsModel(const Vec& attractor, std::vector<Component> components)
    : mixture_(attractor, std::move(components), "seds") {
  for (int k = 0; k < num_components(); ++k) {
    const double lam = max_symmetric_eigenvalue(mixture_.components()[k].a);
    if (!(lam < 0))
      throw std::invalid_argument("seds: component " + std::to_string(k) + ": lambda_max(A + A^T) = " +
                                  number_excerpt(lam) + " >= 0: the model would not be stable");
  }
}

Vec SedsModel::max_symmetric_eigenvalues() const {
  Vec lam(num_components());
  for (int k = 0; k < num_components(); ++k) lam[k] = max_symmetric_eigenvalue(components()[k].a);
  return lam;
}

Mat SedsModel::predict(const Mat& x) const {
  if (x.rows() != dim())
    throw std::invalid_argument("seds predict: x has " + std::to_string(x.rows()) +
                                " rows, the model has dim " + std::to_string(dim()));
  return mixture_.predict(x);
}

namespace {

// The model of a parameter vector in the caller's units, each A_k checked against the margin in those units
// and its symmetric part shifted where round-off broke it (counted in *projected unless nullptr).
SedsModel model_of(const seds_detail::MseObjective& objective, const Vec& params, const NormalisedData& nd,
                   const Vec& attractor, double min_eigen_margin, int* projected) {
  std::vector<MixtureComponent> comps = seds_detail::components_of(objective, params, nd.s_x, nd.s_v);
  for (MixtureComponent& c : comps)
    if (seds_detail::project_to_feasible(min_eigen_margin, &c.a) && projected) ++*projected;
  return SedsModel(attractor, std::move(comps));
}

// The optimised model, or the EM initialisation where the optimiser left a degenerate covariance (on nearly
// collinear data, a straight line, it can; the initialisation is already inside the constraints). Records
// the projections and the fallback in res, and throws should the model still violate the margin.
SedsModel final_model(const seds_detail::MseObjective& objective, const Vec& p, const Vec& p_initial,
                      const NormalisedData& nd, const Mat& x, const Mat& xdot, const Vec& attractor,
                      const SedsConfig& cfg, SedsResult* res) {
  int projected = 0;
  std::optional<SedsModel> fitted;
  try {
    fitted.emplace(model_of(objective, p, nd, attractor, cfg.min_eigen_margin, &projected));
    if (!std::isfinite(fitted->mixture().mean_squared_error(x, xdot))) fitted.reset();
  } catch (const std::invalid_argument&) {
    fitted.reset();
  }
  if (!fitted) {
    projected = 0;
    fitted.emplace(model_of(objective, p_initial, nd, attractor, cfg.min_eigen_margin, &projected));
    res->stop_reason += "; optimised covariance degenerate: kept the EM initialisation";
  }
  res->projected_components = projected;
  SedsModel model = std::move(*fitted);
  if (res->projected_components > 0)
    res->stop_reason += "; " + std::to_string(res->projected_components) +
                        " component(s) projected to feasibility (symmetric part shifted)";
  res->feasible = (model.max_symmetric_eigenvalues().array() <= -cfg.min_eigen_margin).all();
  if (!res->feasible)
    throw std::runtime_error("seds fit: the final model violates lambda_max(A + A^T) <= -" +
                             number_excerpt(cfg.min_eigen_margin) + " after projection");
  return model;
}

}  // namespace

SedsModel SedsModel::fit(const Mat& x, const Mat& xdot, const Vec& attractor, const SedsConfig& cfg,
                         SedsResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  fix_gemm_blocking();  // the EM and likelihood products over all samples: the same sums on every CPU
  check_config(cfg);
  check_data(x, xdot, attractor);
  check_samples(x, std::max(cfg.components, 1));
  const NormalisedData nd = normalise(x, xdot, attractor, cfg.min_eigen_margin);

  EmOptions em;
  em.iterations = cfg.em_iterations;
  em.context = "seds fit";
  SedsResult res;
  const GmmFit joint = fit_joint_gmm(nd, cfg, em, &res);
  const int K = joint.gmm.num_components();
  check_samples(x, K);
  res.components = K;
  res.em_iterations = joint.iterations;

  // In normalised units the data's rate s_v / s_x is 1: the bound is max_rate_factor there.
  seds_detail::MseObjective objective(nd.x, nd.v, K, nd.delta, cfg.max_rate_factor,
                                      cfg.solver == "constrained");
  const Vec p_initial = initial_params(joint.gmm, nd, em, objective);
  res.initial_mse = model_of(objective, p_initial, nd, attractor, cfg.min_eigen_margin, nullptr)
                        .mixture()
                        .mean_squared_error(x, xdot);
  const Vec p = optimise(objective, p_initial, cfg, &res);
  SedsModel model = final_model(objective, p, p_initial, nd, x, xdot, attractor, cfg, &res);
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
