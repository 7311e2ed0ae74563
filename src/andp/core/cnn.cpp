#include "andp/core/cnn.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "andp/core/limits.hpp"
#include "common/eigen_json.hpp"
#include "common/json_file.hpp"

namespace andp {
namespace {

using IntMat = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using Packet = typename Eigen::internal::packet_traits<S>::type;
template <class S>
inline constexpr int kLanes = static_cast<int>(sizeof(Packet<S>) / sizeof(S));

// The trunk's cached activations and one-image scratch in one arithmetic.
template <class S>
struct TrunkBuffers {
  MatS<S> pixels;                    // normalised pixels, (H W) x cap
  std::vector<MatS<S>> act;          // per conv layer: pooled, ReLU'd output, (C oh ow) x cap
  VecS<S> cols, conv, dinput, dact;  // sized for the largest layer and viewed through Maps
};

// Rows of one GEMM chunk: Eigen packs a (rows x depth) block of the left operand into a buffer that lives on
// the stack below EIGEN_STACK_ALLOCATION_LIMIT (128 KiB) and on the heap above; chunking keeps the
// single-image forward free of heap allocations at no measurable cost.
template <class S>
int chunk_rows(int depth) {
  return std::max(8, (96 * 1024 / static_cast<int>(sizeof(S))) / std::max(1, depth) / 8 * 8);
}

// out = a * b (out P x C, a P x K, b K x C), in row chunks of a.
template <class S>
void gemm_chunked(const Eigen::Map<const MatS<S>>& a, const Eigen::Map<const MatS<S>>& b,
                  Eigen::Map<MatS<S>>& out) {
  const int rows = static_cast<int>(a.rows());
  const int step = chunk_rows<S>(static_cast<int>(a.cols()));
  for (int r0 = 0; r0 < rows; r0 += step) {
    const int m = std::min(step, rows - r0);
    out.middleRows(r0, m).noalias() = a.middleRows(r0, m) * b;
  }
}

// im2col of C planes (h x w, row-major) into a P x (C k k) matrix, P = oh ow positions (row-major), column
// (c, ky, kx): each column is oh runs of ow contiguous pixels.
template <class S>
void im2col(const S* in, int ch, int h, int w, int k, int oh, int ow, S* cols) {
  const int p = oh * ow;
  for (int c = 0; c < ch; ++c)
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx) {
        S* col = cols + static_cast<std::ptrdiff_t>((c * k + ky) * k + kx) * p;
        const S* src = in + c * h * w + ky * w + kx;
        for (int r = 0; r < oh; ++r) std::copy(src + r * w, src + r * w + ow, col + r * ow);
      }
}

// One output row segment of P SIMD packets of type Pk (P * lanes columns), its accumulators held in registers
// across all the taps: one load per multiply-add instead of a load and a store. Each output gets its bias,
// then the taps in (c, ky, kx) order as fused multiply-adds.
template <int P, class Pk, class S>
void conv_row_packets(const S* __restrict in, int ch, int h, int w, int k, int row, const S* wo, S bias,
                      S* __restrict dst) {
  using Eigen::internal::pmadd;
  constexpr int lanes = static_cast<int>(sizeof(Pk) / sizeof(S));
  Pk acc[P];
  for (int i = 0; i < P; ++i) acc[i] = Eigen::internal::pset1<Pk>(bias);
  for (int c = 0; c < ch; ++c)
    for (int ky = 0; ky < k; ++ky) {
      const S* src = in + (c * h + row + ky) * w;
      const S* wr = wo + (c * k + ky) * k;
      for (int kx = 0; kx < k; ++kx) {
        const Pk wv = Eigen::internal::pset1<Pk>(wr[kx]);
        for (int i = 0; i < P; ++i)
          acc[i] = pmadd(wv, Eigen::internal::ploadu<Pk>(src + kx + i * lanes), acc[i]);
      }
    }
  for (int i = 0; i < P; ++i) Eigen::internal::pstoreu(dst + i * lanes, acc[i]);
}

// The same sums for the row's last columns (fewer than one packet), with the same fused multiply-adds; the
// columns are interleaved so that their multiply-add chains overlap.
template <class S>
void conv_row_scalar(const S* in, int ch, int h, int w, int k, int row, const S* wo, S bias, int width,
                     S* dst) {
  constexpr int kMax = 16;  // >= the lanes of any packet
  S acc[kMax];
  for (int j = 0; j < width; ++j) acc[j] = bias;
  for (int c = 0; c < ch; ++c)
    for (int ky = 0; ky < k; ++ky) {
      const S* src = in + (c * h + row + ky) * w;
      const S* wr = wo + (c * k + ky) * k;
      for (int kx = 0; kx < k; ++kx)
        for (int j = 0; j < width; ++j) acc[j] = std::fma(wr[kx], src[kx + j], acc[j]);
    }
  std::copy(acc, acc + width, dst);
}

// Direct valid convolution of C planes into out_ch planes (conv output layout: plane o at out + o * oh ow),
// bias included. For one input channel this beats im2col + GEMM: the GEMM has only out_ch (5) columns, and
// im2col copies every pixel k^2 times.
template <class S>
void conv_direct(const S* __restrict in, int ch, int h, int w, int k, int oh, int ow,
                 const S* __restrict weights, const S* __restrict bias, int out_ch, S* __restrict out) {
  constexpr int kPackets = 4;  // 4 accumulators hide the multiply-add latency
  using Pk = Packet<S>;
  using Half = typename Eigen::internal::packet_traits<S>::half;
  constexpr int lanes = kLanes<S>;
  constexpr int half_lanes = static_cast<int>(sizeof(Half) / sizeof(S));
  static_assert(lanes <= 16, "conv_row_scalar holds up to 16 columns");
  const int kk = ch * k * k;
  for (int o = 0; o < out_ch; ++o) {
    S* plane = out + static_cast<std::ptrdiff_t>(o) * oh * ow;
    const S* wo = weights + o * kk;
    for (int r = 0; r < oh; ++r) {
      S* dst = plane + r * ow;
      int col = 0;
      for (; col + kPackets * lanes <= ow; col += kPackets * lanes)
        conv_row_packets<kPackets, Pk>(in + col, ch, h, w, k, r, wo, bias[o], dst + col);
      // The remaining whole packets in one segment: single-packet segments would wait on each multiply-add.
      const int rest = (ow - col) / lanes;
      if (rest == 3) conv_row_packets<3, Pk>(in + col, ch, h, w, k, r, wo, bias[o], dst + col);
      if (rest == 2) conv_row_packets<2, Pk>(in + col, ch, h, w, k, r, wo, bias[o], dst + col);
      if (rest == 1) conv_row_packets<1, Pk>(in + col, ch, h, w, k, r, wo, bias[o], dst + col);
      col += rest * lanes;
      if (half_lanes < lanes && col + half_lanes <= ow) {  // e.g. 4 floats of an 8-float AVX packet
        conv_row_packets<1, Half>(in + col, ch, h, w, k, r, wo, bias[o], dst + col);
        col += half_lanes;
      }
      conv_row_scalar(in + col, ch, h, w, k, r, wo, bias[o], ow - col, dst + col);
    }
  }
}

// Backward of one conv output with gradient g: gw += g * patch, and din[patch] += g * w (when din is set).
// K > 0 fixes the kernel width at compile time so that the short rows unroll; K = 0 is the generic case.
template <int K, class S>
void accumulate_patch(S g, const S* in, const S* w, int in_ch, int in_plane, int in_w, int k, S* gw, S* din) {
  const int kw = K > 0 ? K : k;
  for (int ci = 0; ci < in_ch; ++ci)
    for (int ky = 0; ky < kw; ++ky) {
      const int row = ci * in_plane + ky * in_w, tap = (ci * kw + ky) * kw;
      for (int kx = 0; kx < kw; ++kx) gw[tap + kx] += g * in[row + kx];
    }
  if (!din) return;
  for (int ci = 0; ci < in_ch; ++ci)
    for (int ky = 0; ky < kw; ++ky) {
      const int row = ci * in_plane + ky * in_w, tap = (ci * kw + ky) * kw;
      for (int kx = 0; kx < kw; ++kx) din[row + kx] += g * w[tap + kx];
    }
}

// Floor-mode max pooling (window = stride = pool) of the P x C conv output, then ReLU. arg gets the flat
// index into conv of each maximum (first one on ties).
template <class S>
void pool_relu(const S* conv, int ch, int ch_h, int ch_w, int pool, int oh, int ow, S* out, int* arg) {
  const int p = ch_h * ch_w;
  if (pool == 2) {  // the paper's window: the same comparisons, in the same order, without the inner loops
    for (int c = 0; c < ch; ++c) {
      const S* plane = conv + static_cast<std::ptrdiff_t>(c) * p;
      for (int pr = 0; pr < oh; ++pr) {
        const S* r0 = plane + 2 * pr * ch_w;
        const S* r1 = r0 + ch_w;
        S* o = out + (c * oh + pr) * ow;
        int* a = arg + (c * oh + pr) * ow;
        const int base = c * p + 2 * pr * ch_w;
        for (int pc = 0; pc < ow; ++pc) {
          S v = r0[2 * pc];
          int at = 0;
          if (r0[2 * pc + 1] > v) v = r0[2 * pc + 1], at = 1;
          if (r1[2 * pc] > v) v = r1[2 * pc], at = ch_w;
          if (r1[2 * pc + 1] > v) v = r1[2 * pc + 1], at = ch_w + 1;
          o[pc] = v > S(0) ? v : (v != v ? v : S(0));  // NaN passes through, as max and ReLU would
          a[pc] = base + 2 * pc + at;
        }
      }
    }
    return;
  }
  for (int c = 0; c < ch; ++c) {
    const S* plane = conv + static_cast<std::ptrdiff_t>(c) * p;
    for (int pr = 0; pr < oh; ++pr)
      for (int pc = 0; pc < ow; ++pc) {
        int best = (pr * pool) * ch_w + pc * pool;
        S vbest = plane[best];
        for (int i = 0; i < pool; ++i) {
          const int row = (pr * pool + i) * ch_w + pc * pool;
          for (int j = 0; j < pool; ++j)
            if (plane[row + j] > vbest) {
              vbest = plane[row + j];
              best = row + j;
            }
        }
        const int o = (c * oh + pr) * ow + pc;
        out[o] = vbest > S(0) ? vbest : (std::isnan(vbest) ? vbest : S(0));
        arg[o] = c * p + best;
      }
  }
}

MlpConfig head_config(const CnnConfig& cfg, int features) {
  MlpConfig mc;
  mc.layers = {features + cfg.controlled_dim};  // replaces MlpConfig's default layers
  for (int h : cfg.fc_hidden) mc.layers.push_back(h);
  mc.layers.push_back(cfg.outputs);
  mc.activation = Activation::kRelu;
  return mc;
}

// Validates the configuration and returns the conv geometry (parameter offsets from 0).
std::vector<Cnn::ConvLayer> conv_geometry(const CnnConfig& cfg, int* num_features, int* conv_params) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("cnn config: " + what); };
  if (cfg.height < 1 || cfg.width < 1) fail("height and width must be positive");
  if (cfg.height > kMaxLayerWidth || cfg.width > kMaxLayerWidth ||
      static_cast<std::int64_t>(cfg.height) * cfg.width > 1024 * 1024)
    fail("a " + std::to_string(cfg.height) + "x" + std::to_string(cfg.width) +
         " input is above the limit of 1024x1024 pixels");
  if (cfg.kernel > 64) fail("kernel above 64");
  if (cfg.channels.size() > static_cast<size_t>(kMaxLayers) ||
      cfg.fc_hidden.size() > static_cast<size_t>(kMaxLayers))
    fail("more than " + std::to_string(kMaxLayers) + " layers");
  for (int c : cfg.channels)
    if (c > 1024) fail("a conv layer with more than 1024 channels");
  if (cfg.kernel < 1) fail("kernel must be >= 1");
  if (cfg.pool < 1) fail("pool must be >= 1");
  if (cfg.controlled_dim < 0) fail("controlled_dim must be >= 0");
  if (cfg.outputs < 1) fail("outputs must be >= 1");
  if (cfg.channels.empty()) fail("channels needs at least one conv layer");
  for (int h : cfg.fc_hidden)
    if (h < 1) fail("every fc_hidden size must be positive");
  std::vector<Cnn::ConvLayer> layers;
  int in_ch = 1, h = cfg.height, w = cfg.width, offset = 0;
  for (size_t l = 0; l < cfg.channels.size(); ++l) {
    Cnn::ConvLayer L{};
    L.in_ch = in_ch;
    L.out_ch = cfg.channels[l];
    if (L.out_ch < 1) fail("channels[" + std::to_string(l) + "] must be positive");
    L.in_h = h;
    L.in_w = w;
    L.conv_h = h - cfg.kernel + 1;
    L.conv_w = w - cfg.kernel + 1;
    L.out_h = L.conv_h / cfg.pool;
    L.out_w = L.conv_w / cfg.pool;
    if (L.out_h < 1 || L.out_w < 1)
      fail("a " + std::to_string(h) + "x" + std::to_string(w) + " input to conv layer " + std::to_string(l) +
           " is too small for kernel " + std::to_string(cfg.kernel) + " and pool " +
           std::to_string(cfg.pool));
    L.weight_offset = offset;
    const std::int64_t weights = checked_product(
        checked_product(L.in_ch, cfg.kernel * cfg.kernel, kMaxParams, "cnn config: conv weights"), L.out_ch,
        kMaxParams, "cnn config: conv weights");
    if (offset + weights + L.out_ch > kMaxParams) fail("parameter count above " + std::to_string(kMaxParams));
    offset += static_cast<int>(weights);
    L.bias_offset = offset;
    offset += L.out_ch;
    layers.push_back(L);
    in_ch = L.out_ch;
    h = L.out_h;
    w = L.out_w;
  }
  *num_features =
      static_cast<int>(checked_product(checked_product(in_ch, h, kMaxParams, "cnn config: features"), w,
                                       kMaxLayerWidth, "cnn config: features of the last conv layer"));
  *conv_params = offset;
  return layers;
}

