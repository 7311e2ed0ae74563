#include "andp/core/mlp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "andp/core/gemm_blocking.hpp"
#include "andp/core/limits.hpp"
#include "common/eigen_json.hpp"
#include "common/json_file.hpp"

namespace andp {
namespace {

// The cached activations of one arithmetic.
template <class S>
struct MlpBuffers {
  MatS<S> input;               // normalised (and squashed) input, in x cap
  MatS<S> unsquashed;          // normalised input before the radial squash (input_radius > 0 only)
  std::vector<MatS<S>> pre;    // pre-activations per layer
  std::vector<MatS<S>> post;   // activations per hidden layer (post[l] = act(pre[l]))
  std::vector<MatS<S>> delta;  // backward scratch per layer
};

// Activations applied in place on a block; derivative expressed from pre-activation z.
template <class S, class In, class Out>
void activate(Activation a, const In& z, Out&& out) {
  switch (a) {
    case Activation::kRelu:
      out = z.cwiseMax(S(0));
      break;
    case Activation::kTanh:
      out = z.array().tanh().matrix();
      break;
    case Activation::kElu:
      out = (z.array() > S(0)).select(z.array(), z.array().exp() - S(1)).matrix();
      break;
    case Activation::kSoftplus:  // numerically stable log(1 + e^z)
      out = (z.array().max(S(0)) + (-z.array().abs()).exp().log1p()).matrix();
      break;
  }
}

// delta .*= act'(z)
template <class S, class In, class Out>
void activation_backward(Activation a, const In& z, Out&& delta) {
  switch (a) {
    case Activation::kRelu:
      delta.array() *= (z.array() > S(0)).template cast<S>();
      break;
    case Activation::kTanh:
      delta.array() *= S(1) - z.array().tanh().square();
      break;
    case Activation::kElu:
      delta.array() *= (z.array() > S(0)).select(S(1), z.array().exp());
      break;
    case Activation::kSoftplus:
      delta.array() *= S(1) / (S(1) + (-z.array()).exp());
      break;
  }
}

template <class S>
void resize_buffers(const MlpConfig& cfg, int max_batch, MlpBuffers<S>& b) {
  b.input.resize(cfg.layers.front(), max_batch);
  if (cfg.input_radius > 0) b.unsquashed.resize(cfg.layers.front(), max_batch);
  for (size_t l = 0; l + 1 < cfg.layers.size(); ++l) {
    b.pre.emplace_back(cfg.layers[l + 1], max_batch);
    b.post.emplace_back(cfg.layers[l + 1], max_batch);
    b.delta.emplace_back(cfg.layers[l + 1], max_batch);
  }
}

}  // namespace

struct MlpWorkspace final : PrecisionWorkspace<MlpBuffers> {
  // kFloat32 only: the parameters of the last forward rounded to float, one layer's weight gradient, and
  // dL/d(normalised input).
  VecS<float> params32, grad32;
  MatS<float> grad_in32;
};

// The names are the ones ANDP_ENUM_JSON declares in mlp.hpp: one list for files, configs and the CLI.
Activation activation_from_string(const std::string& name) {
  try {
    return enum_from_name<Activation>(nlohmann::json(name));
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("unknown activation '" + name + "' (expected relu, tanh, elu or softplus)");
  }
}

std::string to_string(Activation a) { return enum_name(a); }

Mlp::Mlp(const MlpConfig& cfg) : cfg_(cfg) {
  if (cfg_.layers.size() < 2)
    throw std::invalid_argument("mlp: layers needs at least input and output sizes");
  if (cfg_.layers.size() > static_cast<size_t>(kMaxLayers) + 1)
    throw std::invalid_argument("mlp: " + std::to_string(cfg_.layers.size() - 1) +
                                " layers, above the limit of " + std::to_string(kMaxLayers));
  std::int64_t params = 0;  // checked before the int offsets below are formed
  for (size_t l = 0; l < cfg_.layers.size(); ++l) {
    const int n = cfg_.layers[l];
    if (n <= 0) throw std::invalid_argument("mlp: every layer size must be positive");
    check_size_limit(n, kMaxLayerWidth, "mlp: layer " + std::to_string(l) + " size");
    if (l > 0) params += checked_product(n, cfg_.layers[l - 1] + 1, kMaxParams, "mlp: parameter count");
    if (params > kMaxParams)
      throw std::invalid_argument("mlp: parameter count is above " + std::to_string(kMaxParams));
  }
  if (!(cfg_.input_radius >= 0) || !std::isfinite(cfg_.input_radius))
    throw std::invalid_argument("mlp: input_radius must be >= 0 (0 = no squash)");
  shift_ = Vec::Zero(input_dim());
  scale_ = Vec::Ones(input_dim());
  for (size_t l = 1; l < cfg_.layers.size(); ++l) {
    weight_offset_.push_back(num_params_);
    num_params_ += cfg_.layers[l] * cfg_.layers[l - 1];
    bias_offset_.push_back(num_params_);
    num_params_ += cfg_.layers[l];
  }
}

void Mlp::set_input_normalization(const Vec& shift, const Vec& scale) {
  if (shift.size() != input_dim() || scale.size() != input_dim())
    throw std::invalid_argument("mlp: normalisation size does not match the input dimension");
  if (!shift.allFinite() || !scale.allFinite() || (scale.array() <= 0).any())
    throw std::invalid_argument("mlp: normalisation must be finite with positive scales");
  shift_ = shift;
  scale_ = scale;
}

void Mlp::fit_input_normalization(const ConstMatRef& data) {
  if (data.rows() != input_dim() || data.cols() < 1)
    throw std::invalid_argument("mlp: normalisation data must have input_dim rows and at least one column");
  const Vec mean = data.rowwise().mean();
  Vec stddev = ((data.colwise() - mean).array().square().rowwise().mean()).sqrt().matrix();
  const double floor = std::max(1e-12, 1e-8 * stddev.maxCoeff());
  stddev = stddev.cwiseMax(floor);
  set_input_normalization(mean, stddev.cwiseInverse());
}

void Mlp::init_params(double* params, std::mt19937_64& rng) const {
  // He (ReLU-family) or Glorot (tanh) uniform initialisation; zero biases.
  for (size_t l = 1; l < cfg_.layers.size(); ++l) {
    const int in = cfg_.layers[l - 1], out = cfg_.layers[l];
    const double gain =
        (cfg_.activation == Activation::kTanh) ? std::sqrt(6.0 / (in + out)) : std::sqrt(6.0 / in);
    std::uniform_real_distribution<double> u(-gain, gain);
    double* w = params + weight_offset_[l - 1];
    for (int k = 0; k < in * out; ++k) w[k] = u(rng);
    double* b = params + bias_offset_[l - 1];
    for (int k = 0; k < out; ++k) b[k] = 0.0;
  }
}

void Mlp::decay_mask(double* mask) const {
  for (size_t l = 1; l < cfg_.layers.size(); ++l) {
    const int in = cfg_.layers[l - 1], out = cfg_.layers[l];
    for (int k = 0; k < in * out; ++k) mask[weight_offset_[l - 1] + k] = 1.0;
    for (int k = 0; k < out; ++k) mask[bias_offset_[l - 1] + k] = 0.0;
  }
}

std::unique_ptr<NetworkWorkspace> Mlp::make_workspace(int max_batch, Precision precision) const {
  if (max_batch < 1) throw std::invalid_argument("mlp: workspace batch must be >= 1");
  fix_gemm_blocking();  // the same summation order on every CPU
  auto ws = std::make_unique<MlpWorkspace>();
  ws->capacity = max_batch;
  ws->precision = precision;
  if (precision == Precision::kFloat32) {
    resize_buffers(cfg_, max_batch, ws->f32);
    ws->params32.resize(num_params_);
    int largest = 0;
    for (size_t l = 1; l < cfg_.layers.size(); ++l)
      largest = std::max(largest, cfg_.layers[l] * cfg_.layers[l - 1]);
    ws->grad32.resize(largest);
    ws->grad_in32.resize(input_dim(), max_batch);
  } else {
    resize_buffers(cfg_, max_batch, ws->f64);
  }
  return ws;
}

template <class S>
void Mlp::forward_in(const S* params, const ConstMatRef& in, MlpWorkspace& ws, MatRef out) const {
  MlpBuffers<S>& b = ws.buffers<S>();
  const int n = static_cast<int>(in.cols());
  b.input.leftCols(n) = ((in.colwise() - shift_).array().colwise() * scale_.array()).template cast<S>();
  if (cfg_.input_radius > 0) {
    b.unsquashed.leftCols(n) = b.input.leftCols(n);
    const S rho = static_cast<S>(cfg_.input_radius);
    for (int s = 0; s < n; ++s) {
      const S r = b.input.col(s).norm();
      if (r > S(1e-12) * rho) b.input.col(s) *= rho * std::tanh(r / rho) / r;
    }
  }
  const size_t n_layers = cfg_.layers.size() - 1;
  for (size_t l = 0; l < n_layers; ++l) {
    const int rows = cfg_.layers[l + 1], cols = cfg_.layers[l];
    Eigen::Map<const MatS<S>> w(params + weight_offset_[l], rows, cols);
    Eigen::Map<const VecS<S>> bias(params + bias_offset_[l], rows);
    auto z = b.pre[l].leftCols(n);
    if (l == 0)
      z.noalias() = w * b.input.leftCols(n);
    else
      z.noalias() = w * b.post[l - 1].leftCols(n);
    z.colwise() += bias;
    if (l + 1 < n_layers) activate<S>(cfg_.activation, z, b.post[l].leftCols(n));
  }
  out = b.pre[n_layers - 1].leftCols(n).template cast<double>();
}

void Mlp::forward(const double* params, const ConstMatRef& in, NetworkWorkspace& base_ws, MatRef out) const {
  auto& ws = static_cast<MlpWorkspace&>(base_ws);
  const int n = static_cast<int>(in.cols());
  if (in.rows() != input_dim() || n > ws.capacity || out.rows() != output_dim() || out.cols() != n)
    throw std::invalid_argument("mlp: forward dimensions do not match");
  ws.batch = n;
  if (ws.precision == Precision::kFloat32) {
    ws.params32 = Eigen::Map<const Vec>(params, num_params_).cast<float>();
    forward_in(ws.params32.data(), in, ws, out);
  } else {
    forward_in(params, in, ws, out);
  }
}

template <class S>
void Mlp::backward_in(const S* params, const ConstMatRef& grad_out, MlpWorkspace& ws, double* grad,
                      Eigen::Ref<MatS<S>>* grad_in) const {
  MlpBuffers<S>& b = ws.buffers<S>();
  const int n = ws.batch;
  const int n_layers = static_cast<int>(cfg_.layers.size()) - 1;
  b.delta[n_layers - 1].leftCols(n) = grad_out.template cast<S>();
  for (int l = n_layers - 1; l >= 0; --l) {
    const int rows = cfg_.layers[l + 1], cols = cfg_.layers[l];
    Eigen::Map<const MatS<S>> w(params + weight_offset_[l], rows, cols);
    Eigen::Map<Mat> gw(grad + weight_offset_[l], rows, cols);
    Eigen::Map<Vec> gb(grad + bias_offset_[l], rows);
    auto delta = b.delta[l].leftCols(n);
    const auto layer_in = l == 0 ? b.input.leftCols(n) : b.post[l - 1].leftCols(n);
    if constexpr (std::is_same_v<S, float>) {
      // The layer's gradient in float, then added to the double one: the products keep float's speed.
      Eigen::Map<MatS<float>> gw32(ws.grad32.data(), rows, cols);
      gw32.noalias() = delta * layer_in.transpose();
      gw += gw32.cast<double>();
      gb += delta.rowwise().sum().template cast<double>();
    } else {
      gw.noalias() += delta * layer_in.transpose();
      gb += delta.rowwise().sum();
    }
    if (l > 0) {
      auto prev = b.delta[l - 1].leftCols(n);
      prev.noalias() = w.transpose() * delta;
      activation_backward<S>(cfg_.activation, b.pre[l - 1].leftCols(n), prev);
    } else if (grad_in) {
      auto& gin = *grad_in;
      gin.noalias() = w.transpose() * delta;
      if (cfg_.input_radius > 0) {
        // Jacobian of z -> s(r) z, r = |z|, s = rho tanh(r / rho) / r: s I + (s'(r) / r) z z^T (symmetric).
        const S rho = static_cast<S>(cfg_.input_radius);
        for (int s = 0; s < n; ++s) {
          const auto z = b.unsquashed.col(s);
          const S r = z.norm();
          if (!(r > S(1e-12) * rho)) continue;  // s -> 1, s' -> 0 at the origin
          const S th = std::tanh(r / rho), scale = rho * th / r;
          const S ds_over_r = ((1 - th * th) * r - rho * th) / (r * r * r);
          const S zg = z.dot(gin.col(s));
          gin.col(s) = scale * gin.col(s) + ds_over_r * zg * z;
        }
      }
    }
  }
}

void Mlp::backward(const double* params, const ConstMatRef& grad_out, NetworkWorkspace& base_ws, double* grad,
                   MatRef* grad_in) const {
  auto& ws = static_cast<MlpWorkspace&>(base_ws);
  const int n = ws.batch;
  if (grad_out.rows() != output_dim() || grad_out.cols() != n)
    throw std::invalid_argument("mlp: backward dimensions do not match the last forward");
  if (ws.precision == Precision::kFloat32) {
    Eigen::Ref<MatS<float>> gin(ws.grad_in32.leftCols(n));
    backward_in(ws.params32.data(), grad_out, ws, grad, grad_in ? &gin : nullptr);
    if (grad_in) *grad_in = gin.cast<double>();
  } else {
    backward_in(params, grad_out, ws, grad, grad_in);
  }
  if (grad_in) grad_in->array().colwise() *= scale_.array();
}

nlohmann::json Mlp::to_json() const {
  return {{"kind", "mlp"},
          {"layers", cfg_.layers},
          {"activation", to_string(cfg_.activation)},
          {"input_radius", cfg_.input_radius},
          {"input_shift", nlohmann::json(shift_)},
          {"input_scale", nlohmann::json(scale_)}};
}

Mlp Mlp::from_json(const nlohmann::json& j) {
  MlpConfig cfg;
  const auto& layers = j.at("layers");
  if (!layers.is_array() || layers.size() > static_cast<size_t>(kMaxLayers) + 1)
    throw std::runtime_error("mlp: field 'layers' must be an array of at most " +
                             std::to_string(kMaxLayers + 1) + " sizes");
  cfg.layers.clear();
  for (size_t l = 0; l < layers.size(); ++l)
    cfg.layers.push_back(static_cast<int>(
        read_json_integer(layers[l], "layers[" + std::to_string(l) + "]", 1, kMaxLayerWidth)));
  cfg.activation = activation_from_string(j.at("activation").get<std::string>());
  if (j.contains("input_radius"))
    cfg.input_radius = j.at("input_radius").get<double>();  // absent: 0 (older files)
  Mlp mlp(cfg);
  mlp.set_input_normalization(json_vector(j.at("input_shift"), "input_shift"),
                              json_vector(j.at("input_scale"), "input_scale"));
  return mlp;
}

}  // namespace andp
