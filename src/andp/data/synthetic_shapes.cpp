#include "andp/data/synthetic_shapes.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace andp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Base path p(u) and dp/du; u = remaining fraction of the path, p(0) = (0, 0) exactly.
using PathFn = void (*)(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp);

struct Shape {
  const char* name;
  PathFn path;
  bool monotone;
};

void line(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp) {
  dp << -45.0, 30.0;
  p = u * dp;
}

void angle(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp) {
  const Eigen::Vector2d start(-45.0, 40.0), corner(-45.0, -5.0);
  p = u * u * start + 2.0 * u * (1.0 - u) * corner;
  dp = 2.0 * u * start + 2.0 * (1.0 - 2.0 * u) * corner;
}

void sine(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp) {
  const double a = 15.0, k = 3.0 * kPi;  // 1.5 periods, amplitude decaying towards the goal
  p << -45.0 * u, a * u * std::sin(k * u);
  dp << -45.0, a * std::sin(k * u) + a * u * k * std::cos(k * u);
}

void s_shape(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp) {
  const double k = 2.0 * kPi;
  p << -25.0 * std::sin(k * u), 45.0 * u;
  dp << -25.0 * k * std::cos(k * u), 45.0;
}

void c_shape(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp) {
  // rx^2 <= 2 ry^2 keeps the distance to the origin monotone.
  const double rx = 30.0, ry = 22.5;
  p << -rx * std::sin(kPi * u), ry * (1.0 - std::cos(kPi * u));
  dp << -rx * kPi * std::cos(kPi * u), ry * kPi * std::sin(kPi * u);
}

void spiral(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp) {
  const double r = 45.0, turns = 2.25, phase0 = 0.5 * kPi;
  const double a = phase0 + 2.0 * kPi * turns * u;
  const double da = 2.0 * kPi * turns;
  p << r * u * std::cos(a), r * u * std::sin(a);
  dp << r * std::cos(a) - r * u * da * std::sin(a), r * std::sin(a) + r * u * da * std::cos(a);
}

const std::vector<Shape>& shapes() {
  static const std::vector<Shape> all = {{"line", line, true},       {"angle", angle, true},
                                         {"sine", sine, true},       {"s_shape", s_shape, false},
                                         {"c_shape", c_shape, true}, {"spiral", spiral, true}};
  return all;
}

const Shape& find_shape(const std::string& name) {
  for (const auto& s : shapes())
    if (name == s.name) return s;
  std::string list;
  for (const auto& s : shapes()) list += (list.empty() ? "" : ", ") + std::string(s.name);
  throw std::invalid_argument("unknown synthetic shape '" + name + "'; known shapes: " + list);
}

// Box-Muller on the raw engine output: std::normal_distribution differs between standard libraries, the
// engine does not, so the shapes are the same everywhere for a seed.
class ClippedNormal {
 public:
  explicit ClippedNormal(uint64_t seed) : rng_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    const double n = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
    return std::clamp(n, -2.0, 2.0);
  }

 private:
  std::mt19937_64 rng_;
};

}  // namespace

std::vector<std::string> synthetic_shape_names() {
  std::vector<std::string> names;
  for (const auto& s : shapes()) names.emplace_back(s.name);
  return names;
}

bool synthetic_shape_is_monotone(const std::string& name) { return find_shape(name).monotone; }

DemoSet make_synthetic_shape(const ShapeConfig& cfg) {
  const Shape& shape = find_shape(cfg.name);
  if (cfg.demos < 1) throw std::invalid_argument("make_synthetic_shape: demos must be >= 1");
  if (cfg.samples < 3) throw std::invalid_argument("make_synthetic_shape: samples must be >= 3");
  if (!(cfg.duration > 0.0 && std::isfinite(cfg.duration)))
    throw std::invalid_argument("make_synthetic_shape: duration must be positive and finite");
  if (!(cfg.variation >= 0.0 && cfg.variation <= 0.25))
    throw std::invalid_argument("make_synthetic_shape: variation must be in [0, 0.25]");

  DemoSet set;
  set.state_names = {"x", "y"};
  set.source = "synthetic:" + cfg.name + ":seed=" + std::to_string(cfg.seed);
  ClippedNormal normal(cfg.seed);
  const double v = cfg.variation;
  const int T = cfg.samples;
  for (int k = 0; k < cfg.demos; ++k) {
    const double scale = 1.0 + v * normal();
    const double rot = v * normal();
    const Eigen::Vector2d offset(30.0 * v * normal(), 30.0 * v * normal());
    const double duration = cfg.duration * (1.0 + v * normal());
    const double skew = 2.0 * v * normal();  // |skew| <= 1 keeps w monotone
    Eigen::Matrix2d R;
    R << std::cos(rot), -std::sin(rot), std::sin(rot), std::cos(rot);
    const Eigen::Matrix2d SR = scale * R;

    Demonstration demo;
    demo.id = k + 1;
    demo.t.resize(T);
    demo.x.resize(2, T);
    demo.xdot.resize(2, T);
    Eigen::Vector2d p, dp;
    for (int j = 0; j < T; ++j) {
      const double tau = static_cast<double>(j) / (T - 1);  // exactly 1 at the last sample
      const double w = tau + skew * tau * (1.0 - tau);
      const double dw = 1.0 + skew * (1.0 - 2.0 * tau);
      const double sigma = w * w * w * (10.0 - 15.0 * w + 6.0 * w * w);
      const double dsigma = 30.0 * w * w * (1.0 - w) * (1.0 - w);
      const double u = 1.0 - sigma;  // exactly 0 at the last sample
      shape.path(u, p, dp);
      const double du_dt = -dsigma * dw / duration;
      demo.t[j] = tau * duration;
      demo.x.col(j) = SR * p + u * u * offset;
      demo.xdot.col(j) = (SR * dp + 2.0 * u * offset) * du_dt;
    }
    set.demos.push_back(std::move(demo));
  }
  return set;
}

}  // namespace andp