Mlp make_head(const CnnConfig& cfg) {
  int features = 0, conv_params = 0;
  conv_geometry(cfg, &features, &conv_params);
  return Mlp(head_config(cfg, features));
}

}  // namespace

struct CnnWorkspace final : PrecisionWorkspace<TrunkBuffers> {
  std::vector<IntMat> arg;  // per conv layer: argmax of each pooled value, index into the P x C conv output
  Mat head_in;              // [features; x_c] x cap, the head's input
  Mat grad_head;            // dL/d head_in
  std::unique_ptr<NetworkWorkspace> head;  // of the same precision
  // kFloat32 only: the conv layers' parameters of the last forward rounded to float, and their gradient.
  VecS<float> params32, grad32;
};

CnnConfig small_cnn_config(int controlled_dim, int outputs) {
  CnnConfig cfg;
  cfg.height = 14;
  cfg.width = 14;
  cfg.channels = {2, 3};
  cfg.kernel = 3;
  cfg.pool = 2;
  cfg.controlled_dim = controlled_dim;
  cfg.fc_hidden = {8};
  cfg.outputs = outputs;
  return cfg;
}

Cnn::Cnn(const CnnConfig& cfg) : cfg_(cfg), head_(make_head(cfg)) {
  layers_ = conv_geometry(cfg_, &num_features_, &head_offset_);
  num_params_ = head_offset_ + head_.num_params();
  set_normalization(0.0, 1.0, Vec::Zero(cfg_.controlled_dim), Vec::Ones(cfg_.controlled_dim));
}

