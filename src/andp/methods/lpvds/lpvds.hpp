#pragma once
// LPV-DS baseline (Figueroa & Billard, "A Physically-Consistent Bayesian Non-Parametric Mixture Model for
// Dynamical System Learning", CoRL 2018; the public code nbfigueroa/ds-opt), the variant "EM-GMM, O2
// P-QLF" of its LASA table (and, with lyapunov "pqlf", "EM-GMM, O3 P-QLF"):
//   xdot = sum_k gamma_k(x) A_k (x - x*),  gamma_k = responsibilities of a GMM over the positions,
//   A_k^T P + P A_k <= -epsilon I for one P > 0, so V = (x - x*)^T P (x - x*) decreases along every
//   trajectory: globally asymptotically stable for any gamma.
// Fitting, as in ds-opt's evaluation (evaluate_LPVDS_EM.m) and its three steps:
//  1. GMM over x - x* by EM, K chosen by BIC over 1..max_components with 10 EM replicates per K and the
//     elbow rule of the LPV-DS code (core/gmm.hpp), on every gmm_subsample-th training sample. The
//     physically-consistent prior (PC-GMM) is not built.
//  2. P from the P-QLF fit (pqlf.hpp) on all training samples.
//  3. O2 (lyapunov "joint"): P searched together with the A_k (joint_lyapunov.hpp), from P = I (the code's
//     start) and from the P-QLF P. O3 ("pqlf"): the P of step 2 as it is.
//  4. A_k from the convex problem with that P (lpv_regression.hpp), b_k = -A_k x*.
// Differences from the published code, none of them in the algorithm: BIC counts K D (D + 1) / 2 covariance
// parameters (the code K D (D - 1) / 2; the elbow rule's choice is the same, a penalty linear in K does not
// move it), the covariances are regularised relative to the data's scale (the code adds 1e-6 in the data's
// units), gamma is a log-domain softmax (the code adds 2.2e-16 to every density) and no component is forced
// to a symmetric A_k (O2's code makes A_1, the component nearest x*, symmetric).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/velocity_field.hpp"
#include "andp/methods/linear_mixture.hpp"
#include "andp/methods/model.hpp"
#include "common/config_json.hpp"

namespace andp {

struct LpvdsConfig {
  int max_components = 15;  // BIC selection over K = 1..max_components
  int components = 0;       // > 0: this K, no selection
  int replicates = 10;      // EM runs per K (the best likelihood is kept)
  int em_iterations = 100;
  int gmm_subsample = 2;  // the GMM sees every n-th training sample (ds-opt: 2)
  double epsilon = 1e-3;  // A_k^T P + P A_k <= -epsilon I [1/s in P's units]
  double pqlf_eigen_floor = 0.1;
  double pqlf_weight = 1e-4;
  int pqlf_max_evals = 2000;
  // "joint": P searched with the A_k (the evaluation's O2, joint_lyapunov.hpp), from P = I and the P-QLF P;
  // "pqlf": P from the P-QLF step, then the A_k (its O3).
  std::string lyapunov = "joint";
  int joint_max_evals = 200;
  uint64_t seed = 1;
};
ANDP_CONFIG_JSON(LpvdsConfig, max_components, components, replicates, em_iterations, gmm_subsample, epsilon,
                 pqlf_eigen_floor, pqlf_weight, pqlf_max_evals, lyapunov, joint_max_evals, seed)

struct LpvdsResult {
  double seconds = 0;
  int components = 0;
  std::vector<double> bic;    // K = 1.. (empty with a fixed K)
  double pqlf_objective = 0;  // J(P) and J(I) of the P-QLF step
  double qlf_objective = 0;
  double pqlf_violating_fraction = 0;
  std::string pqlf_stop_reason;
  std::vector<double>
      joint_objectives;  // "joint": the A_k problem's mse where the search from I, P-QLF ended
  std::string joint_stop_reason;
  double final_mse = 0;    // mean_t |f(x_t) - xdot_t|^2 on the training data
  double duality_gap = 0;  // of the A_k problem, relative to sum |xdot|^2
  int newton_steps = 0;
  double max_lyapunov_eigenvalue = 0;  // max_k lambda_max(A_k^T P + P A_k), checked <= -epsilon
};

class LpvdsModel final : public Model {
 public:
  // Validates the mixture (LinearMixture), P symmetric positive definite and lambda_max(A_k^T P + P A_k) < 0
  // for every k. Throws std::invalid_argument naming the problem.
  LpvdsModel(const Mat& p, LinearMixture mixture);

  static LpvdsModel fit(const Mat& x, const Mat& xdot, const Vec& attractor, const LpvdsConfig& cfg,
                        LpvdsResult* result);

  int dim() const { return mixture_.dim(); }
  int num_components() const { return mixture_.num_components(); }
  const Mat& lyapunov_matrix() const { return p_; }  // P
  const LinearMixture& mixture() const { return mixture_; }
  // max_k lambda_max(A_k^T P + P A_k) (< 0).
  double max_lyapunov_eigenvalue() const;

  std::string kind() const override { return "lpvds"; }
  int state_dim() const override { return dim(); }
  int controlled_dim() const override { return dim(); }
  const Vec& attractor() const override { return mixture_.attractor(); }
  bool needs_image() const override { return false; }
  std::unique_ptr<VelocityField> make_policy() const override;
  std::unique_ptr<ImageVelocityField> make_image_policy() const override;  // throws: no image
  void write_fields(nlohmann::json& file) const override;                  // {"lpvds": to_json()}
  static std::shared_ptr<LpvdsModel> from_fields(const nlohmann::json& file, int state_dim,
                                                 int controlled_dim);

  // LinearMixture::to_json("lpvds") plus "p" (rows); from_json(to_json()) is exact.
  nlohmann::json to_json() const;
  static LpvdsModel from_json(const nlohmann::json& j);

 private:
  Mat p_;
  LinearMixture mixture_;
};

// The control-loop view; evaluate() does not allocate after construction.
class LpvdsPolicy final : public VelocityField {
 public:
  explicit LpvdsPolicy(std::shared_ptr<const LpvdsModel> model);
  int state_dim() const override { return model_->dim(); }
  int controlled_dim() const override { return model_->dim(); }
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }

 private:
  std::shared_ptr<const LpvdsModel> model_;
  Vec r_, z_, s_;
};

}  // namespace andp
