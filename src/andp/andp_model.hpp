#pragma once
// The Autonomous Neural Dynamic Policy:
//   xdot_c = sum_i w_i(z) A_i (x*_c - x_c),   w = softmax(Psi(z)),
// where z is the network input (the full state x, or an image plus x_c) and every A_i + A_i^T >= 2 eps I by
// construction (StableMatrices). Since sum_i w_i A_i is a convex combination, V = |x_c - x*_c|^2 strictly
// decreases along the continuous-time flow for any network output: that is the guarantee.
//
// The model is a const description plus a flat parameter vector; AndpWorkspace is the preallocated scratch
// memory of one caller (pinocchio's Model/Data split), so evaluation never allocates after set-up.
#include <memory>
#include <vector>

#include "andp/objective.hpp"
#include "andp/stable_matrices.hpp"
#include "andp/weight_network.hpp"

namespace andp {

struct AndpConfig {
  int state_dim = 2;       // dimension of the full state x = [x_c, x_nc]
  int controlled_dim = 2;  // d_c
  int num_systems = 8;     // N
  double eps = 1e-2;       // floor of the symmetric part [1/s]; set from the data's rate scale by the trainer
};

class AndpModel;

// Scratch memory for one caller and a maximum batch size.
struct AndpWorkspace {
  AndpWorkspace(const AndpModel& model, int max_batch);
  int capacity;
  std::unique_ptr<NetworkWorkspace> net;
  Mat net_in;     // network input for state-based evaluation (input_dim x cap)
  Mat logits;     // N x cap
  Mat weights;    // N x cap (softmax)
  Mat error;      // d_c x cap, x* - x_c
  std::vector<Mat> u;  // N of d_c x cap: A_i (x* - x_c)
  Mat velocity;   // d_c x cap
  Mat grad_logits, grad_weights;  // N x cap
  Mat a_all;      // d_c x (d_c N): A_i built from explicit parameters (training path)
  Mat grad_a;     // d_c x (d_c N)
  int batch = 0;
};

class AndpModel {
 public:
  AndpModel(const AndpConfig& cfg, std::unique_ptr<WeightNetwork> network, const Vec& attractor);
  AndpModel(const AndpModel& other);
  AndpModel& operator=(const AndpModel&) = delete;

  const AndpConfig& config() const { return cfg_; }
  const WeightNetwork& network() const { return *network_; }
  WeightNetwork& mutable_network() { return *network_; }
  const StableMatrices& matrices() const { return matrices_; }
  const Vec& attractor() const { return attractor_; }
  int num_params() const { return matrices_.num_params() + network_->num_params(); }
  int network_offset() const { return matrices_.num_params(); }

  const Vec& params() const { return params_; }
  void set_params(const Vec& params);  // also rebuilds the cached A_i
  // A_i as a d_c x (d_c N) block matrix [A_0 A_1 ...], consistent with params().
  const Mat& system_matrices() const { return a_all_; }
  Mat system_matrix(int i) const { return a_all_.middleCols(i * cfg_.controlled_dim, cfg_.controlled_dim); }

  // Sets eps = eps_fraction * rate and initial A_i ~ rate I (rate ~ median |v| / |x* - x| of the data),
  // random network weights.
  void initialize(double rate, double eps_fraction, std::mt19937_64& rng);

  // Batched forward with the model's own parameters: xc (d_c x n), net_in (input_dim x n) -> ws.velocity.
  void forward(const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const;
  // Training path: forward with explicit params (A_i rebuilt into ws.a_all), then backward, which takes
  // dL/dvelocity (d_c x n) of that forward and ADDS dL/dparams into grad.
  void forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in, AndpWorkspace& ws) const;
  void backward_train(const Vec& params, const ConstMatRef& grad_velocity, AndpWorkspace& ws, double* grad) const;

 private:
  void forward_core(const double* params, const Mat& a_all, const ConstMatRef& xc, const ConstMatRef& net_in,
                    AndpWorkspace& ws) const;
  AndpConfig cfg_;
  std::unique_ptr<WeightNetwork> network_;
  StableMatrices matrices_;
  Vec attractor_;
  Vec params_;
  Mat a_all_;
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

// Velocity regression of an ANDP. net_in is the network's input per sample (the state, or image + x_c).
class AndpObjective final : public RegressionObjective {
 public:
  AndpObjective(const AndpModel& model, const Mat& xc, const Mat& net_in, const Mat& target, const Vec& dim_weights);
  int num_params() const override { return model_.num_params(); }
  Vec decay_mask() const override;

 private:
  void forward_chunk(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in, MatRef pred) override;
  void backward_chunk(const Vec& params, const ConstMatRef& grad_pred, double* grad) override;
  const AndpModel& model_;
  AndpWorkspace ws_;
};

// Median over samples of |v| / |x* - x_c|: the rate [1/s] at which the demonstrations approach the attractor,
// used to initialise A_i and to scale eps. Samples within 1e-6 of the attractor's scale are skipped.
double estimate_convergence_rate(const ConstMatRef& xc, const ConstMatRef& xdot, const Vec& attractor);

}  // namespace andp