void Cnn::set_normalization(double pixel_mean, double pixel_std, const Vec& xc_mean, const Vec& xc_std) {
  if (!std::isfinite(pixel_mean) || !std::isfinite(pixel_std) || pixel_std <= 0)
    throw std::invalid_argument("cnn: pixel normalisation must be finite with a positive std");
  if (xc_mean.size() != cfg_.controlled_dim || xc_std.size() != cfg_.controlled_dim)
    throw std::invalid_argument("cnn: x_c normalisation size does not match controlled_dim");
  if (!xc_mean.allFinite() || !xc_std.allFinite() || (xc_std.array() <= 0).any())
    throw std::invalid_argument("cnn: x_c normalisation must be finite with positive stds");
  pixel_mean_ = pixel_mean;
  pixel_std_ = pixel_std;
  xc_mean_ = xc_mean;
  xc_std_ = xc_std;
  const int dc = cfg_.controlled_dim;
  Vec shift = Vec::Zero(num_features_ + dc), scale = Vec::Ones(num_features_ + dc);
  shift.tail(dc) = xc_mean_;
  scale.tail(dc) = xc_std_.cwiseInverse();
  head_.set_input_normalization(shift, scale);
}

void Cnn::fit_normalization(const ConstMatRef& data, XcScaling scaling) {
  const int hw = cfg_.height * cfg_.width, dc = cfg_.controlled_dim;
  if (data.rows() != input_dim() || data.cols() < 1)
    throw std::runtime_error("cnn: normalisation data has " + std::to_string(data.rows()) + " rows and " +
                             std::to_string(data.cols()) + " columns; expected " +
                             std::to_string(input_dim()) +
                             " rows (H*W pixels + d_c) and at least one column");
  if (!data.allFinite()) throw std::runtime_error("cnn: normalisation data contains NaN or Inf");
  // A (near-)constant quantity is only centred: a floor of 1e-8 would blow up any later deviation.
  auto safe_std = [](double sd, double mean) { return sd > 1e-8 * (1.0 + std::abs(mean)) ? sd : 1.0; };
  const auto pix = data.topRows(hw);
  const double pm = pix.mean();
  const double ps = std::sqrt((pix.array() - pm).square().mean());
  Vec xm(dc), xs(dc);
  for (int d = 0; d < dc; ++d) {
    const auto row = data.row(hw + d);
    xm[d] = row.mean();
    xs[d] = std::sqrt((row.array() - xm[d]).square().mean());
  }
  if (scaling == XcScaling::kIsotropic && dc > 0) xs.setConstant(xs.maxCoeff());
  for (int d = 0; d < dc; ++d) xs[d] = safe_std(xs[d], xm[d]);
  set_normalization(pm, safe_std(ps, pm), xm, xs);
}

