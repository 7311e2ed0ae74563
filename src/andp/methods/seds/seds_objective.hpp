#pragma once
// The SEDS optimisation problem (seds.hpp, fit() step 4): the unconstrained parameterisation whose every
// point satisfies the SEDS constraints, the MSE objective with its analytic gradient, the starting point
// packed from an EM fit, the decoding back to mixture components, and the final feasibility check.
// Everything here is in normalised units with x in the attractor frame; fit() maps the model back.
#include <vector>

#include "andp/core/types.hpp"
#include "andp/methods/linear_mixture.hpp"

namespace andp::seds_detail {

// The SEDS MSE objective J(p) = 1/(2N) sum_t |f_p(x_t) - v_t|^2 over the unconstrained parameter vector p of
// fit() step 4, with x in the attractor frame. Per component k, in this order: logit a_k (1), mean (d),
// Cholesky factor of Sigma_k row-major lower triangle with log diagonal (d(d+1)/2), then d^2 entries for
// A_k: B_k lower triangle (d(d+1)/2) and C_k strict lower triangle (d(d-1)/2) in the stable
// parameterisation, or A_k itself row-major when `direct` (the published solver's parameters, feasible only
// under the constraints of symmetric_part_constraint). Exposed so tests can check the analytic gradient.
class MseObjective {
 public:
  // max_rate > 0 bounds |A_k|_2 < max_rate (normalised units): the symmetric part's norm below max_rate / 2
  // and the skew part's below max_rate / 2, each through a smooth squashing of its raw parameters.
  // `direct` takes A_k's entries as parameters; the rate bound is then the caller's constraint.
  MseObjective(const Mat& x, const Mat& v, int components, double delta, double max_rate = 0,
               bool direct = false);
  int dim() const { return d_; }
  bool direct() const { return direct_; }
  double delta() const { return delta_; }
  // Where A_k's d^2 parameters start in p.
  int a_offset(int k) const { return k * per_component_ + 1 + d_ + d_ * (d_ + 1) / 2; }
  int num_components() const { return components_; }
  int num_params() const { return components_ * per_component_; }
  int per_component() const { return per_component_; }
  // J, and dJ/dp into grad (num_params() entries) unless grad is nullptr.
  double evaluate(const double* p, double* grad);
  // A_k of a parameter vector (d x d).
  Mat a_matrix(const double* p, int k) const;
  // The raw parameters of B_k (lower triangular) and C_k (strictly lower) that give b and c: the inverse of
  // the squashing (b and c first shrunk inside the bound if they exceed it). Identity when unbounded.
  Mat raw_b(const Mat& b) const;
  Mat raw_c(const Mat& c) const;

 private:
  void unpack(const double* p);
  void clear_gradient();
  // The responsibilities h_ at sample t (and the whitened residuals z_ they came from).
  void responsibilities(Eigen::Index t);
  // Adds sample t's share of dJ/d(logits, means, L, A) to the accumulators (e_, f_, y_, z_ and h_ of t).
  void accumulate_gradient(Eigen::Index t);
  // Writes the accumulated gradient, in the order of p and through the squashing, times inv_n.
  void write_gradient(double inv_n, double* grad) const;

  const Mat& x_;
  const Mat& v_;
  int d_, components_, per_component_;
  double delta_;
  bool direct_ = false;
  // Squashing scales (0: unbounded): B = b_scale u / sqrt(1 + |u|^2), C = c_scale w / sqrt(1 + |w|^2) for the
  // raw lower-triangular parameters u (of B) and w (of C).
  double b_scale_ = 0, c_scale_ = 0;
  std::vector<Mat> l_, a_, b_;      // per component: Cholesky factor, A_k, B_k
  std::vector<Mat> b_raw_, c_raw_;  // per component: the raw parameters u and w (bounded case)
  Vec b_norm_, c_norm_;             // per component: sqrt(1 + |u|^2), sqrt(1 + |w|^2)
  Vec sum_log_diag_, logits_;
  Mat means_;
  // Per-sample scratch and per-component gradient accumulators.
  Mat z_, w_, y_, grad_m_;  // d x K
  std::vector<Mat> grad_l_, grad_a_;
  Vec s_, h_, e_, f_, grad_logit_;
};

// The starting point of the optimiser from priors, x-means, x-covariances and A_k (normalised units), each
// A_k projected onto {A : A + A^T <= -delta I} where it lies outside.
Vec pack_params(const Vec& priors, const Mat& means, const std::vector<Mat>& covs, const std::vector<Mat>& as,
                double delta, const MseObjective& objective);

// The mixture components of a parameter vector in the caller's units: means times s_x, covariances times
// s_x^2, A_k times s_v / s_x. Not yet checked against the constraint's margin (project_to_feasible).
std::vector<MixtureComponent> components_of(const MseObjective& objective, const Vec& params, double s_x,
                                            double s_v);

// lambda_max(A + A^T).
double max_symmetric_eigenvalue(const Mat& a);

// The published solver's constraint on component k of a direct parameter vector: lambda_max(A_k + A_k^T) +
// delta (<= 0 when feasible), and its gradient into grad (num_params() entries) unless grad is nullptr:
// 2 v v^T on A_k's entries, v the top eigenvector (the derivative where lambda_max is simple).
double symmetric_part_constraint(const MseObjective& objective, const double* p, int k, double* grad);

// If lambda_max(A + A^T) > -margin, shifts A by -s I (s = half the excess, plus round-off slack) so that
// lambda_max(A + A^T) <= -margin, leaving A - A^T unchanged; returns whether it shifted.
bool project_to_feasible(double margin, Mat* a);

}  // namespace andp::seds_detail
