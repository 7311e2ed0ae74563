#pragma once
// Discrete dynamical movement primitives (Ijspeert, Nakanishi, Hoffmann, Pastor & Schaal, "Dynamical
// Movement Primitives: Learning Attractor Models for Motor Behaviors", Neural Computation 25(2), 2013):
// the time-indexed baseline the ANDP paper argues against. Per dimension j,
//   tau zdot = alpha_z (beta_z (g - y) - z) + f_j(s),   tau ydot = z,   tau sdot = -alpha_s s,
//   f_j(s) = (sum_i psi_i(s) w_ij / sum_i psi_i(s)) s a_j,   psi_i(s) = exp(-h_i (s - c_i)^2),
// with a_j = g_j - y0_j (the paper's amplitude scaling, scale_by_amplitude) or a_j = 1 (the default, as
// dfki-ric/movement_primitives does; chosen by cross-validation on LASA). The phase s runs from 1 to
// exp(-alpha_s) over the duration tau, so the forcing term fades and the critically damped spring
// (beta_z = alpha_z / 4) pulls y to g: every rollout converges to g, but as a function of time, not of
// where the state is.
//
// Fitting (DmpModel::fit), on several demonstrations at once: each demo j has its own duration tau_j, start
// y0_j and phase s_t = exp(-alpha_s (t - t0_j) / tau_j); the target f_t = tau_j^2 yddot - alpha_z (beta_z
// (g - y) - tau_j ydot) uses the demos' velocities and their time derivative (central differences). The
// weights are the paper's locally weighted regression over the samples of all demos,
//   w_ij = sum_t psi_i(s_t) xi_tj f_tj / sum_t psi_i(s_t) xi_tj^2,   xi_tj = s_t a_j,
// i.e. the one set of weights that best explains every demo. The DMP runs with the mean duration tau.
// Centres c_i = exp(-alpha_s i / (n - 1)) are equally spaced in time; each basis has fallen to 1/2 at the
// next centre (h_i = ln 2 / (c_{i+1} - c_i)^2, the last width repeats).
//
// As a policy (DmpSystem) the DMP is an autonomous system on the lifted state [y; z; s; y0]: y, z and s are
// integrated (its controlled part), y0 is held, as a rollout holds x_nc. A rollout from a demo state x0
// starts at [x0; 0; 1; x0] (at rest, phase 1): LiftedField. Units: y in the demos' units, t and tau in
// seconds, z = tau ydot in the demos' units.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/velocity_field.hpp"
#include "andp/methods/model.hpp"
#include "common/config_json.hpp"

namespace andp {

struct DmpConfig {
  int basis = 30;          // Gaussian basis functions per dimension
  double alpha_z = 25.0;   // the paper's spring gain
  double beta_z = 6.25;    // alpha_z / 4: critically damped
  double alpha_s = 4.605;  // phase decay: s(tau) = exp(-alpha_s) = 0.01
  // f scaled by g - y0 (the paper), or by 1 (dfki-ric/movement_primitives). Chosen by cross-validation inside
  // the LASA training demos, with the basis count (results/lasa/recipe_selection.md): unscaled, 30 bases.
  bool scale_by_amplitude = false;
};
ANDP_CONFIG_JSON(DmpConfig, basis, alpha_z, beta_z, alpha_s, scale_by_amplitude)

struct DmpResult {
  double seconds = 0;
  int demos = 0;
  double tau = 0;         // s, the mean demo duration the DMP runs with
  double forcing_r2 = 0;  // 1 - |f_target - f_fit|^2 / |f_target - mean|^2 over the training samples
};

class DmpModel final : public Model {
 public:
  struct Params {
    Vec goal;        // g, d
    double tau = 1;  // s
    double alpha_z = 25, beta_z = 6.25, alpha_s = 4.605;
    bool scale_by_amplitude = true;
    Vec centers, widths;  // n
    Mat weights;          // d x n
  };
  // Validates the sizes and values (finite, tau > 0, gains > 0, widths > 0, centres in (0, 1]). Throws
  // std::invalid_argument naming the field.
  explicit DmpModel(Params p);

  // x (d x M) positions and xdot (d x M) velocities of the demos, t (M) their sample times, demo_of_sample
  // (M) which demo each column is of (a demo's columns consecutive, times strictly increasing in it).
  // Throws std::invalid_argument for mismatched sizes, NaN/Inf, a demo of fewer than 3 samples or a bad
  // config.
  static DmpModel fit(const Mat& x, const Mat& xdot, const Vec& t, const std::vector<int>& demo_of_sample,
                      const Vec& attractor, const DmpConfig& cfg, DmpResult* result);

  const Params& params() const { return p_; }
  int dim() const { return static_cast<int>(p_.goal.size()); }

  // Model: a state model over the demos' coordinates; its policy is the lifted DmpSystem.
  std::string kind() const override { return "dmp"; }
  int state_dim() const override { return dim(); }
  int controlled_dim() const override { return dim(); }
  const Vec& attractor() const override { return p_.goal; }
  bool needs_image() const override { return false; }
  std::unique_ptr<VelocityField> make_policy() const override;             // DmpSystem
  std::unique_ptr<ImageVelocityField> make_image_policy() const override;  // throws
  void write_fields(nlohmann::json& file) const override;                  // {"dmp": to_json()}
  static std::shared_ptr<DmpModel> from_fields(const nlohmann::json& file, int state_dim, int controlled_dim);

  nlohmann::json to_json() const;
  // Throws std::runtime_error naming the field ("dmp json: weights: ...").
  static DmpModel from_json(const nlohmann::json& j);

 private:
  Params p_;
};

// The DMP as an autonomous system on [y; z; s; y0] (state_dim 3d + 1, controlled_dim 2d + 1). evaluate
// does not allocate.
class DmpSystem final : public LiftedField {
 public:
  explicit DmpSystem(std::shared_ptr<const DmpModel> model);
  int state_dim() const override { return 3 * d_ + 1; }
  int controlled_dim() const override { return 2 * d_ + 1; }
  int demo_dim() const override { return d_; }
  void lift(const ConstVecRef& x0, VecRef state) const override;  // [x0; 0; 1; x0]
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }  // g: the positions' target
  // f(s) for the start y0 (d entries), for tests.
  void forcing(double s, const ConstVecRef& y0, VecRef f);

 private:
  std::shared_ptr<const DmpModel> model_;
  int d_;
  Vec psi_;  // workspace: the basis activations
};

}  // namespace andp