void Cnn::init_params(double* params, std::mt19937_64& rng) const {
  // He uniform on the fan-in, zero biases; the head initialises itself the same way.
  const int k2 = cfg_.kernel * cfg_.kernel;
  for (const auto& L : layers_) {
    const int fan_in = L.in_ch * k2;
    std::uniform_real_distribution<double> u(-std::sqrt(6.0 / fan_in), std::sqrt(6.0 / fan_in));
    for (int i = 0; i < fan_in * L.out_ch; ++i) params[L.weight_offset + i] = u(rng);
    for (int i = 0; i < L.out_ch; ++i) params[L.bias_offset + i] = 0.0;
  }
  head_.init_params(params + head_offset_, rng);
}

void Cnn::decay_mask(double* mask) const {
  const int k2 = cfg_.kernel * cfg_.kernel;
  for (const auto& L : layers_) {
    for (int i = 0; i < L.in_ch * k2 * L.out_ch; ++i) mask[L.weight_offset + i] = 1.0;
    for (int i = 0; i < L.out_ch; ++i) mask[L.bias_offset + i] = 0.0;
  }
  head_.decay_mask(mask + head_offset_);
}

template <class S>
void resize_trunk(const std::vector<Cnn::ConvLayer>& layers, int pixels, int k2, int max_batch,
                  TrunkBuffers<S>& b) {
  b.pixels.resize(pixels, max_batch);
  std::ptrdiff_t max_cols = 0, max_conv = 0, max_in = 0, max_out = 0;
  for (const auto& L : layers) {
    const std::ptrdiff_t p = L.conv_h * L.conv_w, outs = L.out_ch * L.out_h * L.out_w;
    b.act.emplace_back(outs, max_batch);
    max_cols = std::max(max_cols, p * L.in_ch * k2);
    max_conv = std::max(max_conv, p * L.out_ch);
    max_in = std::max<std::ptrdiff_t>(max_in, L.in_ch * L.in_h * L.in_w);
    max_out = std::max(max_out, outs);
  }
  b.cols.resize(max_cols);
  b.conv.resize(max_conv);
  b.dinput.resize(max_in);
  b.dact.resize(std::max(max_in, max_out));
}

