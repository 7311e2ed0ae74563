#pragma once
// P and the systems of LPV-DS together: the variant "O2" of the LPV-DS evaluation (its code's constraint
// type 1, solved there with PENLAB from P = I, A_k = -I),
//   minimise_{P >= I, A_k}  sum_t | xdot_t - sum_k gamma_k(x_t) A_k x~_t |^2
//   s.t.                    A_k^T P + P A_k <= -epsilon I   for every k.
// For a fixed P the problem in the A_k is convex and solved exactly (lpv_regression.hpp), so the search runs
// over P alone, on J(P) = that problem's optimum. J depends on P's direction only (scaling P up only relaxes
// epsilon), so P is normalised to lambda_min(P) = 1, the code's P >= I where it binds, and parametrised by
// its Cholesky factor with L_00 = 1 (d (d + 1) / 2 - 1 parameters; the diagonal as logarithms). NLopt's
// BOBYQA searches from each start given; the lowest J wins (a local method on a non-convex problem, like
// the code's solver).
#include <string>
#include <vector>

#include "andp/core/types.hpp"

namespace andp {

struct JointLyapunovOptions {
  double epsilon = 1e-3;
  int max_evals = 200;  // per start
};

struct JointLyapunovResult {
  double objective = 0;           // J at the returned P: mean_t |residual|^2
  std::vector<double> per_start;  // J where each start's search ended, in the order given
  int best_start = 0;             // which start the returned P came from
  int evaluations = 0;            // over all starts
  std::string stop_reason;        // of the winning search
};

// x_rel, xdot: d x N; gamma: K x N responsibilities; starts: SPD d x d matrices (at least one). Returns P
// with lambda_min(P) = 1. Throws std::invalid_argument on bad sizes, options or a start that is not SPD.
Mat fit_joint_lyapunov(const Mat& x_rel, const Mat& xdot, const Mat& gamma, const std::vector<Mat>& starts,
                       const JointLyapunovOptions& options, JointLyapunovResult* result);

// The map of the search, exposed for its tests: P(theta) = L L^T / lambda_min(L L^T) and a theta of a P.
Mat joint_lyapunov_matrix(const Vec& theta, int d);
Vec joint_lyapunov_params(const Mat& p);

}  // namespace andp
