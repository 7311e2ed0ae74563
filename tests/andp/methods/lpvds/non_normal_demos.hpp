#pragma once
// Test data of the LPV-DS tests: demos of a stable linear field that only a P != I certifies.
#include <cmath>

#include "andp/core/types.hpp"

namespace andp::lpvds_test {

// Demos of the non-normal linear field xdot = A x~, A = [[-1, 4], [0, -1]]: stable, but A + A^T is
// indefinite, so |x - x*| grows along parts of the motion and only a P != I certifies it. Four demos from
// LASA-sized starts, Euler-exact samples of the closed-form flow, x* = (1, -2).
inline constexpr double kDt = 0.02;
inline const Mat& a_true() {
  static const Mat a = (Mat(2, 2) << -1.0, 4.0, 0.0, -1.0).finished();
  return a;
}
struct Demos {
  Mat x, v;
  Vec attractor;
};
inline const Demos& demos() {
  static const Demos d = [] {
    Demos out;
    out.attractor = (Vec(2) << 1.0, -2.0).finished();
    const double starts[4][2] = {{-30, 25}, {-34, 19}, {-26, 29}, {20, -31}};
    const int n = 300;
    out.x.resize(2, 4 * n);
    out.v.resize(2, 4 * n);
    for (int k = 0; k < 4; ++k)
      for (int t = 0; t < n; ++t) {
        const double s = t * kDt, e = std::exp(-s);
        // x~(s) = e^{-s} [x1 + 4 s x2, x2]
        const Vec xt = (Vec(2) << e * (starts[k][0] + 4 * s * starts[k][1]), e * starts[k][1]).finished();
        out.x.col(k * n + t) = xt + out.attractor;
        out.v.col(k * n + t) = a_true() * xt;
      }
    return out;
  }();
  return d;
}

}  // namespace andp::lpvds_test