std::unique_ptr<NetworkWorkspace> Cnn::make_workspace(int max_batch, Precision precision) const {
  if (max_batch < 1) throw std::invalid_argument("cnn: workspace batch must be >= 1");
  auto ws = std::make_unique<CnnWorkspace>();
  ws->capacity = max_batch;
  ws->precision = precision;
  const int k2 = cfg_.kernel * cfg_.kernel, hw = cfg_.height * cfg_.width;
  if (precision == Precision::kFloat32) {
    resize_trunk(layers_, hw, k2, max_batch, ws->f32);
    ws->params32.resize(head_offset_);
    ws->grad32.resize(head_offset_);
  } else {
    resize_trunk(layers_, hw, k2, max_batch, ws->f64);
  }
  for (const auto& L : layers_) ws->arg.emplace_back(L.out_ch * L.out_h * L.out_w, max_batch);
  ws->head_in.resize(num_features_ + cfg_.controlled_dim, max_batch);
  ws->grad_head.resize(num_features_ + cfg_.controlled_dim, max_batch);
  ws->head = head_.make_workspace(max_batch, precision);
  return ws;
}

template <class S>
void Cnn::run_trunk(const S* params, const ConstMatRef& pixels, CnnWorkspace& ws) const {
  TrunkBuffers<S>& b = ws.buffers<S>();
  const int n = static_cast<int>(pixels.cols()), k = cfg_.kernel, k2 = k * k;
  ws.batch = n;
  b.pixels.leftCols(n) = ((pixels.array() - pixel_mean_) * (1.0 / pixel_std_)).template cast<S>();
  if (!b.pixels.leftCols(n).allFinite()) throw std::runtime_error("cnn: input pixels contain NaN or Inf");
  for (int s = 0; s < n; ++s) {
    const S* layer_in = b.pixels.col(s).data();
    for (size_t l = 0; l < layers_.size(); ++l) {
      const auto& L = layers_[l];
      const int p = L.conv_h * L.conv_w, kk = L.in_ch * k2;
      Eigen::Map<MatS<S>> conv(b.conv.data(), p, L.out_ch);
      if (L.in_ch == 1) {
        conv_direct(layer_in, L.in_ch, L.in_h, L.in_w, k, L.conv_h, L.conv_w, params + L.weight_offset,
                    params + L.bias_offset, L.out_ch, conv.data());
      } else {
        im2col(layer_in, L.in_ch, L.in_h, L.in_w, k, L.conv_h, L.conv_w, b.cols.data());
        Eigen::Map<const MatS<S>> cols(b.cols.data(), p, kk), w(params + L.weight_offset, kk, L.out_ch);
        gemm_chunked<S>(cols, w, conv);
        conv.rowwise() +=
            Eigen::Map<const Eigen::Matrix<S, 1, Eigen::Dynamic>>(params + L.bias_offset, L.out_ch);
      }
      pool_relu(conv.data(), L.out_ch, L.conv_h, L.conv_w, cfg_.pool, L.out_h, L.out_w,
                b.act[l].col(s).data(), ws.arg[l].col(s).data());
      layer_in = b.act[l].col(s).data();
    }
  }
}

