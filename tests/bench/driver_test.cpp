// How the harness splits a driver's jobs into shards (shard_jobs): every job runs exactly once, and with job
// costs a group's jobs stay together where that shortens the longest shard.
#include "support/driver.hpp"

#include <algorithm>
#include <map>
#include <set>

#include <gtest/gtest.h>

namespace andp::bench {
namespace {

std::vector<std::vector<int>> plan(const DriverSpec& spec, int shards) {
  std::vector<std::vector<int>> out;
  for (int i = 0; i < shards; ++i) out.push_back(shard_jobs(spec, i, shards));
  return out;
}

// Every job in exactly one shard, each shard's list increasing.
void expect_partition(const std::vector<std::vector<int>>& shards, int num_jobs) {
  std::vector<int> seen(num_jobs, 0);
  for (const auto& s : shards) {
    EXPECT_TRUE(std::is_sorted(s.begin(), s.end()));
    for (const int k : s) {
      ASSERT_GE(k, 0);
      ASSERT_LT(k, num_jobs);
      ++seen[k];
    }
  }
  for (int k = 0; k < num_jobs; ++k) EXPECT_EQ(seen[k], 1) << "job " << k;
}

// The estimated seconds of one shard: its jobs plus the setup of every group it touches.
double load(const DriverSpec& spec, const std::vector<int>& jobs) {
  double total = 0;
  std::set<std::string> groups;
  for (const int k : jobs) {
    const auto c = spec.job_cost(k);
    total += c.seconds;
    if (groups.insert(c.group).second) total += c.setup_seconds;
  }
  return total;
}

// For each group, on how many shards its jobs run.
std::map<std::string, int> shards_per_group(const DriverSpec& spec,
                                            const std::vector<std::vector<int>>& shards) {
  std::map<std::string, int> count;
  for (const auto& s : shards) {
    std::set<std::string> groups;
    for (const int k : s) groups.insert(spec.job_cost(k).group);
    for (const auto& g : groups) ++count[g];
  }
  return count;
}

TEST(ShardJobs, WithoutCostsShardIRunsTheJobsCongruentToI) {
  DriverSpec spec;
  spec.num_jobs = 7;
  const auto shards = plan(spec, 3);
  EXPECT_EQ(shards[0], (std::vector<int>{0, 3, 6}));
  EXPECT_EQ(shards[1], (std::vector<int>{1, 4}));
  EXPECT_EQ(shards[2], (std::vector<int>{2, 5}));
}

// The quick multi-task run: two interleaved models, one expensive to train. Each shard trains one.
TEST(ShardJobs, TwoModelsOfUnequalCostTrainOnTwoShardsNotBoth) {
  DriverSpec spec;
  spec.num_jobs = 29;
  spec.job_cost = [](int k) {
    return k % 2 == 0 ? DriverSpec::JobCost{"andp", 62, 1.7} : DriverSpec::JobCost{"bc", 13, 1.7};
  };
  const auto shards = plan(spec, 2);
  expect_partition(shards, spec.num_jobs);
  for (const auto& s : shards) {
    std::set<std::string> groups;
    for (const int k : s) groups.insert(spec.job_cost(k).group);
    EXPECT_EQ(groups.size(), 1u);
  }
  // The k % n plan trains both models on each shard: 62 + 13 + 15 x 1.7 on the first.
  EXPECT_LT(std::max(load(spec, shards[0]), load(spec, shards[1])), 62 + 13 + 15 * 1.7 - 10);
}

// The pouring run: five seeds of 120 contiguous jobs each. Each seed is split over at most two shards, and
// the longest shard is far shorter than with k % n (where every shard trains every seed).
TEST(ShardJobs, ContiguousGroupsAreSplitAtMostOnceAndBalanced) {
  DriverSpec spec;
  spec.num_jobs = 600;
  spec.job_cost = [](int k) { return DriverSpec::JobCost{"seed " + std::to_string(k / 120), 62, 1.1}; };
  const auto shards = plan(spec, 2);
  expect_partition(shards, spec.num_jobs);
  int split = 0;
  for (const auto& [g, count] : shards_per_group(spec, shards)) split += count > 1;
  EXPECT_LE(split, 1);
  const double a = load(spec, shards[0]), b = load(spec, shards[1]);
  const double modulo = 5 * 62 + 300 * 1.1;
  EXPECT_LT(std::max(a, b), modulo - 100);
  EXPECT_LT(std::abs(a - b), 62 + 1.1 + 1e-9);  // uneven by at most one setup and one job
}

// The full multi-task run: six seeds of two models, jobs interleaved by seed. Whole groups balance exactly,
// so no model is trained twice.
TEST(ShardJobs, ManyGroupsGoWholeToTheLeastLoadedShard) {
  DriverSpec spec;
  spec.num_jobs = 6 * 50;
  spec.job_cost = [](int k) {
    const int seed = k % 6, job = k / 6;
    return job < 26 ? DriverSpec::JobCost{"andp" + std::to_string(seed), 56, 1.5}
                    : DriverSpec::JobCost{"bc" + std::to_string(seed), 18, 1.5};
  };
  const auto shards = plan(spec, 2);
  expect_partition(shards, spec.num_jobs);
  for (const auto& [g, count] : shards_per_group(spec, shards)) EXPECT_EQ(count, 1) << g;
  EXPECT_NEAR(load(spec, shards[0]), load(spec, shards[1]), 1e-9);
}

TEST(ShardJobs, MoreShardsThanJobsLeavesSomeEmptyAndRunsEveryJobOnce) {
  DriverSpec spec;
  spec.num_jobs = 3;
  spec.job_cost = [](int k) { return DriverSpec::JobCost{std::to_string(k), 5, 1}; };
  const auto shards = plan(spec, 5);
  expect_partition(shards, spec.num_jobs);
  int empty = 0;
  for (const auto& s : shards) empty += s.empty();
  EXPECT_EQ(empty, 2);
}

TEST(ShardJobs, ANegativeCostIsAProgrammingErrorThatNamesTheJob) {
  DriverSpec spec;
  spec.name = "demo";
  spec.num_jobs = 2;
  spec.job_cost = [](int k) { return DriverSpec::JobCost{"g", 0, k == 1 ? -1.0 : 1.0}; };
  try {
    shard_jobs(spec, 0, 2);
    FAIL() << "no error";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("demo: job 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace andp::bench
