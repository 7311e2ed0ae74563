#include "andp/eval/check_starts.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace andp {

namespace {

// box_scale x the data's bounding box about its centre; a degenerate extent gets a small box.
struct StartBox {
  Vec centre, half;
};

StartBox start_box(const Mat& data, double box_scale) {
  const Vec lo = data.rowwise().minCoeff(), hi = data.rowwise().maxCoeff();
  const double extent = (hi - lo).norm();
  return {0.5 * (lo + hi), (0.5 * box_scale * (hi - lo)).cwiseMax(1e-3 * std::max(extent, 1e-12))};
}

}  // namespace

Mat sample_starts(const Mat& data, double box_scale, int count, uint64_t seed) {
  if (data.cols() < 1) throw std::invalid_argument("sample_starts: data has no columns");
  if (count < 0) throw std::invalid_argument("sample_starts: count must be >= 0");
  const StartBox box = start_box(data, box_scale);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat x(data.rows(), count);
  for (int s = 0; s < count; ++s)
    for (int k = 0; k < x.rows(); ++k) x(k, s) = box.centre[k] + box.half[k] * u(rng);
  return x;
}

double convergence_radius(const Mat& data, int controlled_dim, double converge_fraction) {
  return converge_fraction *
         (data.rowwise().maxCoeff() - data.rowwise().minCoeff()).head(controlled_dim).norm();
}

double farthest_start(const Mat& data, const Vec& attractor, double box_scale) {
  const int dc = static_cast<int>(attractor.size());
  if (data.rows() < dc || data.cols() < 1)
    throw std::invalid_argument("farthest_start: data must be d x M, d >= d_c");
  const StartBox box = start_box(data, box_scale);
  // The farthest corner takes, per coordinate, the side farther from the attractor.
  double r2 = 0;
  for (int k = 0; k < dc; ++k) {
    const double far = std::abs(box.centre[k] - attractor[k]) + box.half[k];
    r2 += far * far;
  }
  return std::sqrt(r2);
}

}  // namespace andp