void Cnn::run_trunk_any(const double* params, const ConstMatRef& pixels, CnnWorkspace& ws, MatRef out) const {
  const int n = static_cast<int>(pixels.cols());
  if (ws.precision == Precision::kFloat32) {
    ws.params32 = Eigen::Map<const Vec>(params, head_offset_).cast<float>();
    run_trunk(ws.params32.data(), pixels, ws);
    out = ws.f32.act.back().leftCols(n).cast<double>();
  } else {
    run_trunk(params, pixels, ws);
    out = ws.f64.act.back().leftCols(n);
  }
}

void Cnn::features(const double* params, const ConstMatRef& pixels, NetworkWorkspace& base_ws,
                   MatRef out) const {
  auto& ws = static_cast<CnnWorkspace&>(base_ws);
  const int n = static_cast<int>(pixels.cols());
  if (pixels.rows() != cfg_.height * cfg_.width || n > ws.capacity || out.rows() != num_features_ ||
      out.cols() != n)
    throw std::invalid_argument("cnn: features dimensions do not match (pixels " +
                                std::to_string(pixels.rows()) + "x" + std::to_string(n) + ", expected " +
                                std::to_string(cfg_.height * cfg_.width) + " rows)");
  run_trunk_any(params, pixels, ws, out);
}

