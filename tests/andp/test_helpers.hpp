#pragma once
// Shared test utilities: central finite differences of a scalar function of a flat parameter vector.
#include <functional>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "andp/core/velocity_field.hpp"

namespace andp::test {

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
