// Micro-benchmarks of the ANDP core: single-sample evaluation (the control-loop call), batched evaluation,
// one training epoch, and training a 2-D shape to its plateau. Results: scripts/bench.sh writes the JSON to
// results/micro_policy.json. Allocation counts are measured by replacing malloc in this binary.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cstdlib>

#include "andp/core/mlp.hpp"
#include "andp/data/prepare.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/learn/learner.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
}
namespace {
std::atomic<long> g_mallocs{0};
}
extern "C" void* malloc(std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}

namespace {

using namespace andp;

std::shared_ptr<AndpModel> make_model(int d, int n, std::vector<int> hidden) {
  MlpConfig mc;
  mc.layers = {d};
  mc.layers.insert(mc.layers.end(), hidden.begin(), hidden.end());
  mc.layers.push_back(n);
  AndpConfig ac;
  ac.state_dim = d;
  ac.controlled_dim = d;
  ac.num_systems = n;
  auto model = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(d));
  std::mt19937_64 rng(1);
  model->initialize(1.0, 0.1, rng);
  return model;
}

// The reference case: d = 2, N = 8, MLP 2-64-64-8, double.
void BM_SingleSampleEvaluation(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  auto model = make_model(2, 8, {width, width});
  AndpStatePolicy policy(model);
  Vec x(2), xdot(2);
  x << 0.3, -0.7;
  policy.evaluate(x, xdot);
  const long before = g_mallocs.load();
  for (auto _ : state) {
    policy.evaluate(x, xdot);
    benchmark::DoNotOptimize(xdot.data());
    x[0] += 1e-9;
  }
  state.counters["allocations_per_call"] =
      static_cast<double>(g_mallocs.load() - before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SingleSampleEvaluation)->Arg(64)->Arg(32)->Unit(benchmark::kMicrosecond);

void BM_BatchedEvaluation(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  auto model = make_model(2, 8, {64, 64});
  AndpWorkspace ws(*model, batch);
  Mat x = Mat::Random(2, batch);
  for (auto _ : state) {
    model->forward(x, x, ws);
    benchmark::DoNotOptimize(ws.velocity.data());
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(batch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BatchedEvaluation)->Arg(64)->Arg(1024)->Unit(benchmark::kMicrosecond);

struct ShapeData {
  Mat x, xdot;
  SampleTimes times;
  Vec attractor;
};

const ShapeData& shape_data() {
  static const ShapeData data = [] {
    ShapeConfig sc;
    sc.name = "angle";
    const PreparedData td = prepare(make_synthetic_shape(sc), 2, VelocityConfig{});
    ShapeData d;
    d.attractor = td.attractor;
    d.x = td.x;
    d.xdot = td.xdot;
    d.times = sample_times(td.demos);
    return d;
  }();
  return data;
}

// One Adam epoch over 4 demos x 1000 samples (batch 64), default learner (2-32-32-8).
void BM_TrainingEpoch(benchmark::State& state) {
  const auto& d = shape_data();
  LearnerConfig lc;
  lc.hidden = {static_cast<int>(state.range(0)), static_cast<int>(state.range(0))};
  TrainerConfig tc;
  tc.optimizer = "adam";
  tc.epochs = 1;
  tc.validation_fraction = 0;
  tc.checkpoint_every = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(train_andp(d.x, d.xdot, d.attractor, lc, tc, nullptr, d.times));
}
BENCHMARK(BM_TrainingEpoch)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);

// The pouring-sized ANDP (6-D pose, 6-128-64-32, N = 4, batch 128, 10 % validation) on 5000 samples of a
// linear 6-D field plus `copies` corrective copies of them (LearnerConfig::corrective_copies: 0 = the 5000
// samples alone; 2 = 15000 rows per epoch, the learner's default), 20 Adam epochs per iteration, with each
// batch split into `parts` (TrainerConfig::batch_parts), in the networks' arithmetic `bits` (64 or 32:
// TrainerConfig::precision). Counter s_per_2000_epochs: the pouring recipe's 2000 epochs at this rate. Real
// time.
void BM_PouringSizedTraining(benchmark::State& state) {
  constexpr int kSamples = 5000, kEpochs = 20;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  Mat x(6, kSamples), xdot(6, kSamples);
  for (int k = 0; k < x.size(); ++k) x.data()[k] = 0.2 * g(rng);
  xdot = -1.5 * x;
  for (int k = 0; k < xdot.size(); ++k) xdot.data()[k] += 0.01 * g(rng);
  LearnerConfig lc;
  lc.hidden = {128, 64, 32};
  lc.num_systems = 4;
  lc.corrective_copies = static_cast<int>(state.range(2));
  lc.rollout_weight = 0;  // the pouring recipe's loss: random samples, no demos to roll out along
  TrainerConfig tc;
  tc.optimizer = "adam";
  tc.epochs = kEpochs;
  tc.batch_size = 128;
  tc.patience = 0;
  tc.checkpoint_every = 0;
  tc.batch_parts = static_cast<int>(state.range(0));
  tc.precision = state.range(1) == 32 ? Precision::kFloat32 : Precision::kFloat64;
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(train_andp(x, xdot, Vec::Zero(6), lc, tc, nullptr));
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["s_per_2000_epochs"] =
      seconds / static_cast<double>(state.iterations()) * (2000.0 / kEpochs);
}
BENCHMARK(BM_PouringSizedTraining)
    ->ArgNames({"parts", "bits", "copies"})
    ->ArgsProduct({{1, 2}, {64, 32}, {0, 2}})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(2);

// The default recipe (Adam 300 epochs with early stopping, then L-BFGS 400 evaluations) to its plateau.
void BM_TrainToPlateau(benchmark::State& state) {
  const auto& d = shape_data();
  LearnerConfig lc;
  TrainerConfig tc;
  tc.checkpoint_every = 0;
  double loss = 0;
  for (auto _ : state) {
    auto learned = train_andp(d.x, d.xdot, d.attractor, lc, tc, nullptr, d.times);
    loss = learned.result.validation_loss;
  }
  state.counters["validation_loss"] = loss;
}
BENCHMARK(BM_TrainToPlateau)->Iterations(1)->Repetitions(3)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
