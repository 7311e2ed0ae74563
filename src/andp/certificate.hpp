#pragma once
// Stability certificate of a trained ANDP, and an empirical stability check that works for any policy.
//
// Analytic part: with mu = min_i lambda_min(A_i + A_i^T) / 2 and sigma = max_i |A_i|_2, every convex
// combination M = sum_i w_i A_i satisfies e^T M e >= mu |e|^2 and |M e| <= sigma |e|. Hence
//   - continuous time: dV/dt = -2 e^T M e <= -2 mu V < 0 (V = |x_c - x*|^2), and
//   - Euler with step h: |e_{k+1}|^2 <= (1 - 2 h mu + h^2 sigma^2) |e_k|^2 < |e_k|^2 for 0 < h < 2 mu /
//   sigma^2,
//     the step bound below; h = mu / sigma^2 contracts fastest.
// Empirical part: rollouts from many random starts in a box around the data (3x its extent by default),
// checking that V never increases and that every rollout ends within a radius of the attractor.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/andp_model.hpp"
#include "andp/rollout.hpp"

namespace andp {

struct MatrixCertificate {
  std::vector<double> lambda_min_sym;  // lambda_min(A_i + A_i^T) per system (> 0 required)
  std::vector<double> spectral_norm;   // |A_i|_2 per system
  double mu = 0, sigma = 0;
  double euler_step_bound = 0;  // 2 mu / sigma^2 [s]
  bool positive_definite = false;
};

MatrixCertificate certify_matrices(const AndpModel& model);

struct StabilityCheckConfig {
  int starts = 1000;       // random initial states
  double box_scale = 3.0;  // the box is the data's bounding box scaled by this about its centre
  double horizon =
      0;          // simulated seconds per rollout; 0 = 20 / (mean rate of the systems), or 10 / rate_hint
  double dt = 0;  // Euler step; 0 = half the certified bound if max_steps allow (ANDP), else 0.01 s
  double converge_fraction = 0.01;  // converged if |x_c - x*| < converge_fraction * data extent at the end
  int max_steps = 5000;
  // RK4 follows the continuous flow, so monotonicity of V tests the continuous-time guarantee at any dt;
  // certify() switches to Euler when dt is inside the certified Euler bound (then it tests that bound).
  Integrator integrator = Integrator::kRk4;
  uint64_t seed = 1;
};

struct StabilityCheck {
  int starts = 0, converged = 0, monotone = 0, diverged = 0;
  double worst_final_distance = 0;  // over all starts
  double worst_v_increase = 0;      // max over starts and steps of (V_{k+1} - V_k) / V_0; <= 0 is monotone
  double radius = 0, dt = 0, horizon = 0;
  bool step_within_bound = false;  // dt below the certified Euler bound (ANDP only)
  double seconds = 0;
};

// Rollouts of any policy from random starts in box_scale x the bounding box of `data` (a d x M matrix of
// states; x_nc entries are sampled in the same box). `attractor` is the x_c target.
StabilityCheck check_stability(VelocityField& field, const Mat& data, const Vec& attractor,
                               const StabilityCheckConfig& cfg, double rate_hint = 0);

struct Certificate {
  MatrixCertificate matrices;
  StabilityCheck empirical;
  bool passed = false;  // matrices positive definite and every rollout monotone and converged
};

Certificate certify(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The same with the rollouts run on `policy`, a field built on `model` -- for an image ANDP, the policy with
// one image fixed (FixedImageField): the matrix part holds for every image, the rollouts test one.
// Throws std::invalid_argument when the policy's controlled_dim differs from the model's.
Certificate certify(const AndpModel& model, VelocityField& policy, const Mat& data,
                    const StabilityCheckConfig& cfg);

nlohmann::json to_json(const MatrixCertificate& c);
nlohmann::json to_json(const StabilityCheck& c);
nlohmann::json to_json(const Certificate& c);
std::string to_text(const MatrixCertificate& c);
std::string to_text(const Certificate& c);
std::string to_text(const StabilityCheck& c);

}  // namespace andp
