#pragma once
// The system matrices of LPV-DS given the mixture's responsibilities and the Lyapunov matrix P: the convex
// problem of the LPV-DS code (its "O2": P given),
//   minimise  sum_t | xdot_t - sum_k gamma_k(x_t) A_k x~_t |^2   (x~ = x - x*, so b_k = -A_k x*)
//   s.t.      A_k^T P + P A_k <= -epsilon I   for every k,
// solved exactly (to a duality gap of 1e-9 relative to sum_t |xdot_t|^2) by a log-barrier interior-point
// method with Newton steps in M_k = P A_k, where the constraint is sym(M_k) <= -(epsilon / 2) I. The
// published code solves the same problem with an SDP solver (YALMIP + SeDuMi).
#include <string>
#include <vector>

#include "andp/core/types.hpp"

namespace andp {

struct LpvRegressionResult {
  double mse = 0;          // mean_t |residual|^2 at the solution
  double duality_gap = 0;  // bound on (objective - optimum) / sum_t |xdot_t|^2
  int newton_steps = 0;
  double max_constraint = 0;  // max_k lambda_max(A_k^T P + P A_k) (<= -epsilon)
};

// x_rel, xdot: d x N; gamma: K x N responsibilities; p: d x d SPD. Returns A_1..A_K. Throws
// std::invalid_argument on bad sizes, std::runtime_error if the solution violates the constraint.
std::vector<Mat> fit_lpv_systems(const Mat& x_rel, const Mat& xdot, const Mat& gamma, const Mat& p,
                                 double epsilon, LpvRegressionResult* result);

}  // namespace andp
