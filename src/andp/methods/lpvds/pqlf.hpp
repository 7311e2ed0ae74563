#pragma once
// The P-QLF step of LPV-DS (Figueroa & Billard 2018, after the CLF-DM energy fit of Khansari-Zadeh &
// Billard 2014): a quadratic Lyapunov function V(x) = (x - x*)^T P (x - x*) that the demonstrations follow.
// P minimises
//   J(P) = sum_{t: psi_t > 0} psi_t^2  -  w sum_{t: psi_t < 0} psi_t^2,   psi_t = cos angle(P x~_t, xdot_t),
// (x~ = x - x*; samples with xdot_t = 0 or x~_t = 0 count 0) subject to lambda_min(P) >= eigen_floor and
// |P|_F^2 = d, the normalisation of the LPV-DS code (|P|_F^2 = 2 in 2-D; J depends on P's direction only).
// Solved with NLopt's COBYLA from P = I over a symmetric S with P = sqrt(d) S / |S|_F.
#include <string>

#include "andp/core/types.hpp"

namespace andp {

struct PqlfOptions {
  double eigen_floor = 0.1;  // lambda_min(P) >= eigen_floor (the LPV-DS code's tol_mat_bias)
  double weight = 1e-4;      // w: the reward for samples that already descend V
  int max_evals = 2000;
};

struct PqlfResult {
  double objective = 0;           // J at the returned P
  double initial_objective = 0;   // J at P = I
  double violating_fraction = 0;  // of the samples with a velocity: psi_t > 0 (V increases along the demo)
  int evaluations = 0;
  std::string stop_reason;
};

// x_rel: d x N states relative to x*, xdot: d x N. Returns P (symmetric, lambda_min >= eigen_floor up to
// COBYLA's tolerance, which the caller checks). Throws std::invalid_argument on bad sizes or options.
Mat learn_pqlf(const Mat& x_rel, const Mat& xdot, const PqlfOptions& options, PqlfResult* result);

// J(P) and the fraction of samples with psi_t > 0, for P given.
double pqlf_objective(const Mat& p, const Mat& x_rel, const Mat& xdot, double weight,
                      double* violating_fraction = nullptr);

}  // namespace andp
