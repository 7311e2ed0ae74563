#pragma once
// SEDS baseline (Khansari-Zadeh & Billard, "Learning Stable Nonlinear Dynamical Systems With Gaussian Mixture
// Models", IEEE T-RO 27(5), 2011).
//
// Model, in the attractor frame (x~ = x - x*):  xdot = sum_k h_k(x~) A_k x~,
//   h_k(x~) = pi_k N(x~ | mu_k, Sigma_k) / sum_j pi_j N(x~ | mu_j, Sigma_j)   (GMM responsibilities over x),
//   A_k = Sigma_k^{xdot x} (Sigma_k^{x x})^{-1}, with the SEDS constraints b_k = 0 (mu_xdot_k = A_k mu_k) and
//   A_k + A_k^T negative definite. Then V = |x - x*|^2 has dV/dt = sum_k h_k x~^T (A_k + A_k^T) x~ < 0 for
//   every x != x*, inside or far outside the data: the system is globally asymptotically stable.
// Only (pi_k, mu_k, Sigma_k^{xx}, A_k) enter the DS; the joint GMM over [x; xdot] is implied by
// mu_xdot = A mu, Sigma^{xdot x} = A Sigma^{xx}. The velocity block Sigma^{xdot xdot} only matters to the
// likelihood objective, which is not implemented (objective "mse" only).
//
// Fitting (SedsModel::fit):
//  1. Data normalised by two scalars (s_x = RMS |x - x*|, s_v = RMS |xdot|); isotropic scaling keeps the
//     constraint family, and the model is mapped back to the caller's units at the end.
//  2. k-means++ seeding (std::mt19937_64, seed) + Lloyd iterations, then EM for a full-covariance GMM over
//     the joint [x; xdot] (covariances regularised with 1e-6 * trace(data covariance) / (2d) on the
//     diagonal).
//  3. Initial A_k: responsibility-weighted least squares through the origin (the b_k = 0 regression
//     matrix), projected onto the feasible set.
//  4. The SEDS MSE objective J = 1/(2N) sum_t |f(x_t) - xdot_t|^2 (normalised units) minimised over all
//     of priors, means, x-covariances and A_k with ANALYTIC gradients (pi = softmax(a), Sigma_k = L_k L_k^T
//     with L_k lower triangular, diag = exp(.)). Solver "constrained" (default, the published form): A_k's
//     own entries with lambda_max(A_k + A_k^T) + delta <= 0 (and the rate bound) as constraints of NLopt's
//     SQP (LD_SLSQP). Solver "parameterised": NLopt L-BFGS in a parameterisation that satisfies the
//     constraints by construction,
//       A_k = -(B_k B_k^T + (delta/2) I) + (C_k - C_k^T)   (B_k lower, C_k strictly lower triangular).
//     Either way lambda_max(A_k + A_k^T) <= -delta with delta = min_eigen_margin (1/time units of the data),
//     and both start from the same point.
//  5. The final model is verified (eigenvalues of A_k + A_k^T); a component that round-off (or SQP's
//     tolerance) left above -delta is projected by shifting the symmetric part (A_k -= s I), which SedsResult
//     reports.
//
// Units: x and x* in the caller's position units, xdot in position units per second, A_k in 1/s.
// Samples are columns (d x N).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/velocity_field.hpp"
#include "andp/methods/linear_mixture.hpp"
#include "andp/methods/model.hpp"
#include "andp/methods/seds/seds_objective.hpp"  // seds_detail: the objective, which the tests check
#include "common/config_json.hpp"

