#include "andp/eval/convergence_times.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "andp/eval/batch_stepper.hpp"
#include "andp/eval/stability_proof.hpp"
#include "andp/eval/statistics.hpp"

namespace andp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Validation, radius, step and horizon of convergence_times.
ConvergenceTimes convergence_setup(int state_dim, int controlled_dim, const Mat& data, const Vec& attractor,
                                   const ConvergenceTimeConfig& cfg, double sigma, long long& steps) {
  if (data.rows() != state_dim || data.cols() < 1)
    throw std::invalid_argument("convergence_times: data must be d x M");
  if (attractor.size() != controlled_dim)
    throw std::invalid_argument("convergence_times: attractor must have d_c entries");
  if (cfg.starts < 1) throw std::invalid_argument("convergence_times: starts must be >= 1");
  if (!(cfg.max_time > 0) || !std::isfinite(cfg.max_time))
    throw std::invalid_argument("convergence_times: max_time must be finite and > 0");
  if (cfg.dt < 0 || !std::isfinite(cfg.dt)) throw std::invalid_argument("convergence_times: dt must be >= 0");
  ConvergenceTimes out;
  out.starts = cfg.starts;
  out.radius = convergence_radius(data, controlled_dim, cfg.converge_fraction);
  out.dt = cfg.dt > 0 ? cfg.dt : (sigma > 0 && std::isfinite(sigma) ? kStepResolution / sigma : 0.01);
  steps = std::max(1LL, static_cast<long long>(std::ceil(cfg.max_time / out.dt - 1e-9)));
  out.max_time = static_cast<double>(steps) * out.dt;
  return out;
}

ConvergenceTimes run_convergence(BatchStepper& stepper, int dc, const Mat& data, const Vec& attractor,
                                 const ConvergenceTimeConfig& cfg, ConvergenceTimes out, long long steps,
                                 std::chrono::steady_clock::time_point t0) {
  const Mat starts = sample_starts(data, cfg.box_scale, cfg.starts, cfg.seed);
  std::vector<double> times(cfg.starts, kInf);
  const int lanes = std::max(1, std::min(stepper.lanes(), cfg.starts));
  Mat x(data.rows(), lanes);
  std::vector<int> start_of(lanes);
  std::vector<long long> step_of(lanes);
  std::vector<double> dist_of(lanes);
  int next_start = 0;
  const auto load = [&](int lane) {
    while (next_start < cfg.starts) {
      const int s = next_start++;
      const double dist = (starts.col(s).head(dc) - attractor).norm();
      if (dist < out.radius) {
        times[s] = 0;
        continue;
      }
      x.col(lane) = starts.col(s);
      start_of[lane] = s;
      step_of[lane] = 0;
      dist_of[lane] = dist;
      return true;
    }
    return false;
  };
  int active = 0;
  while (active < lanes && load(active)) ++active;
  while (active > 0) {
    stepper.step(x, active, out.dt);
    for (int lane = active - 1; lane >= 0; --lane) {
      const long long k = step_of[lane]++;
      bool done = false;
      if (!x.col(lane).allFinite()) {
        ++out.diverged;
        done = true;
      } else {
        const double dist = dist_of[lane], next = (x.col(lane).head(dc) - attractor).norm();
        if (next < out.radius) {
          // Where in the step |e| crossed r, assuming |e| decays exponentially across it.
          const double frac =
              next > 0 && dist > next ? std::log(dist / out.radius) / std::log(dist / next) : 1.0;
          times[start_of[lane]] = (static_cast<double>(k) + std::clamp(frac, 0.0, 1.0)) * out.dt;
          done = true;
        }
        dist_of[lane] = next;
        done = done || step_of[lane] >= steps;
      }
      if (!done || load(lane)) continue;
      --active;
      if (lane != active) {
        x.col(lane) = x.col(active);
        start_of[lane] = start_of[active];
        step_of[lane] = step_of[active];
        dist_of[lane] = dist_of[active];
      }
    }
  }
  for (double t : times) {
    if (std::isfinite(t))
      out.max = std::max(out.max, t);
    else
      ++out.not_converged;
  }
  out.p50 = percentile(times, 50);
  out.p99 = percentile(times, 99);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

ConvergenceTimes convergence_times(VelocityField& field, const Mat& data, const Vec& attractor,
                                   const ConvergenceTimeConfig& cfg, double sigma) {
  const auto t0 = std::chrono::steady_clock::now();
  long long steps = 0;
  const ConvergenceTimes out =
      convergence_setup(field.state_dim(), field.controlled_dim(), data, attractor, cfg, sigma, steps);
  FieldStepper stepper(field, cfg.integrator);
  return run_convergence(stepper, field.controlled_dim(), data, attractor, cfg, out, steps, t0);
}

ConvergenceTimes convergence_times(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                                   const ConvergenceTimeConfig& cfg) {
  const auto t0 = std::chrono::steady_clock::now();
  const AndpModel& m = *model;
  if (m.network().input_dim() != m.config().state_dim)
    throw std::invalid_argument(
        "convergence_times: the model's network does not see the state (image ANDP?)");
  long long steps = 0;
  const ConvergenceTimes out = convergence_setup(m.config().state_dim, m.config().controlled_dim, data,
                                                 m.attractor(), cfg, certify_matrices(m).sigma, steps);
  AndpStepper stepper(m, cfg.integrator, kAndpLanes);
  return run_convergence(stepper, m.config().controlled_dim, data, m.attractor(), cfg, out, steps, t0);
}

nlohmann::json to_json(const ConvergenceTimes& c) {
  // A percentile at +inf (too many starts did not converge) is written as null.
  return {{"starts", c.starts},     {"not_converged", c.not_converged},
          {"diverged", c.diverged}, {"p50", c.p50},
          {"p99", c.p99},           {"max", c.max},
          {"radius", c.radius},     {"dt", c.dt},
          {"max_time", c.max_time}, {"seconds", c.seconds}};
}

std::string to_text(const ConvergenceTimes& c) {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "time to converge (|x_c - x*| < " << c.radius << ") from " << c.starts << " random starts, dt "
     << c.dt << " s, max " << c.max_time << " s: p50 " << c.p50 << " s, p99 " << c.p99 << " s, max " << c.max
     << " s, not converged " << c.not_converged << " (diverged " << c.diverged << ")\n";
  return os.str();
}

}  // namespace andp
