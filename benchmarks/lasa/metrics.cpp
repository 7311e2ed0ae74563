#include "lasa/lasa_driver.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "andp/eval/evaluation.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"

namespace andp::bench::lasa_driver {
namespace {

// DTWD with the stop rule of ds-opt's Simulation.m: the test demos' Euler rollouts (from sample 20, dt 0.01
// s) run together and end together once every velocity component of every rollout has been below 0.1 for the
// last 4 steps, or after 2998 steps; the mean over the demos of the raw DTW of each path against its demo.
// A rollout that stalls far from the target ends there (the DTWD column, lpvds_dtwd, runs it on).
double dsopt_dtwd(VelocityField& policy, const DemoSet& test) {
  constexpr double kDt = 0.01, kTol = 0.1;
  constexpr int kMaxSteps = 3000;
  const int n = static_cast<int>(test.demos.size());
  const int d = policy.state_dim(), demo_d = demo_dim(policy);  // a DMP's state is lifted (rollout_start)
  std::vector<Mat> path(n, Mat(d, kMaxSteps));
  std::vector<double> slow_steps;  // per step: the largest |velocity component| over the rollouts
  Vec x(d), v(policy.controlled_dim());
  for (int k = 0; k < n; ++k)
    path[k].col(0) = rollout_start(policy, test.demos[k].x.col(std::min(19, test.demos[k].samples() - 1)));
  int points = 1;
  for (int i = 1;; ++i) {  // i as in the MATLAB loop: velocity i at point i, then point i + 1
    double fastest = 0;
    for (int k = 0; k < n; ++k) {
      x = path[k].col(i - 1);
      policy.evaluate(x, v);
      if (!v.allFinite()) return std::numeric_limits<double>::infinity();
      fastest = std::max(fastest, v.head(demo_d).cwiseAbs().maxCoeff());
      if (i < kMaxSteps) {
        path[k].col(i) = x;
        path[k].col(i).head(v.size()) += kDt * v;
      }
    }
    slow_steps.push_back(fastest);
    const bool still = i > 3 && *std::max_element(slow_steps.end() - 4, slow_steps.end()) < kTol;
    if (still || i > kMaxSteps - 2) {
      points = i;  // the point after the last velocity is dropped
      break;
    }
  }
  double dtwd = 0;
  for (int k = 0; k < n; ++k)
    dtwd += metrics::dtw(path[k].topLeftCorner(demo_d, points), test.demos[k].x) / n;
  return dtwd;
}

// LPV-DS DTWD: Euler rollout from sample 20 of each test demo, dt 0.01 s, <= 3000 steps, stopping within 0.1
// of the target; +inf (and blew_up set) if a rollout blows up.
double lpvds_dtwd(VelocityField& policy, const DemoSet& test, bool& blew_up) {
  double dtwd = 0;
  RolloutConfig rc;
  rc.dt = 0.01;
  rc.max_steps = 3000;
  rc.stop_radius = 0.1;
  for (const auto& demo : test.demos) {
    const int start = std::min(19, demo.samples() - 1);
    try {
      const Rollout r = rollout(policy, demo.x.col(start), rc);
      dtwd += metrics::dtw(r.x.topRows(demo.x.rows()), demo.x) / static_cast<double>(test.demos.size());
    } catch (const std::runtime_error&) {
      dtwd = std::numeric_limits<double>::infinity();
      blew_up = true;
    }
  }
  return dtwd;
}

// The velocity metrics of evaluate_on_demos (non-zero demo velocities only) for a policy whose rollout blew
// up; its rollout metrics are +inf.
nlohmann::json metrics_without_rollouts(VelocityField& policy, const DemoSet& test) {
  const int n = static_cast<int>(test.demos.size());
  double e = 0, rmse = 0, edot = 0;
  Vec out(2);
  for (const auto& demo : test.demos) {
    std::vector<int> moving;
    for (int k = 0; k < demo.samples(); ++k)
      if (demo.xdot.col(k).norm() > 0) moving.push_back(k);
    Mat v(2, moving.size()), p(2, moving.size());
    for (size_t k = 0; k < moving.size(); ++k) {
      policy.evaluate(demo.x.col(moving[k]), out);
      v.col(k) = demo.xdot.col(moving[k]);
      p.col(k) = out;
    }
    e += metrics::seds_error(v, p) / n;
    rmse += metrics::lpvds_rmse(v, p) / n;
    edot += metrics::cosine_error(v, p) / n;
  }
  const double inf = std::numeric_limits<double>::infinity();
  return {{"seds_error", e},
          {"velocity_rmse", rmse},
          {"cosine_error", edot},
          {"dtw_per_point", inf},
          {"final_distance", inf}};
}

}  // namespace

TestMetrics score_on_test(VelocityField& policy, const DemoSet& test, const Vec& attractor) {
  // Shared metrics (evaluation.hpp): velocity errors at the test states, rollout from each demo's start. A
  // rollout that blows up to Inf/NaN (behaviour cloning can) makes rollout() throw: its rollout metrics are
  // then +inf and the velocity metrics are computed here the same way.
  TestMetrics m;
  try {
    const EvaluationReport ev = evaluate_on_demos(policy, test, attractor, EvaluationConfig{});
    m.mean = to_json(ev).at("mean");
    m.converged = ev.converged;
    if (dynamic_cast<const LiftedField*>(&policy))  // a DMP has no velocity at a state: not applicable
      for (const char* key : {"seds_error", "velocity_rmse", "cosine_error"}) m.mean[key] = kNotApplicable;
  } catch (const std::runtime_error&) {
    m.blew_up = true;
    m.mean = metrics_without_rollouts(policy, test);
  }
  m.dtwd = lpvds_dtwd(policy, test, m.blew_up);
  m.dtwd_dsopt = m.blew_up ? std::numeric_limits<double>::infinity() : dsopt_dtwd(policy, test);
  return m;
}

}  // namespace andp::bench::lasa_driver