namespace andp {

struct SedsConfig {
  // K; 0: chosen by BIC over 1..max_components with `replicates` EM fits per K, on the joint [x; xdot], as
  // the LPV-DS code's SEDS evaluation does (core/gmm.hpp, select_gmm).
  int components = 6;
  int max_components = 15;
  int replicates = 10;
  int em_iterations = 100;  // EM iterations (stops earlier when the log-likelihood stalls)
  int max_evals = 1000;     // objective+gradient evaluations of the SEDS optimisation (0 = EM init only)
  double min_eigen_margin = 1e-3;  // delta: lambda_max(A_k + A_k^T) <= -delta, 1/s
  uint64_t seed = 1;
  std::string objective = "mse";  // only "mse" (velocity regression) is implemented
  // Bound on the systems' rates: |A_k|_2 < max_rate_factor x the data's rate (RMS speed / RMS distance to
  // x*), by construction (0 = unbounded). Without it a component the data barely weighs can take any rate:
  // fits of LASA CShape reached |A_k| = 1915 1/s, which no Euler step of the protocol (0.01 s) resolves.
  double max_rate_factor = 0;
  // "constrained" (default): the published solver's form, A_k's entries with lambda_max(A_k + A_k^T) <=
  // -delta as constraints (and |A_k|_F below the rate bound), solved by NLopt's SQP (LD_SLSQP); the published
  // code runs MATLAB's interior-point fmincon on the same problem; "parameterised": L-BFGS in the
  // parameterisation that is stable by construction (step 4 below).
  std::string solver = "constrained";  // chosen by cross-validation inside the LASA training demos
};
ANDP_CONFIG_JSON(SedsConfig, components, max_components, replicates, em_iterations, max_evals,
                 min_eigen_margin, seed, objective, max_rate_factor, solver)

struct SedsResult {
  double seconds = 0;     // wall clock of the whole fit
  double final_mse = 0;   // mean_t |f(x_t) - xdot_t|^2 on the training data, squared velocity units
  bool feasible = false;  // the final model satisfies lambda_max(A_k + A_k^T) <= -min_eigen_margin for all k
  int evaluations = 0;    // objective+gradient evaluations of the optimiser
  std::string stop_reason;
  int em_iterations = 0;         // EM iterations actually run
  int projected_components = 0;  // components shifted to feasibility after the optimiser
  double initial_mse = 0;   // as final_mse, for the EM initialisation (after projection onto the constraints)
  int components = 0;       // K fitted (chosen by BIC when config.components is 0)
  std::vector<double> bic;  // K = 1.. when chosen by BIC
};

class SedsModel final : public Model {
 public:
  using Component = MixtureComponent;  // mean in the attractor frame, A_k + A_k^T negative definite

  // Validates what LinearMixture does and lambda_max(A_k + A_k^T) < 0. Throws std::invalid_argument naming
  // the component and the problem.
  SedsModel(const Vec& attractor, std::vector<Component> components);

  // Fits a K-component SEDS model to x (d x N) and xdot (d x N); result may be nullptr. Throws
  // std::invalid_argument for mismatched sizes, NaN/Inf, too few samples (N < K (2d + 1)), fewer distinct
  // samples than components, or a bad config.
  static SedsModel fit(const Mat& x, const Mat& xdot, const Vec& attractor, const SedsConfig& cfg,
                       SedsResult* result);

  int dim() const { return mixture_.dim(); }
  int num_components() const { return mixture_.num_components(); }

  // Model: the whole state is controlled, no image.
  std::string kind() const override { return "seds"; }
  int state_dim() const override { return dim(); }
  int controlled_dim() const override { return dim(); }
  const Vec& attractor() const override { return mixture_.attractor(); }
  bool needs_image() const override { return false; }
  std::unique_ptr<VelocityField> make_policy() const override;             // SedsPolicy
  std::unique_ptr<ImageVelocityField> make_image_policy() const override;  // throws: SEDS reads no image
  void write_fields(nlohmann::json& file) const override;                  // {"seds": to_json()}
  // Reads write_fields()'s field; throws std::runtime_error naming the field.
  static std::shared_ptr<SedsModel> from_fields(const nlohmann::json& file, int state_dim,
                                                int controlled_dim);

  const std::vector<Component>& components() const { return mixture_.components(); }
  const LinearMixture& mixture() const { return mixture_; }
  // lambda_max(A_k + A_k^T) per component (< 0; <= -min_eigen_margin for a fitted model), 1/s.
  Vec max_symmetric_eigenvalues() const;

  // xdot at every column of x (d x N); allocates, for evaluation on data sets. The control loop uses
  // SedsPolicy.
  Mat predict(const Mat& x) const;

  // LinearMixture::to_json("seds"); from_json(to_json()) reproduces the outputs bit for bit.
  nlohmann::json to_json() const;
  // Throws std::runtime_error naming the field (e.g. "seds json: components[2].a: ...") on bad input.
  static SedsModel from_json(const nlohmann::json& j);

 private:
  LinearMixture mixture_;
};

class SedsPolicy final : public VelocityField {
 public:
  explicit SedsPolicy(std::shared_ptr<const SedsModel> model);
  int state_dim() const override { return model_->dim(); }
  int controlled_dim() const override { return model_->dim(); }
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }
  const SedsModel& model() const { return *model_; }

 private:
  std::shared_ptr<const SedsModel> model_;
  Vec r_, z_, s_;  // workspace: x - x*, whitened residual, log-weights
};

}  // namespace andp
