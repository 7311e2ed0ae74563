#include "andp/eval/certificate.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/eval/statistics.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Substep counts tried on a step whose V increase exceeds the tolerance, coarsest first.
constexpr int kRefinements[] = {16, 256};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

const char* name(Integrator i) { return i == Integrator::kEuler ? "Euler" : "RK4"; }

}  // namespace

namespace {
// Part (a) for systems xdot = A_i (x* - x) in the metric R (any method of that form).
MatrixCertificate certify_systems(const std::vector<Mat>& systems, const Mat& metric) {
  MatrixCertificate c;
  c.mu = kInf;
  for (const Mat& a : systems) {
    const Mat sym = a + a.transpose();
    const double lmin = Eigen::SelfAdjointEigenSolver<Mat>(sym).eigenvalues().minCoeff();
    const double norm = Eigen::JacobiSVD<Mat>(a).singularValues()(0);
    c.lambda_min_sym.push_back(lmin);
    c.spectral_norm.push_back(norm);
    c.mu = std::min(c.mu, lmin / 2);
    c.sigma = std::max(c.sigma, norm);
  }
  c.metric = metric;
  const Vec sv = Eigen::JacobiSVD<Mat>(c.metric).singularValues();
  c.metric_sigma_min = sv(sv.size() - 1);
  c.metric_condition = c.metric_sigma_min > 0 ? sv(0) / c.metric_sigma_min : kInf;
  c.positive_definite = c.mu > 0;
  c.premise = c.positive_definite && std::isfinite(c.metric_condition) && std::isfinite(c.sigma);
  c.euler_step_bound = c.positive_definite ? 2 * c.mu / (c.sigma * c.sigma) : 0.0;
  return c;
}
}  // namespace

MatrixCertificate certify_matrices(const AndpModel& model) {
  std::vector<Mat> systems;
  for (int i = 0; i < model.config().num_systems; ++i) systems.push_back(model.system_matrix(i));
  return certify_systems(systems, model.metric());
}

MatrixCertificate certify_matrices(const SedsModel& model) {
  // SEDS writes xdot = A_k (x - x*): in the ANDP's form xdot = (-A_k) (x* - x), with V = |x - x*|^2.
  std::vector<Mat> systems;
  for (const auto& c : model.components()) systems.push_back(-c.a);
  return certify_systems(systems, Mat::Identity(model.dim(), model.dim()));
}

MatrixCertificate certify_matrices(const LpvdsModel& model) {
  const Mat r = Eigen::LLT<Mat>(model.lyapunov_matrix()).matrixU();
  const Mat r_inv = r.inverse();
  std::vector<Mat> systems;
  for (const auto& c : model.mixture().components()) systems.push_back(-r * c.a * r_inv);
  return certify_systems(systems, r);
}

double guaranteed_time(double mu, double metric_condition, double farthest_start, double radius) {
  if (!(mu > 0) || !std::isfinite(metric_condition)) return kInf;
  const double ratio = metric_condition * farthest_start / radius;
  return ratio > 1 ? std::log(ratio) / mu : 0.0;
}

// Tolerance. For y' = -M y with M fixed and |M|_2 <= sigma, one step of size h (c = h sigma) gives
// y_1 = T(-hM) y_0, T the integrator's Taylor polynomial of exp (degree 4 for RK4, 1 for Euler), while the
// exact flow gives exp(-hM) y_0 with |exp(-hM) y_0| <= |y_0| (V does not increase). So
//   |y_1| <= |y_0| + |T(-hM) - exp(-hM)| |y_0| <= (1 + delta) |y_0|,   delta = sum_{j > deg} c^j / j!,
// i.e. V_1 / V_0 - 1 <= 2 delta + delta^2: 1.7e-5 for RK4 at c = 0.25. The weights w(x) vary along a step,
// which this bound does not cover; steps above it are therefore subdivided before a verdict (see header).
double v_increase_tolerance(Integrator integrator, double c) {
  if (!(c >= 0) || !std::isfinite(c)) throw std::invalid_argument("v_increase_tolerance: c must be >= 0");
  const int degree = integrator == Integrator::kEuler ? 1 : 4;
  // The tail summed directly: e^c - T(c) cancels catastrophically for small c.
  double term = 1, delta = 0;
  for (int j = 1; j <= degree + 40; ++j) {
    term *= c / j;
    if (j > degree) delta += term;
  }
  // Floor: the rounding of V itself, relative to V.
  return std::max(2 * delta + delta * delta, 1e-12);
}

