#pragma once
// The image weight network of the paper (LeNet-style): valid convolutions with ReLU and max-pooling, the
// flattened feature maps concatenated with x_c, then a fully connected ReLU head with a linear output.
// Paper size (64x64 grey, d_c = 3, N = 8):
//   conv 1->5 k5 (60x60), maxpool 2 (30x30) -> conv 5->10 k5 (26x26), maxpool 2 (13x13) -> 1690 features
//   -> [features, x_c] (1693) -> fc 512-256-128-64-N.
//
// Input column (one per sample): [H*W grey pixels, row-major, row 0 = top of the image; then d_c values of
// x_c]. Pixels may be raw 0-255 or already scaled: a fixed affine map (p - mean) / std with one scalar mean
// and std, fitted on training images, is applied first. x_c is normalised per dimension by the head's input
// normalisation (the Mlp's shift/scale on its last d_c inputs; the feature inputs keep shift 0, scale 1).
//
// Parameters (flat vector): for each conv layer l, the filters W_l as (C_in k k) x C_out column-major, i.e.
// filter of output channel o at [o * C_in k k], entries ordered (input channel, ky, kx) -- PyTorch's
// [out][in][ky][kx] layout -- then the bias b_l (C_out); then the head's parameters (Mlp layout).
// Feature maps are flattened channel-major (c, row, col), as torch.flatten of an NCHW tensor.
//
// Pooling is floor-mode with stride = window (trailing rows/columns dropped). ReLU is applied after pooling,
// which equals pooling after ReLU (max and ReLU commute) and halves the work.
//
// backward(): the x_c part of grad_in is exact; the pixel part is exact as well (one extra col2im per layer
// 1, computed only when grad_in is requested), in units of the raw input pixels.
#include <vector>

#include "andp/core/mlp.hpp"
#include "andp/core/weight_network.hpp"
#include "common/config_json.hpp"

namespace andp {

struct CnnConfig {
  int height = 64, width = 64;          // image size [pixels]
  std::vector<int> channels = {5, 10};  // output channels of each conv layer (the input has 1)
  int kernel = 5;                       // square kernel, valid convolution, stride 1
  int pool = 2;                         // max-pool window and stride
  int controlled_dim = 3;               // d_c, appended to the features
  std::vector<int> fc_hidden = {512, 256, 128, 64};
  int outputs = 8;  // N
};
ANDP_CONFIG_JSON(CnnConfig, height, width, channels, kernel, pool, controlled_dim, fc_hidden, outputs)

// A small network for tests and CI: 14x14 image, channels {2, 3}, kernel 3, pool 2, fc {8}
// (14 -> 12 -> 6 -> 4 -> 2: 12 features).
CnnConfig small_cnn_config(int controlled_dim = 2, int outputs = 4);

struct CnnWorkspace;  // defined in cnn.cpp

class Cnn final : public WeightNetwork {
 public:
  explicit Cnn(const CnnConfig& cfg);

  // Pixel map (p - mean) / std and per-dimension x_c map (x - mean) / std; std must be positive and finite.
  void set_normalization(double pixel_mean, double pixel_std, const Vec& xc_mean, const Vec& xc_std);
  // How x_c is scaled by fit_normalization. kPerDimension divides each coordinate by its own std; with
  // demos that barely move along one axis (the multi-task x: std ~5 mm) that turns millimetres of sensor
  // noise or start offset into whole standard deviations of network input. kIsotropic divides every
  // coordinate by the largest per-dimension std, which keeps the geometry (a 1 cm offset is the same input
  // change in every direction).
  enum class XcScaling { kPerDimension, kIsotropic };
  // Fits both maps on data columns laid out as the network input (input_dim x n, n >= 1): scalar mean/std
  // over all pixels of all images, per-dimension mean of x_c and the std chosen by `scaling`; a (near-)
  // constant quantity keeps std 1 (only centred).
  void fit_normalization(const ConstMatRef& data, XcScaling scaling = XcScaling::kPerDimension);

  std::string kind() const override { return "cnn"; }
  int input_dim() const override { return cfg_.height * cfg_.width + cfg_.controlled_dim; }
  int output_dim() const override { return cfg_.outputs; }
  int num_params() const override { return num_params_; }
  void init_params(double* params, std::mt19937_64& rng) const override;
  void decay_mask(double* mask) const override;
  using WeightNetwork::make_workspace;
  std::unique_ptr<NetworkWorkspace> make_workspace(int max_batch, Precision precision) const override;
  void forward(const double* params, const ConstMatRef& in, NetworkWorkspace& ws, MatRef out) const override;
  void backward(const double* params, const ConstMatRef& grad_out, NetworkWorkspace& ws, double* grad,
                MatRef* grad_in = nullptr) const override;
  nlohmann::json to_json() const override;
  std::unique_ptr<WeightNetwork> clone() const override { return std::make_unique<Cnn>(*this); }

  // The convolutional trunk alone: pixels (H*W x n, raw units as in the network input) -> flattened
  // features (num_features() x n), the head's first inputs. `ws` from make_workspace(); no allocation for
  // n == 1. With head(): forward(in) == head().forward([features(pixels); x_c]) -- what lets an image
  // policy run the trunk once per camera frame and only the head per control step.
  void features(const double* params, const ConstMatRef& pixels, NetworkWorkspace& ws, MatRef out) const;
  // Throws std::runtime_error naming the field on missing, mistyped or inconsistent data.
  static Cnn from_json(const nlohmann::json& j);

  const CnnConfig& config() const { return cfg_; }
  int num_features() const { return num_features_; }  // flattened conv output (1690 for the paper size)
  int head_offset() const { return head_offset_; }    // index of the head's first parameter
  const Mlp& head() const { return head_; }
  double pixel_mean() const { return pixel_mean_; }
  double pixel_std() const { return pixel_std_; }
  const Vec& xc_mean() const { return xc_mean_; }
  const Vec& xc_std() const { return xc_std_; }

  // Geometry of conv layer l (exposed for tests and documentation).
  struct ConvLayer {
    int in_ch, out_ch, in_h, in_w;   // input planes
    int conv_h, conv_w;              // valid-convolution output
    int out_h, out_w;                // after pooling
    int weight_offset, bias_offset;  // into the flat parameter vector
  };
  const std::vector<ConvLayer>& layers() const { return layers_; }

 private:
  // The trunk in arithmetic S (double or float): caches every layer's activations in ws.
  template <class S>
  void run_trunk(const S* params, const ConstMatRef& pixels, CnnWorkspace& ws) const;
  // run_trunk in the workspace's precision, the last layer's features into out (double).
  void run_trunk_any(const double* params, const ConstMatRef& pixels, CnnWorkspace& ws, MatRef out) const;
  // ADDS the conv layers' gradient (in S, indexed like params) from ws.grad_head; pixel gradient if asked.
  template <class S>
  void backward_trunk(const S* params, CnnWorkspace& ws, S* grad, MatRef* grad_in) const;
  CnnConfig cfg_;
  std::vector<ConvLayer> layers_;
  int num_features_ = 0;
  int head_offset_ = 0;
  int num_params_ = 0;
  double pixel_mean_ = 0.0, pixel_std_ = 1.0;
  Vec xc_mean_, xc_std_;  // kept as given so that to_json/from_json reproduce the head's scale bit for bit
  Mlp head_;
};

}  // namespace andp
