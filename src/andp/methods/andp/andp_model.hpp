#pragma once
// The Autonomous Neural Dynamic Policy:
//   xdot_c = sum_i w_i(z) A_i (x*_c - x_c),   w = softmax(Psi(z)),
// where z is the network input (the full state x, or an image plus x_c) and every A_i + A_i^T >= 2 eps I by
// construction (StableMatrices). Since sum_i w_i A_i is a convex combination, V = |x_c - x*_c|^2 strictly
// decreases along the continuous-time flow for any network output: that is the guarantee.
//
// Optionally the systems act in learned coordinates y = R (x*_c - x_c), R lower triangular with a positive
// diagonal (invertible for every parameter value):
//   xdot_c = R^-1 sum_i w_i(z) A_i R (x*_c - x_c).
// Then V = |R (x_c - x*_c)|^2 = e^T P e with P = R^T R strictly decreases instead: the family of quadratic
// Lyapunov functions widens from P = I to any P (what LPV-DS calls P-QLF), which lets the policy follow
// demonstrations whose Euclidean distance to the target grows for a while. Every A_i + A_i^T >= 2 eps I
// still holds by construction; the guarantee reads |x_c(t) - x*| <= cond(R) exp(-mu t) |x_c(0) - x*|.
//
// The model is a const description plus a flat parameter vector; AndpWorkspace is the preallocated scratch
// memory of one caller (pinocchio's Model/Data split), so evaluation never allocates after set-up.
#include <memory>
#include <vector>

#include "andp/core/stable_matrices.hpp"
#include "andp/core/weight_network.hpp"
#include "andp/methods/model.hpp"
#include "common/config_json.hpp"

namespace andp {

struct AndpConfig {
  int state_dim = 2;       // dimension of the full state x = [x_c, x_nc]
  int controlled_dim = 2;  // d_c
  int num_systems = 8;     // N
  double eps = 1e-2;       // floor of the symmetric part [1/s]; set from the data's rate scale by the trainer
  bool learned_metric = false;  // learn the Lyapunov metric R (P = R^T R); false: R = I, V = |x_c - x*|^2
};
ANDP_CONFIG_JSON(AndpConfig, state_dim, controlled_dim, num_systems, eps, learned_metric)

// The Lyapunov metric's factor R: d_c (d_c + 1) / 2 parameters, the lower triangle row by row, diagonal
// entries softplus(p) + kMetricDiagonalFloor so that R is invertible for any parameter value.
inline constexpr double kMetricDiagonalFloor = 1e-3;
int metric_num_params(int dim);
void build_metric(const double* params, int dim, MatRef r);
// Chain rule: given dL/dR (dim x dim, only its lower triangle is used), ADDS dL/dparams into grad.
void metric_backward(const double* params, int dim, const ConstMatRef& grad_r, double* grad);

class AndpModel;

// Scratch memory for one caller and a maximum batch size.
struct AndpWorkspace final : TrainWorkspace {
  AndpWorkspace(const AndpModel& model, int max_batch, Precision precision = Precision::kFloat64);
  int capacity;
  std::unique_ptr<NetworkWorkspace> net;
  Mat net_in;                     // network input for state-based evaluation (input_dim x cap)
  Mat logits;                     // N x cap
  Mat weights;                    // N x cap (softmax)
  Mat error;                      // d_c x cap, x* - x_c
  std::vector<Mat> u;             // N of d_c x cap: A_i (x* - x_c)
  Mat velocity;                   // d_c x cap
  Mat grad_logits, grad_weights;  // N x cap
  Mat a_all;                      // d_c x (d_c N): A_i built from explicit parameters (training path)
  Mat grad_a;                     // d_c x (d_c N)
  // Learned metric only: R and R^-1 of the training path, y = R e, the mixed velocity in y, gradients.
  Mat metric, metric_inv, y, velocity_y, grad_y, grad_metric;
  Mat grad_e_y;  // d_c x cap: dL/dy (learned metric) or dL/de (input gradients)
  int batch = 0;
};

class AndpModel final : public Model, public RegressionModel {
 public:
  AndpModel(const AndpConfig& cfg, std::unique_ptr<WeightNetwork> network, const Vec& attractor);
  AndpModel(const AndpModel& other);
  AndpModel& operator=(const AndpModel&) = delete;
  // Reads the fields write_fields() wrote; throws std::runtime_error naming the field.
  static std::shared_ptr<AndpModel> from_fields(const nlohmann::json& file, int state_dim,
                                                int controlled_dim);