Mat sample_starts(const Mat& data, double box_scale, int count, uint64_t seed) {
  if (data.cols() < 1) throw std::invalid_argument("sample_starts: data has no columns");
  if (count < 0) throw std::invalid_argument("sample_starts: count must be >= 0");
  const Vec lo = data.rowwise().minCoeff(), hi = data.rowwise().maxCoeff();
  const Vec centre = 0.5 * (lo + hi);
  const double extent = (hi - lo).norm();
  const Vec half = (0.5 * box_scale * (hi - lo)).cwiseMax(1e-3 * std::max(extent, 1e-12));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat x(data.rows(), count);
  for (int s = 0; s < count; ++s)
    for (int k = 0; k < x.rows(); ++k) x(k, s) = centre[k] + half[k] * u(rng);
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
  const Vec lo = data.rowwise().minCoeff(), hi = data.rowwise().maxCoeff();
  const Vec centre = 0.5 * (lo + hi);
  const double extent = (hi - lo).norm();
  const Vec half = (0.5 * box_scale * (hi - lo)).cwiseMax(1e-3 * std::max(extent, 1e-12));
  // The farthest corner takes, per coordinate, the side farther from the attractor.
  double r2 = 0;
  for (int k = 0; k < dc; ++k) {
    const double far = std::abs(centre[k] - attractor[k]) + half[k];
    r2 += far * far;
  }
  return std::sqrt(r2);
}

namespace {

// Advances columns [0, n) of a d x lanes() state matrix by one integrator step: rollouts run in lanes, a
// lane whose start is done takes the next one.
class BatchStepper {
 public:
  virtual ~BatchStepper() = default;
  virtual int lanes() const = 0;
  virtual void step(Mat& x, int n, double h) = 0;
};

// Any field, one lane: integrate_step.
class FieldStepper final : public BatchStepper {
 public:
  FieldStepper(VelocityField& field, Integrator integrator)
      : field_(field), integrator_(integrator), ws_(field) {}
  int lanes() const override { return 1; }
  void step(Mat& x, int n, double h) override {
    for (int c = 0; c < n; ++c) integrate_step(field_, integrator_, h, x.col(c), ws_);
  }

 private:
  VelocityField& field_;
  Integrator integrator_;
  RolloutWorkspace ws_;
};

// A state ANDP, many lanes through the batched AndpModel::forward: the same update as integrate_step on
// AndpStatePolicy, several times faster per start.
class AndpStepper final : public BatchStepper {
 public:
  AndpStepper(const AndpModel& model, Integrator integrator, int lanes)
      : model_(model),
        integrator_(integrator),
        dc_(model.config().controlled_dim),
        ws_(model, lanes),
        stage_(model.config().state_dim, lanes),
        k1_(dc_, lanes),
        k2_(dc_, lanes),
        k3_(dc_, lanes),
        k4_(dc_, lanes) {
    if (model.network().input_dim() != model.config().state_dim)
      throw std::invalid_argument("andp: a state policy needs a network whose input is the full state");
  }
  int lanes() const override { return ws_.capacity; }
  void step(Mat& x, int n, double h) override {
    const auto xa = x.leftCols(n);
    velocity(xa, n, k1_);
    if (integrator_ == Integrator::kEuler) {
      x.topLeftCorner(dc_, n) += h * k1_.leftCols(n);
      return;
    }
    // As integrate_step: the stages carry x_nc unchanged.
    const auto sa = stage_.leftCols(n);
    stage_.leftCols(n) = xa;
    stage_.topLeftCorner(dc_, n) = xa.topRows(dc_) + (0.5 * h) * k1_.leftCols(n);
    velocity(sa, n, k2_);
    stage_.topLeftCorner(dc_, n) = xa.topRows(dc_) + (0.5 * h) * k2_.leftCols(n);
    velocity(sa, n, k3_);
    stage_.topLeftCorner(dc_, n) = xa.topRows(dc_) + h * k3_.leftCols(n);
    velocity(sa, n, k4_);
    x.topLeftCorner(dc_, n) +=
        (h / 6.0) * (k1_.leftCols(n) + 2.0 * k2_.leftCols(n) + 2.0 * k3_.leftCols(n) + k4_.leftCols(n));
  }

