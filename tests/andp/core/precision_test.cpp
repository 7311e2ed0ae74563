// Precision::kFloat32 workspaces against the kFloat64 reference (whose gradients the network tests check
// against finite differences): the same network, parameters and inputs must give the same outputs and
// gradients to float rounding, for every activation, the radial squash, every conv geometry and the ANDP.
#include <gtest/gtest.h>

#include <random>

#include "andp/allocation_counter.hpp"
#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/test_helpers.hpp"

namespace andp {
namespace {

Vec random_params(const WeightNetwork& net, uint64_t seed) {
  return test::perturbed_network_params(net, seed);
}

struct Pass {
  Mat out, grad_in;
  Vec grad;
};

// Forward, then backward of the loss sum(out .* weights), in the given arithmetic. The gradient starts at
// 0.5 everywhere (backward ADDS) and the input gradient at 99 (backward overwrites).
Pass run(const WeightNetwork& net, const Vec& p, const Mat& in, const Mat& weights, Precision precision) {
  const int n = static_cast<int>(in.cols());
  auto ws = net.make_workspace(n, precision);
  Pass r{Mat(net.output_dim(), n), Mat::Constant(net.input_dim(), n, 99.0), Vec::Constant(p.size(), 0.5)};
  net.forward(p.data(), in, *ws, r.out);
  MatRef gin(r.grad_in);
  net.backward(p.data(), weights, *ws, r.grad.data(), &gin);
  r.grad.array() -= 0.5;
  return r;
}

Vec flat(const Mat& m) { return Eigen::Map<const Vec>(m.data(), m.size()); }

// float's unit roundoff is 6e-8; sums over ~1000 terms and a few layers stay well inside 1e-4.
void expect_float_agrees(const WeightNetwork& net, const Vec& p, const Mat& in, const std::string& what) {
  const Mat weights = Mat::Random(net.output_dim(), in.cols());
  const Pass d = run(net, p, in, weights, Precision::kFloat64);
  const Pass f = run(net, p, in, weights, Precision::kFloat32);
  EXPECT_LT(test::relative_error(flat(f.out), flat(d.out)), 1e-5) << what;
  EXPECT_LT(test::relative_error(f.grad, d.grad), 1e-4) << what;
  EXPECT_LT(test::relative_error(flat(f.grad_in), flat(d.grad_in)), 1e-4) << what;
  EXPECT_GT(d.grad.norm(), 1e-6) << what;
  // float is not double: a float workspace that silently ran in double would pass the checks above.
  EXPECT_GT((f.out - d.out).norm(), 0.0) << what;
}

TEST(Precision, NamesRoundTripAndUnknownOnesAreRefused) {
  EXPECT_EQ(nlohmann::json(Precision::kFloat32), "float32");
  EXPECT_EQ(nlohmann::json("float64").get<Precision>(), Precision::kFloat64);
  EXPECT_THROW(nlohmann::json("half").get<Precision>(), std::invalid_argument);
}

TEST(Precision, MlpFloat32MatchesFloat64ForEveryActivationAndTheSquash) {
  for (Activation a : {Activation::kRelu, Activation::kTanh, Activation::kElu, Activation::kSoftplus})
    for (double radius : {0.0, 1.5}) {
      MlpConfig mc;
      mc.layers = {6, 128, 64, 32, 4};
      mc.activation = a;
      mc.input_radius = radius;
      Mlp mlp(mc);
      const Mat in = Mat::Random(6, 37) * 3.0;
      mlp.fit_input_normalization(in);
      expect_float_agrees(mlp, random_params(mlp, 3), in, to_string(a) + " radius " + std::to_string(radius));
    }
}

TEST(Precision, CnnFloat32MatchesFloat64ForSmallOddAndPaperGeometries) {
  CnnConfig odd = small_cnn_config(3, 5);
  odd.height = 13;
  odd.width = 15;
  odd.kernel = 2;
  odd.fc_hidden = {6, 5};
  CnnConfig wide = small_cnn_config(2, 4);  // rows of 33 columns: whole packets and a scalar tail
  wide.height = 20;
  wide.width = 35;
  for (const CnnConfig& cfg : {small_cnn_config(), odd, wide, CnnConfig{}}) {
    Cnn cnn(cfg);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> pix(0.0, 255.0);
    Mat in(cnn.input_dim(), 4);
    for (int k = 0; k < in.size(); ++k) in.data()[k] = pix(rng);
    in.bottomRows(cfg.controlled_dim).setRandom();
    cnn.fit_normalization(in);
    expect_float_agrees(cnn, random_params(cnn, 6), in,
                        std::to_string(cfg.height) + "x" + std::to_string(cfg.width));
  }
}

TEST(Precision, AndpWithImageNetworkTrainsTheSameGradientInFloat32) {
  AndpConfig cfg;
  cfg.state_dim = 2;
  cfg.controlled_dim = 2;
  cfg.num_systems = 4;
  Cnn cnn(small_cnn_config(2, 4));
  AndpModel model(cfg, cnn.clone(), Vec::Constant(2, 0.3));
  std::mt19937_64 rng(8);
  model.initialize(1.0, 0.1, rng);
  Vec p = model.params();
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int k = 0; k < p.size(); ++k) p[k] += noise(rng);
  const int n = 6;
  Mat net_in(cnn.input_dim(), n);
  std::uniform_real_distribution<double> pix(0.0, 255.0);
  for (int k = 0; k < net_in.size(); ++k) net_in.data()[k] = pix(rng);
  const Mat xc = Mat::Random(2, n), gv = Mat::Random(2, n);
  net_in.bottomRows(2) = xc;
  Vec grads[2];
  Mat preds[2];
  for (int i = 0; i < 2; ++i) {
    AndpWorkspace ws(model, n, i == 0 ? Precision::kFloat64 : Precision::kFloat32);
    model.forward_train(p, xc, net_in, ws);
    preds[i] = ws.velocity.leftCols(n);
    grads[i] = Vec::Zero(p.size());
    model.backward_train(p, gv, ws, grads[i].data());
  }
  EXPECT_LT(test::relative_error(flat(preds[1]), flat(preds[0])), 1e-5);
  EXPECT_LT(test::relative_error(grads[1], grads[0]), 1e-4);
  EXPECT_GT(grads[0].norm(), 1e-6);
}

TEST(Precision, SingleSampleFloat32ForwardDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  MlpConfig mc;
  mc.layers = {6, 32, 4};
  Mlp mlp(mc);
  Cnn cnn(small_cnn_config());
  for (const WeightNetwork* net :
       {static_cast<const WeightNetwork*>(&mlp), static_cast<const WeightNetwork*>(&cnn)}) {
    const Vec p = random_params(*net, 9);
    auto ws = net->make_workspace(1, Precision::kFloat32);
    Mat in = Mat::Random(net->input_dim(), 1).cwiseAbs() * 100.0;
    Mat out(net->output_dim(), 1), gin(net->input_dim(), 1);
    MatRef gref(gin);
    Vec grad = Vec::Zero(p.size());
    net->forward(p.data(), in, *ws, out);  // warm-up
    const auto allocs = test::count_allocations([&] {
      net->forward(p.data(), in, *ws, out);
      net->backward(p.data(), out, *ws, grad.data(), &gref);
    });
    EXPECT_EQ(allocs, 0u) << net->kind();
    EXPECT_TRUE(out.allFinite());
  }
}

}  // namespace
}  // namespace andp
