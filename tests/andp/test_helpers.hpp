#pragma once
// Shared test utilities: central finite differences of a scalar function of a flat parameter vector.
#include <cstdint>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "andp/core/types.hpp"
#include "andp/core/weight_network.hpp"

namespace andp::test {

// A network's initial parameters plus N(0, 0.1) on every entry, so that no bias is zero and no ReLU sits
// exactly at its kink (finite differences and float-vs-double comparisons need smooth points).
inline Vec perturbed_network_params(const WeightNetwork& net, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Vec p(net.num_params());
  net.init_params(p.data(), rng);
  std::normal_distribution<double> g(0.0, 0.1);
  for (int k = 0; k < p.size(); ++k) p[k] += g(rng);
  return p;
}

inline Vec finite_difference_gradient(const std::function<double(const Vec&)>& f, const Vec& x,
                                      double h = 1e-6) {
  Vec g(x.size());
  Vec xp = x;
  for (int k = 0; k < x.size(); ++k) {
    const double old = xp[k];
    xp[k] = old + h;
    const double fp = f(xp);
    xp[k] = old - h;
    const double fm = f(xp);
    xp[k] = old;
    g[k] = (fp - fm) / (2 * h);
  }
  return g;
}

// Relative error that stays meaningful when both gradients are tiny.
inline double relative_error(const Vec& a, const Vec& b) {
  return (a - b).norm() / std::max(1e-8, std::max(a.norm(), b.norm()));
}

// Runs f and expects std::invalid_argument whose message contains `fragment`.
template <typename F>
void expect_invalid(F&& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument containing \"" << fragment << "\"";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(fragment));
  }
}

}  // namespace andp::test