  // Model
  std::string kind() const override { return "andp"; }
  int state_dim() const override { return cfg_.state_dim; }
  int controlled_dim() const override { return cfg_.controlled_dim; }
  const Vec& attractor() const override { return attractor_; }
  bool needs_image() const override { return network_->kind() == "cnn"; }
  std::unique_ptr<VelocityField> make_policy() const override;             // AndpStatePolicy
  std::unique_ptr<ImageVelocityField> make_image_policy() const override;  // AndpImagePolicy
  void write_fields(nlohmann::json& file) const override;

  const AndpConfig& config() const { return cfg_; }
  const WeightNetwork& network() const { return *network_; }
  WeightNetwork& mutable_network() { return *network_; }
  const StableMatrices& matrices() const { return matrices_; }
  int num_params() const override { return network_offset() + network_->num_params(); }
  // Parameter layout: [A_i (StableMatrices) | metric R (learned_metric only) | network].
  int metric_offset() const { return matrices_.num_params(); }
  int network_offset() const {
    return matrices_.num_params() + (cfg_.learned_metric ? metric_num_params(cfg_.controlled_dim) : 0);
  }
  // The Lyapunov metric's factor R (identity unless learned_metric), consistent with params().
  const Mat& metric() const { return metric_; }

  const Vec& params() const { return params_; }
  void set_params(const Vec& params);  // also rebuilds the cached A_i
  // A_i as a d_c x (d_c N) block matrix [A_0 A_1 ...], consistent with params().
  // These are the certified systems: they act on y = R (x* - x_c) (on x* - x_c itself when R = I).
  const Mat& system_matrices() const { return a_all_; }
  Mat system_matrix(int i) const { return a_all_.middleCols(i * cfg_.controlled_dim, cfg_.controlled_dim); }
  // The same system in the user's coordinates: R^-1 A_i R.
  Mat effective_system_matrix(int i) const { return metric_inv_ * system_matrix(i) * metric_; }

  // Sets eps = eps_fraction * rate and initial A_i ~ rate I (rate ~ median |v| / |x* - x| of the data),
  // random network weights.
  void initialize(double rate, double eps_fraction, std::mt19937_64& rng);

  // Batched forward with the model's own parameters: xc (d_c x n), net_in (input_dim x n) -> ws.velocity.
  void forward(const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const;
  // Training path: forward with explicit params (A_i rebuilt into ws.a_all), then backward, which takes
  // dL/dvelocity (d_c x n) of that forward and ADDS dL/dparams into grad. grad_xc (d_c x n) and grad_net_in
  // (input_dim x n), where given, receive dL/dxc and dL/dnet_in (written, not added).
  void forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                     AndpWorkspace& ws) const;
  void backward_train(const Vec& params, const ConstMatRef& grad_velocity, AndpWorkspace& ws, double* grad,
                      MatRef* grad_xc = nullptr, MatRef* grad_net_in = nullptr) const;

  // RegressionModel (ws: an AndpWorkspace). No weight decay on the A_i: shrinking them slows convergence.
  Vec decay_mask() const override;
  std::unique_ptr<TrainWorkspace> make_train_workspace(int max_batch, Precision precision) const override;
  void forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in, TrainWorkspace& ws,
                     MatRef pred) const override;
  void backward_train(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                      double* grad) const override;
  bool has_input_gradient() const override { return true; }
  void backward_train_inputs(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                             double* grad, MatRef grad_xc, MatRef grad_net_in) const override;

 private:
  void forward_core(const double* params, const Mat& a_all, const Mat& metric, const Mat& metric_inv,
                    const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const;
  void rebuild_cache();
  AndpConfig cfg_;
  std::unique_ptr<WeightNetwork> network_;
  StableMatrices matrices_;
  Vec attractor_;
  Vec params_;
  Mat a_all_;
  Mat metric_, metric_inv_;
};

// An ANDP on the state: the network sees the full state x. The control-loop entry point.
class AndpStatePolicy final : public VelocityField {
 public:
  explicit AndpStatePolicy(std::shared_ptr<const AndpModel> model);
  int state_dim() const override { return model_->config().state_dim; }
  int controlled_dim() const override { return model_->config().controlled_dim; }
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }
  // The mixing weights of the last evaluate() (N), for inspection and tests.
  Vec last_weights() const { return ws_.weights.col(0); }

 private:
  std::shared_ptr<const AndpModel> model_;
  AndpWorkspace ws_;
};

// Median over samples of |v| / |x* - x_c|: the rate [1/s] at which the demonstrations approach the attractor,
// used to initialise A_i and to scale eps. Samples within 1e-6 of the attractor's scale are skipped.
double estimate_convergence_rate(const ConstMatRef& xc, const ConstMatRef& xdot, const Vec& attractor);

}  // namespace andp
