// Cost of the O(T^2) path metrics on LASA-sized curves (1000 samples, 2-D): DTW and discrete Frechet.
#include <cmath>

#include <benchmark/benchmark.h>

#include "andp/eval/metrics.hpp"

namespace {

// Two smooth, different 2-D curves of n samples each (a spiral into the origin and a perturbed copy).
void make_curves(int n, andp::Mat& a, andp::Mat& b) {
  a.resize(2, n);
  b.resize(2, n);
  for (int t = 0; t < n; ++t) {
    const double s = static_cast<double>(t) / (n - 1);
    const double r = 40.0 * (1.0 - s);
    a.col(t) << r * std::cos(6.0 * s), r * std::sin(6.0 * s);
    b.col(t) << r * std::cos(6.0 * s + 0.3) + 2.0 * std::sin(20.0 * s), r * std::sin(6.0 * s + 0.3);
  }
}

void BM_Dtw(benchmark::State& state) {
  andp::Mat a, b;
  make_curves(static_cast<int>(state.range(0)), a, b);
  for (auto _ : state) benchmark::DoNotOptimize(andp::metrics::dtw(a, b));
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(0));  // DP cells
}
BENCHMARK(BM_Dtw)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_DtwPerPoint(benchmark::State& state) {
  andp::Mat a, b;
  make_curves(static_cast<int>(state.range(0)), a, b);
  for (auto _ : state) benchmark::DoNotOptimize(andp::metrics::dtw_per_point(a, b));
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(0));
}
BENCHMARK(BM_DtwPerPoint)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_Frechet(benchmark::State& state) {
  andp::Mat a, b;
  make_curves(static_cast<int>(state.range(0)), a, b);
  for (auto _ : state) benchmark::DoNotOptimize(andp::metrics::frechet_discrete(a, b));
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(0));
}
BENCHMARK(BM_Frechet)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