void Cnn::forward(const double* params, const ConstMatRef& in, NetworkWorkspace& base_ws, MatRef out) const {
  auto& ws = static_cast<CnnWorkspace&>(base_ws);
  const int n = static_cast<int>(in.cols());
  if (in.rows() != input_dim() || n > ws.capacity || out.rows() != output_dim() || out.cols() != n)
    throw std::invalid_argument("cnn: forward dimensions do not match (input " + std::to_string(in.rows()) +
                                "x" + std::to_string(n) + ", expected " + std::to_string(input_dim()) +
                                " rows)");
  const int hw = cfg_.height * cfg_.width, dc = cfg_.controlled_dim;
  run_trunk_any(params, in.topRows(hw), ws, ws.head_in.topLeftCorner(num_features_, n));
  ws.head_in.block(num_features_, 0, dc, n) = in.bottomRows(dc);
  head_.forward(params + head_offset_, ws.head_in.leftCols(n), *ws.head, out);
}

template <class S>
void Cnn::backward_trunk(const S* params, CnnWorkspace& ws, S* grad, MatRef* grad_in) const {
  TrunkBuffers<S>& b = ws.buffers<S>();
  const int n = ws.batch, hw = cfg_.height * cfg_.width, k = cfg_.kernel, k2 = k * k;
  const int n_layers = static_cast<int>(layers_.size());
  for (int s = 0; s < n; ++s) {
    // dact holds dL/d(pooled, ReLU'd output) of the current layer.
    const auto& last = layers_.back();
    const int last_outs = last.out_ch * last.out_h * last.out_w;
    b.dact.head(last_outs) = ws.grad_head.col(s).head(last_outs).template cast<S>();
    for (int l = n_layers - 1; l >= 0; --l) {
      const auto& L = layers_[l];
      // Only the pooled maxima with an active ReLU carry gradient (<= 1/pool^2 of the conv outputs), so the
      // weight and input gradients are accumulated patch by patch from those alone: ~8x fewer multiply-adds
      // than the dense cols^T dconv and dconv W^T products, and no im2col/col2im in backward.
      const int plane = L.conv_h * L.conv_w, in_plane = L.in_h * L.in_w, kk = L.in_ch * k2;
      const int outs = L.out_ch * L.out_h * L.out_w;
      const bool want_input = l > 0 || grad_in;
      const S* act = b.act[l].col(s).data();
      const int* arg = ws.arg[l].col(s).data();
      const S* layer_in = l == 0 ? b.pixels.col(s).data() : b.act[l - 1].col(s).data();
      const S* w = params + L.weight_offset;
      S* gw = grad + L.weight_offset;
      S* gb = grad + L.bias_offset;
      S* din = b.dinput.data();
      if (want_input) std::fill(din, din + L.in_ch * in_plane, S(0));
      for (int o = 0; o < outs; ++o) {
        const S g = b.dact[o];
        if (!(act[o] > S(0)) || g == S(0)) continue;
        const int c = arg[o] / plane, pos = arg[o] - c * plane;
        const int corner = (pos / L.conv_w) * L.in_w + pos % L.conv_w;  // top-left input pixel of the patch
        gb[c] += g;
        S* gwc = gw + c * kk;
        const S* wc = w + c * kk;
        S* dpatch = want_input ? din + corner : nullptr;
        if (k == 5)
          accumulate_patch<5>(g, layer_in + corner, wc, L.in_ch, in_plane, L.in_w, k, gwc, dpatch);
        else if (k == 3)
          accumulate_patch<3>(g, layer_in + corner, wc, L.in_ch, in_plane, L.in_w, k, gwc, dpatch);
        else
          accumulate_patch<0>(g, layer_in + corner, wc, L.in_ch, in_plane, L.in_w, k, gwc, dpatch);
      }
      if (!want_input) break;
      if (l > 0)
        std::copy(din, din + L.in_ch * in_plane, b.dact.data());
      else
        grad_in->col(s).head(hw) = b.dinput.head(hw).template cast<double>() * (1.0 / pixel_std_);
    }
  }
}

void Cnn::backward(const double* params, const ConstMatRef& grad_out, NetworkWorkspace& base_ws, double* grad,
                   MatRef* grad_in) const {
  auto& ws = static_cast<CnnWorkspace&>(base_ws);
  const int n = ws.batch;
  if (grad_out.rows() != output_dim() || grad_out.cols() != n)
    throw std::invalid_argument("cnn: backward dimensions do not match the last forward");
  if (grad_in && (grad_in->rows() != input_dim() || grad_in->cols() != n))
    throw std::invalid_argument("cnn: grad_in must be input_dim x batch of the last forward");
  const int dc = cfg_.controlled_dim;
  MatRef grad_head(ws.grad_head.leftCols(n));
  head_.backward(params + head_offset_, grad_out, *ws.head, grad + head_offset_, &grad_head);
  if (ws.precision == Precision::kFloat32) {
    ws.grad32.setZero();
    backward_trunk(ws.params32.data(), ws, ws.grad32.data(), grad_in);
    Eigen::Map<Vec>(grad, head_offset_) += ws.grad32.cast<double>();
  } else {
    backward_trunk(params, ws, grad, grad_in);
  }
  if (grad_in) grad_in->bottomRows(dc) = grad_head.bottomRows(dc);
}

