// Cost of the paper's image weight network (64x64 grey, conv 1->5->10 k5, fc 1693-512-256-128-64-8, d_c = 3)
// on one core: a training step (forward + backward) on a batch of 64 -- the libtorch reference is ~25 ms --
// and single-image inference as in the 100 Hz control loop. The fully connected head alone is timed too, so
// that conv cost = step - head. Argument `bits`: the workspace's arithmetic (64: double, the reference; 32:
// Precision::kFloat32, the training option).
#include <random>

#include <benchmark/benchmark.h>

#include "andp/core/cnn.hpp"
#include "andp/learn/objective.hpp"
#include "andp/methods/andp/andp_model.hpp"

namespace {

andp::Precision precision_of(const benchmark::State& state, int arg) {
  return state.range(arg) == 32 ? andp::Precision::kFloat32 : andp::Precision::kFloat64;
}

struct Setup {
  explicit Setup(int batch) : cnn(andp::CnnConfig{}), in(cnn.input_dim(), batch), params(cnn.num_params()) {
    std::mt19937_64 rng(1);
    cnn.init_params(params.data(), rng);
    std::uniform_real_distribution<double> pix(0.0, 255.0);
    for (int k = 0; k < in.size(); ++k) in.data()[k] = pix(rng);
    in.bottomRows(3).setConstant(0.5);
    cnn.fit_normalization(in);
    grad_out = andp::Mat::Random(cnn.output_dim(), batch);
  }
  andp::Cnn cnn;
  andp::Mat in, grad_out;
  andp::Vec params;
};

void BM_CnnTrainStep(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  Setup s(batch);
  auto ws = s.cnn.make_workspace(batch, precision_of(state, 1));
  andp::Mat out(s.cnn.output_dim(), batch);
  andp::Vec grad = andp::Vec::Zero(s.cnn.num_params());
  for (auto _ : state) {
    s.cnn.forward(s.params.data(), s.in, *ws, out);
    s.cnn.backward(s.params.data(), s.grad_out, *ws, grad.data());
    benchmark::DoNotOptimize(grad.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_CnnTrainStep)
    ->ArgNames({"batch", "bits"})
    ->Args({64, 64})
    ->Args({64, 32})
    ->Unit(benchmark::kMillisecond);

void BM_CnnForward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  Setup s(batch);
  auto ws = s.cnn.make_workspace(batch, precision_of(state, 1));
  andp::Mat out(s.cnn.output_dim(), batch);
  for (auto _ : state) {
    s.cnn.forward(s.params.data(), s.in, *ws, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_CnnForward)
    ->ArgNames({"batch", "bits"})
    ->Args({64, 64})
    ->Args({64, 32})
    ->Unit(benchmark::kMillisecond);
// Control-loop inference (policies evaluate in double).
BENCHMARK(BM_CnnForward)->ArgNames({"batch", "bits"})->Args({1, 64})->Unit(benchmark::kMicrosecond);

// The convolutional trunk alone (conv 1->5, pool, conv 5->10, pool: 64x64 -> 1690 features), forward.
void BM_CnnTrunkForward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  Setup s(batch);
  auto ws = s.cnn.make_workspace(batch, precision_of(state, 1));
  andp::Mat features(s.cnn.num_features(), batch);
  const int hw = s.cnn.config().height * s.cnn.config().width;
  for (auto _ : state) {
    s.cnn.features(s.params.data(), s.in.topRows(hw), *ws, features);
    benchmark::DoNotOptimize(features.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_CnnTrunkForward)
    ->ArgNames({"batch", "bits"})
    ->Args({64, 64})
    ->Args({64, 32})
    ->Unit(benchmark::kMillisecond);

// The fully connected head alone (1693-512-256-128-64-8), forward + backward.
void BM_CnnHeadTrainStep(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  Setup s(batch);
  const andp::Mlp& head = s.cnn.head();
  auto ws = head.make_workspace(batch, precision_of(state, 1));
  andp::Mat in = andp::Mat::Random(head.input_dim(), batch).cwiseAbs();
  andp::Mat out(head.output_dim(), batch), gin(head.input_dim(), batch);
  andp::MatRef gref(gin);
  andp::Vec grad = andp::Vec::Zero(head.num_params());
  const double* p = s.params.data() + s.cnn.head_offset();
  for (auto _ : state) {
    head.forward(p, in, *ws, out);
    head.backward(p, s.grad_out, *ws, grad.data(), &gref);
    benchmark::DoNotOptimize(grad.data());
  }
}
BENCHMARK(BM_CnnHeadTrainStep)
    ->ArgNames({"batch", "bits"})
    ->Args({64, 64})
    ->Args({64, 32})
    ->Unit(benchmark::kMillisecond);

// The ANDP of the paper (8 stable systems mixed by the CNN's softmax), at perturbed parameters: initialize()
// may start the head's output at zero (uniform weights, no gradient into the convs), and the timing must
// include the whole backward pass.
andp::AndpModel paper_andp(const Setup& s) {
  andp::AndpConfig cfg;
  cfg.state_dim = 3;
  cfg.controlled_dim = 3;
  cfg.num_systems = 8;
  andp::AndpModel model(cfg, s.cnn.clone(), andp::Vec::Constant(3, 0.5));
  std::mt19937_64 rng(2);
  model.initialize(1.0, 0.1, rng);
  andp::Vec p0 = model.params();
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int k = 0; k < p0.size(); ++k) p0[k] += noise(rng);
  model.set_params(p0);
  return model;
}

// A whole ANDP step, forward_train + backward_train.
void BM_AndpCnnTrainStep(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  Setup s(batch);
  const andp::AndpModel model = paper_andp(s);
  andp::AndpWorkspace ws(model, batch, precision_of(state, 1));
  const andp::Mat xc = s.in.bottomRows(3), gv = andp::Mat::Random(3, batch);
  const andp::Vec p = model.params();
  andp::Vec grad = andp::Vec::Zero(p.size());
  for (auto _ : state) {
    model.forward_train(p, xc, s.in, ws);
    model.backward_train(p, gv, ws, grad.data());
    benchmark::DoNotOptimize(grad.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_AndpCnnTrainStep)
    ->ArgNames({"batch", "bits"})
    ->Args({64, 64})
    ->Args({64, 32})
    ->Unit(benchmark::kMillisecond);

// The training step as the trainer runs it: the loss and gradient of one batch of 64 through
// RegressionObjective, with the batch split into `parts` parts on their own cores
// (TrainerConfig::batch_parts; 1 = serial). Real time: the parts run on several threads.
void BM_AndpCnnObjectiveStep(benchmark::State& state) {
  const int batch = 64, parts = static_cast<int>(state.range(0));
  Setup s(batch);
  const andp::AndpModel model = paper_andp(s);
  const andp::Vec p = model.params();
  const andp::Mat xc = s.in.bottomRows(3), target = andp::Mat::Random(3, batch);
  andp::RegressionObjective objective(model, xc, s.in, target, andp::Vec::Ones(3), andp::kObjectiveChunk,
                                      parts, precision_of(state, 1));
  std::vector<int> samples(batch);
  for (int k = 0; k < batch; ++k) samples[k] = k;
  andp::Vec grad;
  for (auto _ : state) {
    benchmark::DoNotOptimize(objective.evaluate(p, samples, &grad));
    benchmark::DoNotOptimize(grad.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_AndpCnnObjectiveStep)
    ->ArgNames({"parts", "bits"})
    ->ArgsProduct({{1, 2}, {64, 32}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
