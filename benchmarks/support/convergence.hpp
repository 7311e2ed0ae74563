#pragma once
// The "convergence in useful time" record the 2-D drivers share: the time to converge from random starts
// (andp::convergence_times) relative to the longest demonstration's duration T.
#include <algorithm>

#include <nlohmann/json.hpp>

#include "andp/data/demonstrations.hpp"
#include "andp/eval/certificate.hpp"

namespace andp::bench {

// p50 / p99 / max from `starts` random starts in box_scale x the box of `data`, integrated for at most 10 T;
// the record adds T and the ratios p50 / T, p99 / T (goal: p99 <= 3).
inline nlohmann::json convergence_record(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                                         const DemoSet& demos, int starts, double box_scale, uint64_t seed) {
  double longest = 0;
  for (const auto& d : demos.demos) longest = std::max(longest, d.t[d.samples() - 1] - d.t[0]);
  ConvergenceTimeConfig cfg;
  cfg.starts = starts;
  cfg.box_scale = box_scale;
  cfg.max_time = 10 * longest;
  cfg.seed = seed;
  const ConvergenceTimes ct = convergence_times(model, data, cfg);
  nlohmann::json j = to_json(ct);
  j["longest_demo_seconds"] = longest;
  j["p50_over_longest"] = ct.p50 / longest;
  j["p99_over_longest"] = ct.p99 / longest;
  return j;
}

}  // namespace andp::bench