nlohmann::json Cnn::to_json() const {
  return {{"kind", "cnn"},
          {"height", cfg_.height},
          {"width", cfg_.width},
          {"channels", cfg_.channels},
          {"kernel", cfg_.kernel},
          {"pool", cfg_.pool},
          {"controlled_dim", cfg_.controlled_dim},
          {"fc_hidden", cfg_.fc_hidden},
          {"outputs", cfg_.outputs},
          {"activation", "relu"},
          {"pixel_mean", pixel_mean_},
          {"pixel_std", pixel_std_},
          {"xc_mean", nlohmann::json(xc_mean_)},
          {"xc_std", nlohmann::json(xc_std_)}};
}

Cnn Cnn::from_json(const nlohmann::json& j) {
  auto fail = [](const std::string& field, const std::string& what) -> void {
    throw std::runtime_error("cnn model json: field '" + field + "' " + what);
  };
  if (!j.is_object()) throw std::runtime_error("cnn model json: expected an object");
  auto get_int = [&](const char* f) {
    if (!j.contains(f)) fail(f, "is missing");
    if (!j[f].is_number_integer()) fail(f, "must be an integer");
    try {
      return static_cast<int>(read_json_integer(j[f], f, 0, kMaxLayerWidth));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(std::string("cnn model json: ") + e.what());
    }
  };
  auto get_double = [&](const char* f) {
    if (!j.contains(f)) fail(f, "is missing");
    if (!j[f].is_number()) fail(f, "must be a number");
    return j[f].get<double>();
  };
  auto get_array = [&](const char* f, bool integer) {
    if (!j.contains(f)) fail(f, "is missing");
    if (!j[f].is_array()) fail(f, "must be an array");
    if (j[f].size() > static_cast<size_t>(kMaxLayerWidth)) fail(f, "is too long");
    for (const auto& v : j[f])
      if (integer ? !(v.is_number_integer() && v.get<std::int64_t>() >= 0 &&
                      v.get<std::int64_t>() <= kMaxLayerWidth)
                  : !v.is_number())
        fail(f, integer ? "must hold integers in [0, " + std::to_string(kMaxLayerWidth) + "]"
                        : "must hold numbers");
    return j[f];
  };
  if (j.contains("kind") && j["kind"] != "cnn") fail("kind", "is not \"cnn\"");
  if (j.contains("activation") && j["activation"] != "relu") fail("activation", "must be \"relu\"");
  CnnConfig cfg;
  cfg.height = get_int("height");
  cfg.width = get_int("width");
  cfg.channels = get_array("channels", true).get<std::vector<int>>();
  cfg.kernel = get_int("kernel");
  cfg.pool = get_int("pool");
  cfg.controlled_dim = get_int("controlled_dim");
  cfg.fc_hidden = get_array("fc_hidden", true).get<std::vector<int>>();
  cfg.outputs = get_int("outputs");
  const double pm = get_double("pixel_mean"), ps = get_double("pixel_std");
  const auto xm = get_array("xc_mean", false).get<std::vector<double>>();
  const auto xs = get_array("xc_std", false).get<std::vector<double>>();
  if (static_cast<int>(xm.size()) != cfg.controlled_dim) fail("xc_mean", "must have controlled_dim entries");
  if (static_cast<int>(xs.size()) != cfg.controlled_dim) fail("xc_std", "must have controlled_dim entries");
  try {
    Cnn cnn(cfg);
    cnn.set_normalization(pm, ps, Eigen::Map<const Vec>(xm.data(), xm.size()),
                          Eigen::Map<const Vec>(xs.data(), xs.size()));
    return cnn;
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("cnn model json: ") + e.what());
  }
}

}  // namespace andp
