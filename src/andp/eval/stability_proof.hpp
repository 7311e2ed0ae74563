#pragma once
// Part (a) of the stability certificate: the proof from the systems' matrices alone.
//
// (a) The proof. The certified systems A_i act on y = R e (e = x_c - x*, R the model's Lyapunov metric,
// the identity unless learned_metric). With mu = min_i lambda_min(A_i + A_i^T) / 2 and
// sigma = max_i |A_i|_2, every convex combination M = sum_i w_i A_i has y^T M y >= mu |y|^2 and
// |M y| <= sigma |y|. Hence, for V = |R e|^2 = |y|^2:
//   - continuous time: dV/dt = -2 y^T M y <= -2 mu V, so |e(t)| <= cond(R) exp(-mu t) |e(0)| and every start
//     within R0 of x* is within r after t_guaranteed = ln(cond(R) R0 / r) / mu;
//   - Euler with step h (Euler in x is Euler in y, R being constant):
//     |y_{k+1}|^2 <= (1 - 2 h mu + h^2 sigma^2) |y_k|^2 < |y_k|^2 for 0 < h < 2 mu / sigma^2.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/methods/andp/andp_model.hpp"

namespace andp {

// dt * sigma of the certificate's RK4 rollouts: the step resolves the fastest system's time scale 1/sigma.
inline constexpr double kStepResolution = 0.25;
// Default horizon of the certificate's rollouts, relative to the guaranteed time.
inline constexpr double kHorizonFactor = 1.5;

struct MatrixCertificate {
  std::vector<double> lambda_min_sym;  // lambda_min(A_i + A_i^T) per certified system (> 0 required)
  std::vector<double> spectral_norm;   // |A_i|_2 per system
  double mu = 0, sigma = 0;            // [1/s]
  double euler_step_bound = 0;         // 2 mu / sigma^2 [s]
  Mat metric;                          // R (d_c x d_c), the identity unless learned_metric
  double metric_condition = 1;         // cond(R) = sigma_max(R) / sigma_min(R)
  double metric_sigma_min = 1;         // sigma_min(R)
  bool positive_definite = false;      // every A_i + A_i^T positive definite
  bool premise = false;                // positive_definite and cond(R) finite: the proof applies
  // Filled by certify() / add_guaranteed_time() from the start box (0 until then):
  double farthest_start = 0;   // R0 = max |x_c - x*| over the start box's corners
  double radius = 0;           // r = converge_fraction x the data's extent
  double guaranteed_time = 0;  // ln(cond(R) R0 / r) / mu [s] (0 if cond(R) R0 <= r)
};

MatrixCertificate certify_matrices(const AndpModel& model);
// SEDS (xdot = sum_k h_k(x) A_k (x - x*)) is of the same form with the systems -A_k and R = I: every
// A_k + A_k^T negative definite makes V = |x - x*|^2 decrease at rate >= 2 mu, mu = min_k
// lambda_min(-(A_k + A_k^T)) / 2, with the same Euler bound and guaranteed time.
MatrixCertificate certify_matrices(const SedsModel& model);
// LPV-DS (xdot = sum_k gamma_k(x) A_k (x - x*), A_k^T P + P A_k negative definite): in y = R (x - x*),
// P = R^T R (R the upper Cholesky factor), the systems are S_k = -R A_k R^-1 with S_k + S_k^T =
// -R^-T (A_k^T P + P A_k) R^-1 positive definite: the ANDP's proof in the metric R.
MatrixCertificate certify_matrices(const LpvdsModel& model);

// ln(metric_condition * farthest_start / radius) / mu, 0 when the right side is not positive; +inf when
// mu <= 0 (no guarantee).
double guaranteed_time(double mu, double metric_condition, double farthest_start, double radius);

nlohmann::json to_json(const MatrixCertificate& c);
std::string to_text(const MatrixCertificate& c);

}  // namespace andp
