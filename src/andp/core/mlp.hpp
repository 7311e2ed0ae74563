#pragma once
// Multi-layer perceptron on Eigen: fixed input normalisation (optionally squashed radially), hidden layers
// with one activation, linear output. Parameters are a flat vector: for each layer, W (out x in,
// column-major) then b (out).
#include <string>
#include <vector>

#include "andp/core/weight_network.hpp"
#include "common/config_json.hpp"

namespace andp {

enum class Activation { kRelu, kTanh, kElu, kSoftplus };
ANDP_ENUM_JSON(Activation, {Activation::kRelu, "relu"}, {Activation::kTanh, "tanh"},
               {Activation::kElu, "elu"}, {Activation::kSoftplus, "softplus"})
Activation activation_from_string(const std::string& name);  // "relu", "tanh", "elu", "softplus"
std::string to_string(Activation a);

struct MlpConfig {
  std::vector<int> layers = {2, 64, 64, 8};  // input, hidden..., output
  Activation activation = Activation::kRelu;
  // Radial squash of the normalised input z: z -> rho tanh(|z| / rho) z / |z| (0 = off). Inputs far from
  // the data (|z| >> rho, in standard deviations) then map next to the sphere of radius rho, so the network's
  // output far away is what it learned at the data's edge instead of a linear extrapolation of its logits.
  double input_radius = 0.0;
};
ANDP_CONFIG_JSON(MlpConfig, layers, activation, input_radius)

struct MlpWorkspace;  // defined in mlp.cpp

class Mlp final : public WeightNetwork {
 public:
  explicit Mlp(const MlpConfig& cfg);
  // Fixed affine map applied to the input before the first layer: z = (in - shift) .* scale.
  void set_input_normalization(const Vec& shift, const Vec& scale);
  // Sets shift = mean, scale = 1/std (std floored at 1e-8 relative to the largest) from data columns.
  void fit_input_normalization(const ConstMatRef& data);

  std::string kind() const override { return "mlp"; }
  int input_dim() const override { return cfg_.layers.front(); }
  int output_dim() const override { return cfg_.layers.back(); }
  int num_params() const override { return num_params_; }
  void init_params(double* params, std::mt19937_64& rng) const override;
  void decay_mask(double* mask) const override;
  using WeightNetwork::make_workspace;
  std::unique_ptr<NetworkWorkspace> make_workspace(int max_batch, Precision precision) const override;
  void forward(const double* params, const ConstMatRef& in, NetworkWorkspace& ws, MatRef out) const override;
  void backward(const double* params, const ConstMatRef& grad_out, NetworkWorkspace& ws, double* grad,
                MatRef* grad_in = nullptr) const override;
  nlohmann::json to_json() const override;
  std::unique_ptr<WeightNetwork> clone() const override { return std::make_unique<Mlp>(*this); }
  static Mlp from_json(const nlohmann::json& j);

  const MlpConfig& config() const { return cfg_; }
  const Vec& input_shift() const { return shift_; }
  const Vec& input_scale() const { return scale_; }

 private:
  // The passes in arithmetic S (double or float); params in S, everything at the interface in double.
  template <class S>
  void forward_in(const S* params, const ConstMatRef& in, MlpWorkspace& ws, MatRef out) const;
  template <class S>
  void backward_in(const S* params, const ConstMatRef& grad_out, MlpWorkspace& ws, double* grad,
                   Eigen::Ref<MatS<S>>* grad_in) const;
  MlpConfig cfg_;
  Vec shift_, scale_;
  std::vector<int> weight_offset_, bias_offset_;
  int num_params_ = 0;
};

}  // namespace andp
