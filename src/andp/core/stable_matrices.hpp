#pragma once
// The N elementary linear systems of an ANDP, parameterised so that stability holds for ANY parameter value:
//   A_i = L_i L_i^T + eps I + (S_i - S_i^T)
// with L_i lower triangular whose diagonal is softplus(p) > 0 and S_i strictly lower triangular. Then
// A_i + A_i^T = 2 (L_i L_i^T + eps I) >= 2 eps I > 0, whatever the optimiser does.
#include <random>
#include <vector>

#include "andp/core/types.hpp"

namespace andp {

class StableMatrices {
 public:
  StableMatrices() = default;
  StableMatrices(int dim, int count, double eps);

  int dim() const { return dim_; }
  int count() const { return count_; }
  double eps() const { return eps_; }
  int params_per_matrix() const { return dim_ * (dim_ + 1) / 2 + dim_ * (dim_ - 1) / 2; }
  int num_params() const { return count_ * params_per_matrix(); }

  // Parameters that make every A_i = rate * I plus a small random perturbation.
  void init_params(double* params, double rate, double noise, std::mt19937_64& rng) const;
  // Builds A_i from params (i = 0..count-1) into a (dim x dim*count) block matrix [A_0 A_1 ...].
  void build(const double* params, MatRef a_all) const;
  // Chain rule: given dL/dA_i stacked as [G_0 G_1 ...] (dim x dim*count), ADDS dL/dparams into grad.
  void backward(const double* params, const ConstMatRef& grad_a_all, double* grad) const;

 private:
  int dim_ = 0, count_ = 0;
  double eps_ = 0.0;
};

double softplus(double x);
double softplus_inverse(double y);  // y > 0

}  // namespace andp
