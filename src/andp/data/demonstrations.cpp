#include "andp/data/demonstrations.hpp"

#include <algorithm>
#include <stdexcept>

#include "andp/data/demo_text.hpp"

namespace andp {
namespace {

using detail::format_double;
using detail::samples_word;
using detail::set_name;

void controlled_dim_check(const DemoSet& set, int controlled_dim, const char* fn) {
  if (controlled_dim < 1 || controlled_dim > set.state_dim())
    throw std::invalid_argument(std::string(fn) + ": controlled_dim " + std::to_string(controlled_dim) +
                                " is outside 1.." + std::to_string(set.state_dim()) +
                                " (the state dimension of " + set_name(set) + ")");
}

// Weights such that f'(s) ~= wa (f(a) - f(b)) + wc (f(c) - f(b)): derivative at s of the quadratic through
// (a, f(a)), (b, f(b)), (c, f(c)). Exact for quadratics, O(h^2) otherwise, for any spacing. Written on
// differences so that a motionless stretch gives exactly zero velocity.
void quadratic_derivative_weights(double a, double b, double c, double s, double& wa, double& wc) {
  wa = ((s - b) + (s - c)) / ((a - b) * (a - c));
  wc = ((s - a) + (s - b)) / ((c - a) * (c - b));
}

}  // namespace

int DemoSet::total_samples() const {
  int n = 0;
  for (const auto& d : demos) n += d.samples();
  return n;
}

void estimate_velocities(DemoSet& set, int controlled_dim, const VelocityConfig& cfg) {
  controlled_dim_check(set, controlled_dim, "estimate_velocities");
  if (cfg.smoothing_window < 1 || cfg.smoothing_window % 2 == 0)
    throw std::invalid_argument("estimate_velocities: smoothing_window " +
                                std::to_string(cfg.smoothing_window) + " must be odd and >= 1");
  if (!(cfg.trim_speed_fraction >= 0.0 && cfg.trim_speed_fraction < 1.0))
    throw std::invalid_argument("estimate_velocities: trim_speed_fraction " +
                                format_double(cfg.trim_speed_fraction) + " must be in [0, 1)");
  const int dc = controlled_dim;
  for (auto& demo : set.demos) {
    const std::string where = set_name(set) + ": demo " + std::to_string(demo.id) + ": ";
    const int T = demo.samples();
    if (T < 2) throw std::runtime_error(where + "has " + samples_word(T) + "; at least 2 are needed");
    if (demo.x.rows() != set.state_dim() || demo.x.cols() != T)
      throw std::runtime_error(where + "x has the wrong size for " + samples_word(T));

    Mat p = demo.x.topRows(dc);
    if (cfg.smoothing_window > 1) {
      const Mat raw = p;
      for (int j = 0; j < T; ++j) {
        const int half = std::min({cfg.smoothing_window / 2, j, T - 1 - j});
        p.col(j) = raw.middleCols(j - half, 2 * half + 1).rowwise().mean();
      }
    }

    const Vec& t = demo.t;
    Mat v(dc, T);
    if (T == 2) {
      v.col(0) = (p.col(1) - p.col(0)) / (t[1] - t[0]);
      v.col(1) = v.col(0);
    } else {
      double wa = 0.0, wc = 0.0;
      for (int j = 0; j < T; ++j) {
        const int c = std::clamp(j, 1, T - 2);  // centre of the three samples used
        quadratic_derivative_weights(t[c - 1], t[c], t[c + 1], t[j], wa, wc);
        v.col(j) = wa * (p.col(c - 1) - p.col(c)) + wc * (p.col(c + 1) - p.col(c));
      }
    }
    if (!v.allFinite()) throw std::runtime_error(where + "non-finite velocity (time steps too small?)");

    if (cfg.trim_motionless) {
      const Vec speed = v.colwise().norm().transpose();
      const double peak = speed.maxCoeff();
      if (!(peak > 0.0))
        throw std::runtime_error(where + "never moves (peak speed 0); cannot trim motionless samples");
      const double threshold = cfg.trim_speed_fraction * peak;
      int first = 0;
      while (speed[first] < threshold) ++first;
      int last = T - 1;
      while (speed[last] < threshold) --last;
      // Keep one sample either side: where the motion starts and where it stops (the attractor end).
      const int begin = std::max(0, first - 1);
      const int end = std::min(T - 1, last + 1);
      const int n = end - begin + 1;
      if (n < 2)
        throw std::runtime_error(where + "trimming motionless samples would leave " + samples_word(n) +
                                 "; at least 2 are needed");
      if (n != T) {
        demo.t = Vec(t.segment(begin, n));
        demo.x = Mat(demo.x.middleCols(begin, n));
        v = Mat(v.middleCols(begin, n));
        if (!demo.images.empty())
          demo.images = std::vector<std::string>(demo.images.begin() + begin, demo.images.begin() + end + 1);
        for (auto& column : demo.extra_images)
          if (!column.empty())
            column = std::vector<std::string>(column.begin() + begin, column.begin() + end + 1);
      }
    }
    if (cfg.zero_final_velocity) v.col(v.cols() - 1).setZero();
    demo.xdot = std::move(v);
  }
}

TrainingData stack(const DemoSet& set, int controlled_dim, const std::vector<int>& demo_indices) {
  controlled_dim_check(set, controlled_dim, "stack");
  const int n_demos = static_cast<int>(set.demos.size());
  int M = 0;
  for (const int k : demo_indices) {
    if (k < 0 || k >= n_demos)
      throw std::invalid_argument("stack: demo index " + std::to_string(k) + " is outside 0.." +
                                  std::to_string(n_demos - 1) + " (" + set_name(set) + ")");
    const Demonstration& demo = set.demos[k];
    if (demo.xdot.rows() != controlled_dim || demo.xdot.cols() != demo.samples())
      throw std::runtime_error(
          set_name(set) + ": demo " + std::to_string(demo.id) + " has xdot " +
          std::to_string(demo.xdot.rows()) + " x " + std::to_string(demo.xdot.cols()) + ", expected " +
          std::to_string(controlled_dim) + " x " + std::to_string(demo.samples()) +
          ": velocities not estimated for this controlled_dim (call estimate_velocities)");
    if (demo.x.rows() != set.state_dim() || demo.x.cols() != demo.samples())
      throw std::runtime_error(set_name(set) + ": demo " + std::to_string(demo.id) +
                               ": x has the wrong size");
    M += demo.samples();
  }
  if (M == 0) throw std::runtime_error(set_name(set) + ": no samples to stack");
  TrainingData data;
  data.x.resize(set.state_dim(), M);
  data.xdot.resize(controlled_dim, M);
  data.demo_of_sample.reserve(M);
  int m = 0;
  for (const int k : demo_indices) {
    const Demonstration& demo = set.demos[k];
    const int T = demo.samples();
    data.x.middleCols(m, T) = demo.x;
    data.xdot.middleCols(m, T) = demo.xdot;
    data.demo_of_sample.insert(data.demo_of_sample.end(), T, k);
    m += T;
  }
  return data;
}

TrainingData stack(const DemoSet& set, int controlled_dim) {
  std::vector<int> all(set.demos.size());
  for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
  return stack(set, controlled_dim, all);
}

Vec mean_final_point(const DemoSet& set, int controlled_dim) {
  controlled_dim_check(set, controlled_dim, "mean_final_point");
  if (set.demos.empty()) throw std::runtime_error(set_name(set) + ": no demonstrations for mean_final_point");
  Vec mean = Vec::Zero(controlled_dim);
  for (const auto& demo : set.demos) {
    if (demo.x.cols() == 0 || demo.x.rows() != set.state_dim())
      throw std::runtime_error(set_name(set) + ": demo " + std::to_string(demo.id) + " has no samples");
    mean += demo.x.col(demo.x.cols() - 1).head(controlled_dim);
  }
  return mean / static_cast<double>(set.demos.size());
}

}  // namespace andp