 private:
  template <typename States>
  void velocity(const States& s, int n, Mat& k) {
    model_.forward(s.topRows(dc_), s, ws_);
    k.leftCols(n) = ws_.velocity.leftCols(n);
  }
  const AndpModel& model_;
  Integrator integrator_;
  int dc_;
  AndpWorkspace ws_;
  Mat stage_, k1_, k2_, k3_, k4_;
};

constexpr int kAndpLanes = 256;

// check_stability on a stepper; `field` (the same dynamics, one sample at a time) subdivides suspect steps.
StabilityCheck run_check(BatchStepper& stepper, VelocityField& field, const Mat& data, const Vec& attractor,
                         const StabilityCheckConfig& cfg, const Mat& lyapunov_factor) {
  const auto t0 = std::chrono::steady_clock::now();
  const int d = field.state_dim(), dc = field.controlled_dim();
  if (data.rows() != d || data.cols() < 1) throw std::invalid_argument("stability check: data must be d x M");
  if (attractor.size() != dc) throw std::invalid_argument("stability check: attractor must have d_c entries");
  if (cfg.dt < 0 || cfg.horizon < 0 || !std::isfinite(cfg.dt) || !std::isfinite(cfg.horizon))
    throw std::invalid_argument("stability check: dt and horizon must be finite and >= 0 (0 = default)");
  const Mat factor = lyapunov_factor.size() ? lyapunov_factor : Mat::Identity(dc, dc);
  if (factor.rows() != dc || factor.cols() != dc)
    throw std::invalid_argument("stability check: the Lyapunov factor must be d_c x d_c");
  const Vec sv = Eigen::JacobiSVD<Mat>(factor).singularValues();
  const double factor_sigma_min = sv(sv.size() - 1);
  if (!(factor_sigma_min > 0))
    throw std::invalid_argument("stability check: the Lyapunov factor is singular");

  StabilityCheck r;
  r.radius = convergence_radius(data, dc, cfg.converge_fraction);
  r.dt = cfg.dt > 0 ? cfg.dt : 0.01;
  r.integrator = cfg.integrator;
  r.metric_used = !factor.isIdentity(0.0);
  r.v_tolerance =
      cfg.v_tolerance >= 0 ? cfg.v_tolerance : v_increase_tolerance(cfg.integrator, kStepResolution);
  const double horizon = cfg.horizon > 0 ? cfg.horizon : 10.0;
  long long steps = std::max(1LL, static_cast<long long>(std::ceil(horizon / r.dt - 1e-9)));
  if (cfg.max_steps > 0) steps = std::min<long long>(steps, cfg.max_steps);
  r.horizon = static_cast<double>(steps) * r.dt;
  // |R e| below this ends a rollout: inside the radius for good where V cannot grow, else deep inside.
  const double stop_norm = factor_sigma_min * r.radius * (cfg.stop_inside_radius ? 1.0 : 1e-2);

  const Mat starts = sample_starts(data, cfg.box_scale, cfg.starts, cfg.seed);
  Vec e(dc);
  const auto lyapunov = [&](const auto& s) {
    e.noalias() = factor * (s.head(dc) - attractor);
    return e.squaredNorm();
  };
  // Per start: the outcome, gathered in start order whatever order the lanes finish in.
  struct Outcome {
    bool finite = true, defect = false;
    double distance = 0, worst = -kInf;
  };
  std::vector<Outcome> outcome(cfg.starts);
  struct Lane {
    int start = 0;
    long long step = 0;
    double v = 0;
  };
  const int lanes = std::max(1, std::min(stepper.lanes(), cfg.starts));
  Mat x(d, lanes), x_prev(d, lanes);
  std::vector<Lane> lane(lanes);
  RolloutWorkspace ws(field);
  Vec xr(d);
  int next_start = 0;
  const auto load = [&](int l) {
    while (next_start < cfg.starts) {
      const int s = next_start++;
      x.col(l) = starts.col(s);
      const double v = lyapunov(x.col(l));
      if (std::sqrt(v) < stop_norm) {
        outcome[s].distance = (x.col(l).head(dc) - attractor).norm();
        continue;
      }
      lane[l] = {s, 0, v};
      return true;
    }
    return false;
  };
  int active = 0;
  while (active < lanes && load(active)) ++active;
  while (active > 0) {
    x_prev.leftCols(active) = x.leftCols(active);
    stepper.step(x, active, r.dt);
    // Downwards, so that the lane moved into a retired one has already been stepped.
    for (int l = active - 1; l >= 0; --l) {
      Lane& ln = lane[l];
      Outcome& out = outcome[ln.start];
      ++ln.step;
      bool done = false;
      if (!x.col(l).allFinite()) {
        out.finite = false;
        done = true;
      } else {
        double v = lyapunov(x.col(l));
        double rel = (v - ln.v) / std::max(ln.v, 1e-300);
        if (rel > r.v_tolerance && !out.defect) {
          // Integrator or field? Subdivide: an integrator error shrinks with the substep, a field that
          // pushes V up does not.
          bool resolved = false;
          for (int m : kRefinements) {
            xr = x_prev.col(l);
            for (int j = 0; j < m && xr.allFinite(); ++j)
              integrate_step(field, cfg.integrator, r.dt / m, xr, ws);
            if (!xr.allFinite()) continue;
            const double vr = lyapunov(xr);
            rel = (vr - ln.v) / std::max(ln.v, 1e-300);
            if (rel <= r.v_tolerance) {
              x.col(l) = xr;
              v = vr;
              resolved = true;
              break;
            }
          }
          if (resolved)
            ++r.refined_steps;
          else
            out.defect = true;
        }
        out.worst = std::max(out.worst, rel);
        ln.v = v;
        done = std::sqrt(v) < stop_norm || ln.step >= steps;
        if (done) out.distance = (x.col(l).head(dc) - attractor).norm();
      }
      if (!done || load(l)) continue;
      --active;
      if (l != active) {
        x.col(l) = x.col(active);
        lane[l] = lane[active];
      }
    }
  }
  r.worst_v_increase = -kInf;
  for (const Outcome& out : outcome) {
    ++r.starts;
    if (!out.finite) {
      ++r.diverged;
      r.worst_final_distance = kInf;
      r.worst_v_increase = kInf;
      continue;
    }
    r.worst_final_distance = std::max(r.worst_final_distance, out.distance);
    r.worst_v_increase = std::max(r.worst_v_increase, out.worst);
    r.monotone += !out.defect;
    r.converged += out.distance < r.radius;
  }
  if (r.worst_v_increase == -kInf) r.worst_v_increase = 0;  // no step taken
  r.seconds = seconds_since(t0);
  return r;
}

// The typical size of x_c in the data the network was normalised on (|std| over the controlled entries), 0
// when the network does not record it (no normalisation fitted: the identity map).
double normalisation_scale(const AndpModel& model) {
  const int dc = model.config().controlled_dim;
  if (const auto* mlp = dynamic_cast<const Mlp*>(&model.network())) {
    const bool fitted = !mlp->input_shift().isZero(0.0) || !mlp->input_scale().isOnes(0.0);
    return fitted ? mlp->input_scale().head(dc).cwiseInverse().norm() : 0.0;
  }
  if (const auto* cnn = dynamic_cast<const Cnn*>(&model.network())) {
    const bool fitted = !cnn->xc_mean().isZero(0.0) || !cnn->xc_std().isOnes(0.0);
    return fitted ? cnn->xc_std().norm() : 0.0;
  }
  return 0;
}

// Why a check that passed would prove nothing, or "" when it is meaningful: numbers that over- or underflow
// (eps = 1e300 gives sigma^2 = inf, an Euler bound of 0 and a horizon of 1e-299 s), or a start box shrunk
// onto the attractor, far below the data the model was trained on.
std::string vacuity(const Vec& attractor, double scale, const MatrixCertificate& m, const StabilityCheck& e) {
  std::ostringstream why;
  why << std::setprecision(4);
  const auto normal = [](double v) { return std::isnormal(v) && v > 0; };
  if (m.premise && (!normal(m.sigma * m.sigma) || !normal(m.euler_step_bound) || !normal(1 / m.sigma)))
    why << "the systems' scale is outside double precision (mu = " << m.mu << ", sigma = " << m.sigma
        << " 1/s, Euler bound " << m.euler_step_bound << " s); ";
  if (!normal(e.dt) || !normal(e.horizon) || !normal(e.radius))
    why << "degenerate check: dt " << e.dt << " s, horizon " << e.horizon << " s, radius " << e.radius
        << "; ";
  const double magnitude = attractor.lpNorm<Eigen::Infinity>();
  if (e.radius < kMinRelativeRadius * magnitude)
    why << "the radius r = " << e.radius << " is below " << kMinRelativeRadius
        << " x |x*| = " << kMinRelativeRadius * magnitude
        << ": the start box has collapsed onto the attractor; ";
  const double box = 2 * m.farthest_start;
  if (scale > 0 && box < kMinBoxToDataScale * scale)
    why << "the start box (R0 = " << m.farthest_start << ") is below " << kMinBoxToDataScale
        << " of the data scale the network was normalised on (" << scale << "): it does not cover the data; ";
  std::string out = why.str();
  if (out.size() >= 2) out.resize(out.size() - 2);
  return out;
}

void check_config(const StabilityCheckConfig& cfg) {
  if (cfg.starts < 1) throw std::invalid_argument("stability check: starts must be >= 1");
  if (!(cfg.box_scale > 0) || !std::isfinite(cfg.box_scale))
    throw std::invalid_argument("stability check: box_scale must be finite and > 0");
  if (!(cfg.converge_fraction > 0) || !(cfg.converge_fraction < 1))
    throw std::invalid_argument("stability check: converge_fraction must be in (0, 1)");
}

// Parts (a) and (b) for any model of the form xdot = sum_i w_i(x) A_i (x* - x): `matrices` is part (a),
// `scale` the data scale its network was normalised on (0: none), for the vacuity test.
Certificate certify_with(const MatrixCertificate& matrices, const Vec& attractor, double scale,
                         BatchStepper* stepper, VelocityField& policy, const Mat& data,
                         const StabilityCheckConfig& cfg) {
  if (policy.controlled_dim() != attractor.size())
    throw std::invalid_argument("certify: the policy's controlled_dim does not match the model's");
  check_config(cfg);
  if (!data.allFinite()) throw std::invalid_argument("certify: the data box holds a non-finite value");
  Certificate c;
  MatrixCertificate& m = c.matrices;
  m = matrices;
  add_guaranteed_time(m, data, attractor, cfg);

  StabilityCheckConfig run = cfg;
  run.integrator = Integrator::kRk4;  // the tolerance below is RK4's
  run.stop_inside_radius = true;      // sound: inside the sublevel set V cannot grow (part (a))
  const bool have_sigma = m.sigma > 0 && std::isfinite(m.sigma);
  if (run.dt <= 0) run.dt = have_sigma ? kStepResolution / m.sigma : 0.01;
  if (run.horizon <= 0)
    run.horizon =
        std::isfinite(m.guaranteed_time) ? std::max(kHorizonFactor * m.guaranteed_time, 10 * run.dt) : 10.0;
  const double resolution = have_sigma ? run.dt * m.sigma : 0.0;
  if (run.v_tolerance < 0) run.v_tolerance = v_increase_tolerance(Integrator::kRk4, resolution);
  // Bounded time: rollouts are capped at the step budget's share (part (a) stands as computed). Rollouts stop
  // once inside the radius, so most checks end long before the cap; one that reaches it unconverged is
  // reported as not checked, not as a defect.
  const double needed = std::ceil(run.horizon / run.dt - 1e-9);
  const double allowed = run.max_steps > 0
                             ? run.max_steps
                             : std::min(kCheckStepsPerRollout, std::floor(kCheckStepBudget / run.starts));
  const bool capped = !(needed <= allowed);
  if (capped) run.max_steps = static_cast<int>(std::min(allowed, 2e9));
  FieldStepper one(policy, run.integrator);
  c.empirical = run_check(stepper ? *stepper : one, policy, data, attractor, run, m.metric);
  c.empirical.step_resolution = resolution;
  c.empirical.dt_resolves = have_sigma && resolution <= kStepResolution * (1 + 1e-12);
  c.empirical.step_within_bound = c.empirical.dt < m.euler_step_bound;

  const StabilityCheck& e = c.empirical;
  // Capped short of the horizon, with starts not yet within the radius and no defect seen: not checked.
  c.over_budget = capped && e.converged < e.starts && e.monotone == e.starts && e.diverged == 0;
  const std::string vacuous = vacuity(attractor, scale, m, e);
  c.passed =
      m.premise && e.diverged == 0 && e.converged == e.starts && e.monotone == e.starts && vacuous.empty();
  std::ostringstream why;
  why << std::setprecision(4);
  if (!vacuous.empty()) why << "nothing was certified: " << vacuous << "; ";
  if (!m.positive_definite) why << "mu = " << m.mu << " <= 0: some A_i + A_i^T is not positive definite; ";
  if (!std::isfinite(m.metric_condition)) why << "the metric R is singular; ";
  if (e.monotone < e.starts)
    why << e.starts - e.monotone << "/" << e.starts << " starts had a V increase beyond the tolerance "
        << e.v_tolerance << " that persisted under " << kRefinements[1] << " substeps (worst "
        << e.worst_v_increase << "): the policy is not the certified field; ";
  if (c.over_budget) {
    why << "not checked: the horizon " << run.horizon << " s at dt " << run.dt << " s needs " << needed
        << " steps per rollout, above the budget of " << allowed << " ("
        << (cfg.max_steps > 0 ? "--max-steps" : "at most 1e5 per rollout and 1e8 over all starts")
        << "), and " << e.starts - e.converged << "/" << e.starts
        << " starts were not within r = " << e.radius << " after the budget's " << e.horizon
        << " s (guaranteed time " << m.guaranteed_time << " s; mu = " << m.mu << " 1/s); ";
  } else if (e.converged < e.starts) {
    why << e.starts - e.converged << "/" << e.starts << " starts not within r = " << e.radius << " after "
        << e.horizon << " s";
    why << (e.horizon < m.guaranteed_time ? " (below the guaranteed time: raise the horizon); " : "; ");
  }
  if (e.diverged) why << e.diverged << " starts diverged; ";
  if (!c.passed && !e.dt_resolves)
    why << "dt = " << e.dt << " s is above the resolution bound " << kStepResolution
        << " / sigma: the integrator, not the policy, may be at fault; ";
  c.reason = why.str();
  if (c.reason.size() >= 2) c.reason.resize(c.reason.size() - 2);
  return c;
}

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
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace

StabilityCheck check_stability(VelocityField& field, const Mat& data, const Vec& attractor,
                               const StabilityCheckConfig& cfg, const Mat& lyapunov_factor) {
  check_config(cfg);
  FieldStepper stepper(field, cfg.integrator);
  return run_check(stepper, field, data, attractor, cfg, lyapunov_factor);
}

void add_guaranteed_time(MatrixCertificate& c, const Mat& data, const Vec& attractor,
                         const StabilityCheckConfig& cfg) {
  c.farthest_start = farthest_start(data, attractor, cfg.box_scale);
  c.radius = convergence_radius(data, static_cast<int>(attractor.size()), cfg.converge_fraction);
  c.guaranteed_time = guaranteed_time(c.mu, c.metric_condition, c.farthest_start, c.radius);
}

Certificate certify(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  AndpStatePolicy policy(model);
  AndpStepper stepper(*model, Integrator::kRk4, kAndpLanes);
  return certify_with(certify_matrices(*model), model->attractor(), normalisation_scale(*model), &stepper,
                      policy, data, cfg);
}

namespace {
// SEDS and LPV-DS: the matrix part from the model, the rollouts on its own policy (no input normalisation).
template <class MixtureModel>
Certificate certify_mixture(const MixtureModel& model, const Mat& data, const StabilityCheckConfig& cfg) {
  auto policy = model.make_policy();
  return certify_with(certify_matrices(model), model.attractor(), 0.0, nullptr, *policy, data, cfg);
}
}  // namespace

Certificate certify(const std::shared_ptr<const SedsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  return certify_mixture(*model, data, cfg);
}

Certificate certify(const std::shared_ptr<const LpvdsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  return certify_mixture(*model, data, cfg);
}

Certificate certify(const AndpModel& model, VelocityField& policy, const Mat& data,
                    const StabilityCheckConfig& cfg) {
  if (policy.controlled_dim() != model.config().controlled_dim)
    throw std::invalid_argument("certify: the policy's controlled_dim does not match the model's");
  return certify_with(certify_matrices(model), model.attractor(), normalisation_scale(model), nullptr, policy,
                      data, cfg);
}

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

nlohmann::json to_json(const MatrixCertificate& c) {
  nlohmann::json metric = nlohmann::json::array();
  for (int r = 0; r < c.metric.rows(); ++r) {
    std::vector<double> row(c.metric.cols());
    for (int k = 0; k < c.metric.cols(); ++k) row[k] = c.metric(r, k);
    metric.push_back(row);
  }
  return {{"lambda_min_sym", c.lambda_min_sym},
          {"spectral_norm", c.spectral_norm},
          {"mu", c.mu},
          {"sigma", c.sigma},
          {"euler_step_bound", c.euler_step_bound},
          {"metric", metric},
          {"metric_condition", c.metric_condition},
          {"metric_sigma_min", c.metric_sigma_min},
          {"positive_definite", c.positive_definite},
          {"premise", c.premise},
          {"farthest_start", c.farthest_start},
          {"radius", c.radius},
          {"guaranteed_time", c.guaranteed_time}};
}

nlohmann::json to_json(const StabilityCheck& c) {
  return {{"starts", c.starts},
          {"converged", c.converged},
          {"monotone", c.monotone},
          {"diverged", c.diverged},
          {"refined_steps", c.refined_steps},
          {"worst_final_distance", c.worst_final_distance},
          {"worst_v_increase", c.worst_v_increase},
          {"v_tolerance", c.v_tolerance},
          {"radius", c.radius},
          {"integrator", nlohmann::json(c.integrator)},
          {"dt", c.dt},
          {"horizon", c.horizon},
          {"step_resolution", c.step_resolution},
          {"dt_resolves", c.dt_resolves},
          {"step_within_bound", c.step_within_bound},
          {"metric_used", c.metric_used},
          {"seconds", c.seconds}};
}

nlohmann::json to_json(const Certificate& c) {
  return {{"matrices", to_json(c.matrices)},
          {"empirical", to_json(c.empirical)},
          {"passed", c.passed},
          {"over_budget", c.over_budget},
          {"reason", c.reason}};
}

nlohmann::json to_json(const ConvergenceTimes& c) {
  // A percentile at +inf (too many starts did not converge) is written as null.
  return {{"starts", c.starts},     {"not_converged", c.not_converged},
          {"diverged", c.diverged}, {"p50", c.p50},
          {"p99", c.p99},           {"max", c.max},
          {"radius", c.radius},     {"dt", c.dt},
          {"max_time", c.max_time}, {"seconds", c.seconds}};
}

std::string to_text(const StabilityCheck& e) {
  std::ostringstream os;
  os << std::setprecision(4);
  os << name(e.integrator) << " rollouts from " << e.starts << " random starts, dt " << e.dt << " s";
  if (e.step_resolution > 0)
    os << " (dt sigma = " << e.step_resolution << (e.dt_resolves ? " <= " : " > ") << kStepResolution
       << (e.dt_resolves ? ": resolves the fastest system)" : ": ABOVE the resolution bound)");
  os << ", horizon " << e.horizon << " s, V = " << (e.metric_used ? "|R (x_c - x*)|^2" : "|x_c - x*|^2")
     << ":\n"
     << "  converged (|x_c - x*| < " << e.radius << "): " << e.converged << "/" << e.starts << "\n"
     << "  V monotone (no step increase above " << e.v_tolerance << " relative to V): " << e.monotone << "/"
     << e.starts << ", diverged: " << e.diverged << "\n"
     << "  worst final distance " << e.worst_final_distance << ", worst V increase per step "
     << e.worst_v_increase << ", steps resolved by subdividing " << e.refined_steps << "\n";
  return os.str();
}

std::string to_text(const MatrixCertificate& m) {
  std::ostringstream os;
  os << std::setprecision(6);
  os << "  system  lambda_min(A+A^T)   |A|_2\n";
  for (size_t i = 0; i < m.lambda_min_sym.size(); ++i)
    os << "  " << std::setw(6) << i << "  " << std::setw(17) << m.lambda_min_sym[i] << "  " << std::setw(9)
       << m.spectral_norm[i] << "\n";
  os << "  all symmetric parts positive definite: " << (m.positive_definite ? "yes" : "NO") << "\n";
  const bool identity = m.metric.size() == 0 || m.metric.isIdentity(0.0);
  os << "  Lyapunov metric R: " << (identity ? "identity" : "learned") << ", cond(R) = " << m.metric_condition
     << "\n";
  os << "  mu = " << m.mu << " 1/s, sigma = " << m.sigma
     << " 1/s, Euler step bound h < 2 mu / sigma^2 = " << m.euler_step_bound << " s\n";
  if (m.radius > 0)
    os << "  guaranteed time from R0 = " << m.farthest_start
       << " (farthest start-box corner) to r = " << m.radius
       << ": ln(cond(R) R0 / r) / mu = " << m.guaranteed_time << " s\n";
  return os.str();
}

std::string to_text(const Certificate& c) {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "stability certificate: " << (c.passed ? "PASSED" : c.over_budget ? "NOT CHECKED" : "FAILED") << "\n";
  os << "(a) proof: V = |R (x_c - x*)|^2 decreases at rate >= 2 mu along the continuous flow\n"
     << to_text(c.matrices);
  os << "(b) numerical check of the implementation";
  if (c.matrices.guaranteed_time > 0 && std::isfinite(c.matrices.guaranteed_time))
    os << " (horizon " << c.empirical.horizon / c.matrices.guaranteed_time << " x the guaranteed time)";
  os << ": " << to_text(c.empirical);
  if (!c.passed) os << (c.over_budget ? "NOT CHECKED: " : "FAILED: ") << c.reason << "\n";
  return os.str();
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
