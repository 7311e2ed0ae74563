// Times to converge from random starts (eval/convergence_times.hpp): against the analytic time of a linear
// field, and the batched state-ANDP path against the one-start path.
#include "andp/eval/convergence_times.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "andp/core/mlp.hpp"
#include "andp/eval/stability_proof.hpp"
#include "andp/eval/statistics.hpp"
#include "andp/methods/andp/andp_model.hpp"

namespace andp {
namespace {

Mat square_data(double half) {
  Mat data(2, 2);
  data << -half, half, -half, half;
  return data;
}

TEST(ConvergenceTimes, LinearFieldMatchesTheAnalyticTime) {
  // xdot = -k (x - x*): |e(t)| = |e0| exp(-k t), so the time to r is ln(|e0| / r) / k.
  struct Linear final : VelocityField {
    Vec target = (Vec(2) << 0.3, -0.2).finished();
    double k = 2.0;
    int state_dim() const override { return 2; }
    int controlled_dim() const override { return 2; }
    void evaluate(const ConstVecRef& x, VecRef v) override { v = -k * (x - target); }
  } field;
  const Mat data = square_data(1);
  ConvergenceTimeConfig cfg;
  cfg.starts = 2000;
  cfg.dt = 0.01;
  cfg.max_time = 20;
  const ConvergenceTimes t = convergence_times(field, data, field.target, cfg);
  const double r = convergence_radius(data, 2, cfg.converge_fraction);
  const Mat starts = sample_starts(data, cfg.box_scale, cfg.starts, cfg.seed);
  std::vector<double> analytic;
  for (int s = 0; s < starts.cols(); ++s)
    analytic.push_back(std::max(0.0, std::log((starts.col(s) - field.target).norm() / r) / field.k));
  EXPECT_EQ(t.starts, 2000);
  EXPECT_EQ(t.not_converged, 0);
  EXPECT_NEAR(t.radius, r, 1e-15);
  EXPECT_NEAR(t.p50, percentile(analytic, 50), 2 * cfg.dt);
  EXPECT_NEAR(t.p99, percentile(analytic, 99), 2 * cfg.dt);
  EXPECT_NEAR(t.max, *std::max_element(analytic.begin(), analytic.end()), 2 * cfg.dt);
  // Too short a time: the percentile counts the starts that did not converge at +inf.
  cfg.max_time = 0.5 * percentile(analytic, 50);
  const ConvergenceTimes short_t = convergence_times(field, data, field.target, cfg);
  EXPECT_GT(short_t.not_converged, cfg.starts / 2);
  EXPECT_TRUE(std::isinf(short_t.p99));
  EXPECT_NE(to_json(short_t).dump().find("\"p99\":null"), std::string::npos);  // +inf is written as null
}

TEST(ConvergenceTimes, BatchedAndpPathMatchesTheFieldPath) {
  for (bool learned : {false, true}) {
    MlpConfig mc;
    mc.layers = {2, 16, 4};
    AndpConfig ac;
    ac.num_systems = 4;
    ac.eps = 0.5;
    ac.learned_metric = learned;
    auto model = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(2));
    std::mt19937_64 rng(9);
    std::normal_distribution<double> g(0.0, 1.0);
    Vec p(model->num_params());
    for (int k = 0; k < p.size(); ++k) p[k] = g(rng);
    model->set_params(p);
    ConvergenceTimeConfig cfg;
    cfg.starts = 300;  // more than one batch of lanes
    cfg.max_time = 6;  // some starts do not make it
    AndpStatePolicy policy(model);
    const ConvergenceTimes a =
        convergence_times(policy, square_data(1), model->attractor(), cfg, certify_matrices(*model).sigma);
    const ConvergenceTimes b =
        convergence_times(std::shared_ptr<const AndpModel>(model), square_data(1), cfg);
    EXPECT_EQ(a.dt, b.dt);
    EXPECT_EQ(a.not_converged, b.not_converged) << "learned " << learned;
    EXPECT_GT(a.not_converged, 0);
    EXPECT_LT(a.not_converged, cfg.starts / 2);
    EXPECT_NEAR(a.p50, b.p50, 1e-9);
    EXPECT_NEAR(a.max, b.max, 1e-9);
    if (std::isfinite(a.p99)) {
      EXPECT_NEAR(a.p99, b.p99, 1e-9);
    }
  }
}

}  // namespace
}  // namespace andp
