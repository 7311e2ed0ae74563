#pragma once
// The network Psi that decides the mix of linear systems: an MLP on the state here, a CNN on the hand-camera
// image later. One implementation of the forward pass serves training (batched) and control (batch of one);
// parameters live in a flat vector owned by the caller, so optimisers, save/load and gradient checks treat
// every network alike.
#include <memory>
#include <random>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "andp/core/types.hpp"
#include "common/config_json.hpp"

namespace andp {

// The arithmetic of a workspace's forward and backward passes. Parameters, inputs, outputs and gradients are
// double at the interface either way. kFloat32 rounds the parameters to float once per forward pass, runs
// the layers in float (twice the SIMD lanes, half the memory traffic) and adds its float gradient into the
// caller's double one: a training-time option (TrainerConfig::precision). kFloat64 is the reference that
// the gradient checks test against finite differences, and what policies evaluate with.
enum class Precision { kFloat64, kFloat32 };
ANDP_ENUM_JSON(Precision, {Precision::kFloat64, "float64"}, {Precision::kFloat32, "float32"})

// Matrices and vectors of a pass's arithmetic S (double or float).
template <class S>
using MatS = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using VecS = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// Per-network scratch memory (activations cached for backward), sized once for a maximum batch.
class NetworkWorkspace {
 public:
  virtual ~NetworkWorkspace() = default;
  virtual int max_batch() const = 0;
};

// What a network's workspace holds in either arithmetic: Buffers<double> and Buffers<float> (only the one
// of `precision` sized), and the batch of the last forward.
template <template <class> class Buffers>
struct PrecisionWorkspace : NetworkWorkspace {
  int capacity = 0;
  int batch = 0;
  Precision precision = Precision::kFloat64;
  Buffers<double> f64;
  Buffers<float> f32;
  int max_batch() const override { return capacity; }
  template <class S>
  Buffers<S>& buffers() {
    if constexpr (std::is_same_v<S, float>)
      return f32;
    else
      return f64;
  }
};

class WeightNetwork {
 public:
  virtual ~WeightNetwork() = default;
  virtual std::string kind() const = 0;  // "mlp", "cnn": the tag in model files
  virtual int input_dim() const = 0;
  virtual int output_dim() const = 0;
  virtual int num_params() const = 0;
  virtual void init_params(double* params, std::mt19937_64& rng) const = 0;
  // 1 for parameters that weight decay should shrink (weights), 0 for biases.
  virtual void decay_mask(double* mask) const = 0;
  virtual std::unique_ptr<NetworkWorkspace> make_workspace(int max_batch, Precision precision) const = 0;
  std::unique_ptr<NetworkWorkspace> make_workspace(int max_batch) const {
    return make_workspace(max_batch, Precision::kFloat64);
  }
  // in: input_dim x n (n <= ws.max_batch()), out: output_dim x n. Caches what backward needs in ws.
  // Must not allocate for n == 1 once ws exists.
  virtual void forward(const double* params, const ConstMatRef& in, NetworkWorkspace& ws,
                       MatRef out) const = 0;
  // Given dL/dout of the last forward, ADDS dL/dparams into grad. If grad_in is non-null, writes dL/din.
  // `params` must be those of the last forward (a kFloat32 workspace reuses their rounded copy).
  virtual void backward(const double* params, const ConstMatRef& grad_out, NetworkWorkspace& ws, double* grad,
                        MatRef* grad_in = nullptr) const = 0;
  virtual nlohmann::json to_json()
      const = 0;  // architecture + fixed (non-trained) data such as normalisation
  virtual std::unique_ptr<WeightNetwork> clone() const = 0;
};

// Rebuilds a network from its to_json() description; throws std::runtime_error naming the field on bad input.
std::unique_ptr<WeightNetwork> weight_network_from_json(const nlohmann::json& j);

}  // namespace andp
