#include "andp/eval/statistics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "andp/test_helpers.hpp"

namespace {

using ::testing::HasSubstr;
constexpr double kInf = std::numeric_limits<double>::infinity();

using andp::test::expect_invalid;

TEST(Percentile, PaperPouringNumbers) {
  // The paper's pouring success rates: quartiles 67.5 / 100 / 100 under numpy's default ("linear").
  const std::vector<double> v{90, 100, 50, 60, 100, 100, 100, 30, 100, 100};
  EXPECT_DOUBLE_EQ(andp::percentile(v, 25), 67.5);
  EXPECT_DOUBLE_EQ(andp::percentile(v, 50), 100.0);
  EXPECT_DOUBLE_EQ(andp::percentile(v, 75), 100.0);
  const andp::Summary s = andp::summarize(v);
  EXPECT_DOUBLE_EQ(s.p25, 67.5);
  EXPECT_DOUBLE_EQ(s.median, 100.0);
  EXPECT_DOUBLE_EQ(s.p75, 100.0);
  EXPECT_DOUBLE_EQ(s.mean, 83.0);
  EXPECT_DOUBLE_EQ(s.min, 30.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  EXPECT_EQ(s.count, 10);
}

TEST(Percentile, LinearInterpolationBetweenClosestRanks) {
  // numpy.percentile([4, 1, 3, 2], p) for p = 0, 10, 50, 90, 100: 1, 1.3, 2.5, 3.7, 4.
  const std::vector<double> v{4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(andp::percentile(v, 0), 1.0);
  EXPECT_DOUBLE_EQ(andp::percentile(v, 10), 1.3);
  EXPECT_DOUBLE_EQ(andp::percentile(v, 50), 2.5);
  EXPECT_DOUBLE_EQ(andp::percentile(v, 90), 3.7);
  EXPECT_DOUBLE_EQ(andp::percentile(v, 100), 4.0);
  EXPECT_DOUBLE_EQ(andp::percentile({7.5}, 33), 7.5);
  // Odd count: the median is the middle value.
  EXPECT_DOUBLE_EQ(andp::percentile({5, -1, 2}, 50), 2.0);
}

TEST(Percentile, InfinityRanksLast) {
  // Two of five rollouts never converge: times 1, 2, 3, inf, inf.
  const std::vector<double> t{kInf, 2, 1, kInf, 3};
  EXPECT_DOUBLE_EQ(andp::percentile(t, 25), 2.0);  // on a finite rank
  EXPECT_DOUBLE_EQ(andp::percentile(t, 50), 3.0);
  EXPECT_EQ(andp::percentile(t, 60), kInf);  // between 3 and inf
  EXPECT_EQ(andp::percentile(t, 75), kInf);  // on an inf rank
  EXPECT_EQ(andp::percentile(t, 90), kInf);  // between inf and inf, where inf - inf would be NaN
  EXPECT_EQ(andp::percentile(t, 100), kInf);
  const andp::Summary s = andp::summarize(t);
  EXPECT_EQ(s.mean, kInf);
  EXPECT_EQ(s.max, kInf);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_EQ(s.p75, kInf);
  EXPECT_DOUBLE_EQ(andp::percentile({-kInf, 0, 1}, 25), -kInf);
}

TEST(Percentile, RejectsNaNEmptyAndBadP) {
  expect_invalid([] { andp::percentile({1, std::nan(""), 3}, 50); }, "percentile: value 1 is NaN");
  expect_invalid([] { andp::percentile({}, 50); }, "percentile: no values");
  expect_invalid([] { andp::percentile({1, 2}, 101); }, "outside [0, 100]");
  expect_invalid([] { andp::percentile({1, 2}, -0.5); }, "outside [0, 100]");
  expect_invalid([] { andp::percentile({1, 2}, std::nan("")); }, "outside [0, 100]");
  expect_invalid([] { andp::summarize({}); }, "summarize: no values");
  expect_invalid([] { andp::summarize({std::nan("")}); }, "summarize: value 0 is NaN");
}

}  // namespace
