// SEDS baseline cost: the fit (k-means++ + EM + 1000 L-BFGS evaluations, K = 6) on 4 demos x 1000 samples of
// a curved 2-D motion, at full rate and subsampled x2 (LPV-DS protocol) and x10 (CLF-DM protocol), and one
// policy evaluation (the control-loop call).
#include <cmath>
#include <memory>

#include <benchmark/benchmark.h>

#include "andp/eval/metrics.hpp"
#include "andp/methods/seds/seds.hpp"

namespace {

andp::Vec spiral_field(const andp::Vec& x) {
  const double w = 1.5 * std::exp(-x.squaredNorm() / 800.0);
  andp::Vec f(2);
  f << -x[0] - w * x[1], -x[1] + w * x[0];
  return 2.0 * f;
}

// 4 demos x 1000 samples into the origin (RK4, dt = 0.004 s), every `step`-th sample kept.
void make_demos(int step, andp::Mat& x, andp::Mat& v) {
  const double starts[4][2] = {{-30, 25}, {-34, 19}, {-26, 29}, {-31, 31}};
  const int t_len = 1000, per = (t_len + step - 1) / step;
  const double dt = 0.004;
  x.resize(2, 4 * per);
  v.resize(2, 4 * per);
  for (int d = 0; d < 4; ++d) {
    andp::Vec s = (andp::Vec(2) << starts[d][0], starts[d][1]).finished();
    for (int t = 0; t < t_len; ++t) {
      if (t % step == 0) {
        x.col(d * per + t / step) = s;
        v.col(d * per + t / step) = spiral_field(s);
      }
      const andp::Vec k1 = spiral_field(s), k2 = spiral_field(s + 0.5 * dt * k1),
                      k3 = spiral_field(s + 0.5 * dt * k2), k4 = spiral_field(s + dt * k3);
      s += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
}

void BM_SedsFit(benchmark::State& state) {
  andp::Mat x, v;
  make_demos(static_cast<int>(state.range(0)), x, v);
  const andp::Vec attractor = andp::Vec::Zero(2);
  andp::SedsConfig cfg;  // K = 6, 100 EM iterations, 1000 evaluations
  andp::SedsResult res;
  double err = 0;
  for (auto _ : state) {
    const andp::SedsModel m = andp::SedsModel::fit(x, v, attractor, cfg, &res);
    state.PauseTiming();
    err = andp::metrics::seds_error(v, m.predict(x));
    state.ResumeTiming();
  }
  state.counters["samples"] = static_cast<double>(x.cols());
  state.counters["evaluations"] = res.evaluations;
  state.counters["seds_error"] = err;
  state.counters["mse"] = res.final_mse;
}
BENCHMARK(BM_SedsFit)->Arg(1)->Arg(2)->Arg(10)->ArgName("subsample")->Unit(benchmark::kMillisecond);

void BM_SedsEvaluate(benchmark::State& state) {
  andp::Mat x, v;
  make_demos(10, x, v);
  andp::SedsConfig cfg;
  cfg.components = static_cast<int>(state.range(0));
  auto model =
      std::make_shared<andp::SedsModel>(andp::SedsModel::fit(x, v, andp::Vec::Zero(2), cfg, nullptr));
  andp::SedsPolicy policy(model);
  andp::Vec s = x.col(3), out(2);
  for (auto _ : state) {
    policy.evaluate(s, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_SedsEvaluate)->Arg(6)->ArgName("components")->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
