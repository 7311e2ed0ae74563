#include "andp/core/cnn.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "andp/allocation_counter.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/test_helpers.hpp"

namespace andp {
namespace {

Vec random_params(const WeightNetwork& net, uint64_t seed) {
  return test::perturbed_network_params(net, seed);
}

// Input columns: raw 0-255 pixels then x_c in metres.
Mat random_inputs(const CnnConfig& cfg, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pix(0.0, 255.0);
  std::normal_distribution<double> xc(0.4, 0.2);
  const int hw = cfg.height * cfg.width;
  Mat in(hw + cfg.controlled_dim, n);
  for (int s = 0; s < n; ++s) {
    for (int i = 0; i < hw; ++i) in(i, s) = pix(rng);
    for (int d = 0; d < cfg.controlled_dim; ++d) in(hw + d, s) = xc(rng);
  }
  return in;
}

Mat run_forward(const WeightNetwork& net, const Vec& p, const Mat& in) {
  auto ws = net.make_workspace(static_cast<int>(in.cols()));
  Mat out(net.output_dim(), in.cols());
  net.forward(p.data(), in, *ws, out);
  return out;
}

// sum(out .* weights) for out = forward(params, in): a scalar loss whose gradient backward(weights) gives.
double weighted_output(const Cnn& cnn, const double* params, const ConstMatRef& in, const Mat& weights,
                       NetworkWorkspace& ws) {
  Mat out(cnn.output_dim(), in.cols());
  cnn.forward(params, in, ws, out);
  return (out.array() * weights.array()).sum();
}

// Direct (loop) implementation of the documented semantics and parameter layout, independent of im2col.
Mat reference_forward(const Cnn& cnn, const Vec& p, const Mat& in) {
  const CnnConfig& cfg = cnn.config();
  const int k = cfg.kernel, hw = cfg.height * cfg.width, dc = cfg.controlled_dim;
  Mat out(cfg.outputs, in.cols());
  for (int s = 0; s < in.cols(); ++s) {
    std::vector<double> x(hw);
    for (int i = 0; i < hw; ++i) x[i] = (in(i, s) - cnn.pixel_mean()) / cnn.pixel_std();
    int ch = 1, h = cfg.height, w = cfg.width;
    for (const auto& L : cnn.layers()) {
      const int oh = h - k + 1, ow = w - k + 1, ph = oh / cfg.pool, pw = ow / cfg.pool;
      std::vector<double> conv(L.out_ch * oh * ow);
      for (int o = 0; o < L.out_ch; ++o)
        for (int r = 0; r < oh; ++r)
          for (int c = 0; c < ow; ++c) {
            double acc = p[L.bias_offset + o];
            for (int i = 0; i < ch; ++i)
              for (int ky = 0; ky < k; ++ky)
                for (int kx = 0; kx < k; ++kx)
                  acc += p[L.weight_offset + ((o * ch + i) * k + ky) * k + kx] *
                         x[(i * h + r + ky) * w + c + kx];
            conv[(o * oh + r) * ow + c] = std::max(acc, 0.0);  // ReLU, then pool (PyTorch order)
          }
      std::vector<double> pooled(L.out_ch * ph * pw);
      for (int o = 0; o < L.out_ch; ++o)
        for (int r = 0; r < ph; ++r)
          for (int c = 0; c < pw; ++c) {
            double m = -std::numeric_limits<double>::infinity();
            for (int i = 0; i < cfg.pool; ++i)
              for (int j = 0; j < cfg.pool; ++j)
                m = std::max(m, conv[(o * oh + r * cfg.pool + i) * ow + c * cfg.pool + j]);
            pooled[(o * ph + r) * pw + c] = m;
          }
      x = pooled;
      ch = L.out_ch;
      h = ph;
      w = pw;
    }
    Vec z(x.size() + dc);
    for (size_t i = 0; i < x.size(); ++i) z[i] = x[i];
    for (int d = 0; d < dc; ++d) z[x.size() + d] = (in(hw + d, s) - cnn.xc_mean()[d]) / cnn.xc_std()[d];
    // Fully connected head: Mlp layout W (out x in, column-major) then b, ReLU on hidden layers.
    const auto& layers = cnn.head().config().layers;
    int off = cnn.head_offset();
    for (size_t l = 1; l < layers.size(); ++l) {
      Eigen::Map<const Mat> wl(p.data() + off, layers[l], layers[l - 1]);
      off += layers[l] * layers[l - 1];
      Eigen::Map<const Vec> bl(p.data() + off, layers[l]);
      off += layers[l];
      z = wl * z + bl;
      if (l + 1 < layers.size()) z = z.cwiseMax(0.0);
    }
    out.col(s) = z;
  }
  return out;
}

Cnn small_cnn() {
  Cnn cnn(small_cnn_config(2, 4));
  cnn.set_normalization(120.0, 70.0, Vec::Constant(2, 0.4), Vec::Constant(2, 0.2));
  return cnn;
}

TEST(Cnn, PaperGeometryAndParameterCount) {
  Cnn cnn{CnnConfig{}};
  ASSERT_EQ(cnn.layers().size(), 2u);
  EXPECT_EQ(cnn.layers()[0].conv_h, 60);
  EXPECT_EQ(cnn.layers()[0].out_h, 30);
  EXPECT_EQ(cnn.layers()[1].conv_w, 26);
  EXPECT_EQ(cnn.layers()[1].out_w, 13);
  EXPECT_EQ(cnn.num_features(), 1690);
  EXPECT_EQ(cnn.input_dim(), 64 * 64 + 3);
  EXPECT_EQ(cnn.output_dim(), 8);
  EXPECT_EQ(cnn.head().config().layers, (std::vector<int>{1693, 512, 256, 128, 64, 8}));
  const int conv = (25 * 5 + 5) + (125 * 10 + 10);
  const int fc = 1693 * 512 + 512 + 512 * 256 + 256 + 256 * 128 + 128 + 128 * 64 + 64 + 64 * 8 + 8;
  EXPECT_EQ(cnn.num_params(), conv + fc);
  EXPECT_EQ(cnn.head_offset(), conv);
  EXPECT_EQ(cnn.kind(), "cnn");
}

TEST(Cnn, RejectsImpossibleConfigurations) {
  CnnConfig cfg = small_cnn_config();
  cfg.height = 6;  // 6 -> 4 -> 2 -> 0 after the second conv
  EXPECT_THROW(Cnn{cfg}, std::invalid_argument);
  cfg = small_cnn_config();
  cfg.channels = {};
  EXPECT_THROW(Cnn{cfg}, std::invalid_argument);
  cfg = small_cnn_config();
  cfg.fc_hidden = {8, 0};
  EXPECT_THROW(Cnn{cfg}, std::invalid_argument);
}

TEST(Cnn, ForwardMatchesDirectConvolutionReference) {
  Cnn cnn = small_cnn();
  const Vec p = random_params(cnn, 3);
  const Mat in = random_inputs(cnn.config(), 5, 4);
  const Mat out = run_forward(cnn, p, in);
  ASSERT_EQ(out.rows(), 4);
  ASSERT_EQ(out.cols(), 5);
  EXPECT_LT((out - reference_forward(cnn, p, in)).norm(), 1e-10 * (1 + out.norm()));
  // Odd sizes exercise floor-mode pooling (trailing row/column dropped) and a non-square image.
  CnnConfig odd = small_cnn_config(3, 5);
  odd.height = 13;
  odd.width = 15;
  odd.kernel = 2;
  odd.fc_hidden = {6, 5};
  Cnn cnn_odd(odd);
  const Vec q = random_params(cnn_odd, 5);
  const Mat in_odd = random_inputs(odd, 3, 6);
  EXPECT_LT((run_forward(cnn_odd, q, in_odd) - reference_forward(cnn_odd, q, in_odd)).norm(), 1e-10);
}

// Pools other than the paper's 2x2 take the general pooling loop: forward against the reference, and the
// gradient (routed through each window's argmax) against finite differences.
TEST(Cnn, ThreeWidePoolMatchesTheReferenceAndFiniteDifferences) {
  CnnConfig cfg = small_cnn_config(2, 4);
  cfg.height = 20;
  cfg.width = 17;
  cfg.pool = 3;  // 20x17 -> 18x15 -> 6x5 -> 4x3 -> 1x1
  Cnn cnn(cfg);
  const Vec p = random_params(cnn, 21);
  const int n = 3;
  const Mat in = random_inputs(cfg, n, 22);
  EXPECT_LT((run_forward(cnn, p, in) - reference_forward(cnn, p, in)).norm(), 1e-10);
  const Mat weights = Mat::Random(4, n);
  auto ws = cnn.make_workspace(n);
  auto loss = [&](const Vec& q) { return weighted_output(cnn, q.data(), in, weights, *ws); };
  loss(p);
  Vec grad = Vec::Zero(p.size());
  cnn.backward(p.data(), weights, *ws, grad.data());
  const int conv = cnn.head_offset();
  EXPECT_LT(test::relative_error(grad.head(conv), test::finite_difference_gradient(loss, p).head(conv)),
            1e-6);
  EXPECT_GT(grad.head(conv).norm(), 1e-6);
}

TEST(Cnn, BatchedForwardEqualsPerSampleForward) {
  Cnn cnn = small_cnn();
  const Vec p = random_params(cnn, 7);
  const Mat in = random_inputs(cnn.config(), 9, 8);
  auto big = cnn.make_workspace(16);  // capacity larger than the batch
  Mat out(4, 9);
  cnn.forward(p.data(), in, *big, out);
  auto one = cnn.make_workspace(1);
  Vec o(4);
  for (int s = 0; s < 9; ++s) {
    Eigen::Map<Mat> om(o.data(), 4, 1);
    cnn.forward(p.data(), in.col(s), *one, om);
    EXPECT_LT((o - out.col(s)).norm(), 1e-12) << s;
  }
}

TEST(Cnn, ParameterGradientMatchesFiniteDifferences) {
  Cnn cnn = small_cnn();
  const Vec p = random_params(cnn, 11);
  const int n = 5;
  const Mat in = random_inputs(cnn.config(), n, 12);
  const Mat weights = Mat::Random(4, n);
  auto ws = cnn.make_workspace(n);
  auto loss = [&](const Vec& q) { return weighted_output(cnn, q.data(), in, weights, *ws); };
  loss(p);
  Vec grad = Vec::Constant(p.size(), 0.5);  // backward ADDS: start from a non-zero gradient
  cnn.backward(p.data(), weights, *ws, grad.data());
  grad.array() -= 0.5;
  const Vec fd = test::finite_difference_gradient(loss, p);
  EXPECT_LT(test::relative_error(grad, fd), 1e-6);
  // Each conv block separately, so a wrong first-layer gradient cannot hide behind the large head.
  for (const auto& L : cnn.layers()) {
    const int len = L.bias_offset + L.out_ch - L.weight_offset;
    EXPECT_LT(test::relative_error(grad.segment(L.weight_offset, len), fd.segment(L.weight_offset, len)),
              1e-6);
    EXPECT_GT(grad.segment(L.weight_offset, L.bias_offset - L.weight_offset).norm(), 1e-6);
  }
}

TEST(Cnn, InputGradientMatchesFiniteDifferences) {
  Cnn cnn = small_cnn();
  const Vec p = random_params(cnn, 13);
  const int n = 3, d = cnn.input_dim();
  const Mat in = random_inputs(cnn.config(), n, 14);
  const Mat weights = Mat::Random(4, n);
  auto ws = cnn.make_workspace(n);
  auto loss = [&](const Vec& v) {
    return weighted_output(cnn, p.data(), Eigen::Map<const Mat>(v.data(), d, n), weights, *ws);
  };
  const Vec in_flat = Eigen::Map<const Vec>(in.data(), in.size());
  loss(in_flat);
  Vec grad = Vec::Zero(p.size());
  Mat grad_in = Mat::Constant(d, n, 99.0);  // must be overwritten, not accumulated
  MatRef gref(grad_in);
  cnn.backward(p.data(), weights, *ws, grad.data(), &gref);
  // Raw pixels span 0-255, so a larger step keeps the difference above rounding.
  const Vec fd = test::finite_difference_gradient(loss, in_flat, 1e-4);
  const Mat fd_m = Eigen::Map<const Mat>(fd.data(), d, n);
  const int hw = d - 2;
  Mat xc_a = grad_in.bottomRows(2), xc_fd = fd_m.bottomRows(2);
  EXPECT_LT(test::relative_error(Eigen::Map<const Vec>(xc_a.data(), xc_a.size()),
                                 Eigen::Map<const Vec>(xc_fd.data(), xc_fd.size())),
            1e-6);
  EXPECT_GT(xc_a.norm(), 1e-6);
  Mat px_a = grad_in.topRows(hw), px_fd = fd_m.topRows(hw);
  EXPECT_LT(test::relative_error(Eigen::Map<const Vec>(px_a.data(), px_a.size()),
                                 Eigen::Map<const Vec>(px_fd.data(), px_fd.size())),
            1e-5);
  EXPECT_GT(px_a.norm(), 1e-8);
}

TEST(Cnn, BackwardChecksDimensions) {
  Cnn cnn = small_cnn();
  const Vec p = random_params(cnn, 1);
  auto ws = cnn.make_workspace(4);
  Mat in = random_inputs(cnn.config(), 4, 2), out(4, 4);
  EXPECT_THROW(cnn.forward(p.data(), in.topRows(10), *ws, out), std::invalid_argument);
  Mat too_many = random_inputs(cnn.config(), 5, 2), out5(4, 5);
  EXPECT_THROW(cnn.forward(p.data(), too_many, *ws, out5), std::invalid_argument);
  cnn.forward(p.data(), in, *ws, out);
  Vec grad = Vec::Zero(p.size());
  EXPECT_THROW(cnn.backward(p.data(), Mat::Zero(4, 3), *ws, grad.data()), std::invalid_argument);
  Mat bad_gin(5, 4);
  MatRef gref(bad_gin);
  EXPECT_THROW(cnn.backward(p.data(), Mat::Zero(4, 4), *ws, grad.data(), &gref), std::invalid_argument);
  in(7, 2) = std::nan("");
  EXPECT_THROW(cnn.forward(p.data(), in, *ws, out), std::runtime_error);
}

TEST(Cnn, NormalizationIsFittedAndApplied) {
  const CnnConfig cfg = small_cnn_config(2, 4);
  Cnn cnn(cfg);
  const int hw = cfg.height * cfg.width;
  Mat data = random_inputs(cfg, 20, 21);
  data.row(hw + 1).setConstant(0.7);  // a constant x_c dimension is only centred
  cnn.fit_normalization(data);
  const auto pix = data.topRows(hw);
  EXPECT_NEAR(cnn.pixel_mean(), pix.mean(), 1e-9);
  EXPECT_NEAR(cnn.pixel_std(), std::sqrt((pix.array() - pix.mean()).square().mean()), 1e-9);
  EXPECT_NEAR(cnn.xc_mean()[0], data.row(hw).mean(), 1e-12);
  EXPECT_NEAR(cnn.xc_mean()[1], 0.7, 1e-12);
  EXPECT_EQ(cnn.xc_std()[1], 1.0);
  // Raw inputs through the fitted map equal pre-normalised inputs through an identity map.
  const Vec p = random_params(cnn, 22);
  Mat pre = data;
  pre.topRows(hw) = (pix.array() - cnn.pixel_mean()) / cnn.pixel_std();
  for (int d = 0; d < 2; ++d)
    pre.row(hw + d) = (data.row(hw + d).array() - cnn.xc_mean()[d]) / cnn.xc_std()[d];
  Cnn identity(cfg);
  EXPECT_LT((run_forward(cnn, p, data) - run_forward(identity, p, pre)).norm(), 1e-10);
  Mat bad = data;
  bad(3, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(cnn.fit_normalization(bad), std::runtime_error);
  EXPECT_THROW(cnn.fit_normalization(data.topRows(100)), std::runtime_error);
}

TEST(Cnn, IsotropicScalingUsesTheWidestAxisForEveryCoordinate) {
  const CnnConfig cfg = small_cnn_config(2, 4);
  const int hw = cfg.height * cfg.width;
  Mat data = random_inputs(cfg, 40, 23);
  data.row(hw) = data.row(hw) * 0.01;  // a narrow axis (the multi-task x) ...
  data.row(hw + 1) = data.row(hw + 1) * 2.0;
  Cnn per_dim(cfg), iso(cfg);
  per_dim.fit_normalization(data, Cnn::XcScaling::kPerDimension);
  iso.fit_normalization(data, Cnn::XcScaling::kIsotropic);
  const Vec s = per_dim.xc_std();
  EXPECT_LT(s[0], 0.1 * s[1]);
  EXPECT_EQ(iso.xc_std()[0], s.maxCoeff());  // ... is no longer blown up to unit spread
  EXPECT_EQ(iso.xc_std()[1], s.maxCoeff());
  EXPECT_LT((iso.xc_mean() - per_dim.xc_mean()).norm(), 1e-15);
  // A constant coordinate does not make the scale 1 when another coordinate varies.
  data.row(hw).setConstant(0.3);
  iso.fit_normalization(data, Cnn::XcScaling::kIsotropic);
  EXPECT_EQ(iso.xc_std()[0], iso.xc_std()[1]);
  EXPECT_NE(iso.xc_std()[0], 1.0);
}

TEST(Cnn, DecayMaskSeparatesWeightsFromBiases) {
  Cnn cnn = small_cnn();
  Vec mask = Vec::Constant(cnn.num_params(), -1.0);
  cnn.decay_mask(mask.data());
  EXPECT_TRUE(((mask.array() == 0.0) || (mask.array() == 1.0)).all());
  for (const auto& L : cnn.layers()) {
    EXPECT_EQ(mask.segment(L.weight_offset, L.bias_offset - L.weight_offset).sum(),
              L.bias_offset - L.weight_offset);
    EXPECT_EQ(mask.segment(L.bias_offset, L.out_ch).sum(), 0.0);
  }
  // Head: (12 features + 2) * 8 + 8 * 4 weights.
  EXPECT_EQ(cnn.num_features(), 12);
  EXPECT_EQ(mask.tail(cnn.num_params() - cnn.head_offset()).sum(), 14 * 8 + 8 * 4);
}

TEST(Cnn, JsonRoundTripGivesIdenticalOutputs) {
  Cnn cnn = small_cnn();
  cnn.set_normalization(117.3, 61.9, Vec::LinSpaced(2, 0.31, -0.2), Vec::LinSpaced(2, 0.13, 0.29));
  const Vec p = random_params(cnn, 31);
  const Mat in = random_inputs(cnn.config(), 4, 32);
  const auto text = cnn.to_json().dump();
  const auto back = weight_network_from_json(nlohmann::json::parse(text));
  ASSERT_EQ(back->kind(), "cnn");
  ASSERT_EQ(back->num_params(), cnn.num_params());
  const Mat a = run_forward(cnn, p, in), b = run_forward(*back, p, in);
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(back->to_json(), cnn.to_json());
  // The clone is independent and identical too.
  EXPECT_EQ((run_forward(*cnn.clone(), p, in) - a).cwiseAbs().maxCoeff(), 0.0);
  // The dispatcher still builds MLPs.
  MlpConfig mc;
  mc.layers = {3, 5, 2};
  EXPECT_EQ(weight_network_from_json(Mlp(mc).to_json())->kind(), "mlp");
}

TEST(Cnn, BadJsonThrowsNamingTheField) {
  const nlohmann::json good = small_cnn().to_json();
  auto expect_error = [](const nlohmann::json& j, const std::string& needle) {
    try {
      weight_network_from_json(j);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  nlohmann::json j = good;
  j.erase("kernel");
  expect_error(j, "kernel");
  j = good;
  j["channels"] = "five";
  expect_error(j, "channels");
  j = good;
  j["xc_std"] = {0.1};
  expect_error(j, "xc_std");
  j = good;
  j["pixel_std"] = -1.0;
  expect_error(j, "pixel");
  j = good;
  j["height"] = 4;
  expect_error(j, "too small");
  j = good;
  j["kind"] = "transformer";
  expect_error(j, "transformer");
  j = good;
  j.erase("kind");
  expect_error(j, "kind");
  nlohmann::json m = Mlp(MlpConfig{}).to_json();
  m.erase("layers");
  expect_error(m, "mlp");
}

TEST(Cnn, AndpModelFullGradientMatchesFiniteDifferences) {
  const int dc = 2, n_sys = 4, n = 4;
  auto cnn = std::make_unique<Cnn>(small_cnn());
  const CnnConfig cfg = cnn->config();
  AndpConfig ac;
  ac.state_dim = dc;
  ac.controlled_dim = dc;
  ac.num_systems = n_sys;
  ac.eps = 0.05;
  AndpModel model(ac, std::move(cnn), Vec::LinSpaced(dc, 0.5, 0.3));
  std::mt19937_64 rng(41);
  model.initialize(1.5, 0.1, rng);
  Vec p = model.params();
  std::normal_distribution<double> g(0.0, 0.1);
  for (int k = 0; k < p.size(); ++k) p[k] += g(rng);
  model.set_params(p);
  const Mat net_in = random_inputs(cfg, n, 42);
  const Mat xc = net_in.bottomRows(dc);
  const Mat target = Mat::Random(dc, n);
  AndpWorkspace ws(model, n);
  auto loss = [&](const Vec& q) {
    model.forward_train(q, xc, net_in, ws);
    return 0.5 * (ws.velocity.leftCols(n) - target).squaredNorm();
  };
  loss(p);
  Vec grad = Vec::Zero(p.size());
  const Mat gv = ws.velocity.leftCols(n) - target;
  model.backward_train(p, gv, ws, grad.data());
  const Vec fd = test::finite_difference_gradient(loss, p);
  EXPECT_LT(test::relative_error(grad, fd), 1e-6);
  const int off = model.network_offset();
  EXPECT_LT(test::relative_error(grad.segment(off, 20), fd.segment(off, 20)), 1e-6);  // the first conv layer
  EXPECT_GT(grad.segment(off, 20).norm(), 1e-8);
}

TEST(Cnn, SingleImageForwardDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  for (const CnnConfig& cfg : {small_cnn_config(), CnnConfig{}}) {
    Cnn cnn(cfg);
    const Vec p = random_params(cnn, 51);
    auto ws = cnn.make_workspace(1);
    Mat in = random_inputs(cfg, 1, 52);
    Mat out(cfg.outputs, 1);
    cnn.forward(p.data(), in, *ws, out);  // warm-up
    const Vec first = out.col(0);
    const auto allocs = test::count_allocations([&] {
      for (int k = 0; k < 3; ++k) {
        in(cfg.height * cfg.width, 0) += 0.01;
        cnn.forward(p.data(), in, *ws, out);
      }
    });
    EXPECT_EQ(allocs, 0u) << cfg.height;
    EXPECT_TRUE(out.allFinite());
    EXPECT_GT((out.col(0) - first).norm(), 0.0);  // the x_c change reached the output
  }
}

}  // namespace
}  // namespace andp
