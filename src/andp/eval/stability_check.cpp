#include "andp/eval/stability_check.hpp"

#include <Eigen/SVD>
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

namespace andp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const char* name(Integrator i) { return i == Integrator::kEuler ? "Euler" : "RK4"; }

// What a check needs beyond its config: V's factor, the norm |R e| that ends a rollout and the step count.
struct CheckPlan {
  Mat factor;
  double stop_norm = 0;
  long long steps = 0;
};

// Validates the inputs and fills the check's radius, step, horizon and tolerance.
CheckPlan plan_check(const VelocityField& field, const Mat& data, const Vec& attractor,
                     const StabilityCheckConfig& cfg, const Mat& lyapunov_factor, StabilityCheck& r) {
  const int d = field.state_dim(), dc = field.controlled_dim();
  if (data.rows() != d || data.cols() < 1) throw std::invalid_argument("stability check: data must be d x M");
  if (attractor.size() != dc) throw std::invalid_argument("stability check: attractor must have d_c entries");
  if (cfg.dt < 0 || cfg.horizon < 0 || !std::isfinite(cfg.dt) || !std::isfinite(cfg.horizon))
    throw std::invalid_argument("stability check: dt and horizon must be finite and >= 0 (0 = default)");
  CheckPlan plan;
  plan.factor = lyapunov_factor.size() ? lyapunov_factor : Mat::Identity(dc, dc);
  if (plan.factor.rows() != dc || plan.factor.cols() != dc)
    throw std::invalid_argument("stability check: the Lyapunov factor must be d_c x d_c");
  const Vec sv = Eigen::JacobiSVD<Mat>(plan.factor).singularValues();
  const double factor_sigma_min = sv(sv.size() - 1);
  if (!(factor_sigma_min > 0))
    throw std::invalid_argument("stability check: the Lyapunov factor is singular");

  r.radius = convergence_radius(data, dc, cfg.converge_fraction);
  r.dt = cfg.dt > 0 ? cfg.dt : 0.01;
  r.integrator = cfg.integrator;
  r.metric_used = !plan.factor.isIdentity(0.0);
  r.v_tolerance =
      cfg.v_tolerance >= 0 ? cfg.v_tolerance : v_increase_tolerance(cfg.integrator, kStepResolution);
  const double horizon = cfg.horizon > 0 ? cfg.horizon : 10.0;
  plan.steps = std::max(1LL, static_cast<long long>(std::ceil(horizon / r.dt - 1e-9)));
  if (cfg.max_steps > 0) plan.steps = std::min<long long>(plan.steps, cfg.max_steps);
  r.horizon = static_cast<double>(plan.steps) * r.dt;
  // |R e| below this ends a rollout: inside the radius for good where V cannot grow, else deep inside.
  plan.stop_norm = factor_sigma_min * r.radius * (cfg.stop_inside_radius ? 1.0 : 1e-2);
  return plan;
}

// Per start: the outcome, gathered in start order whatever order the lanes finish in.
struct Outcome {
  bool finite = true, defect = false;
  double distance = 0, worst = -kInf;
};

// The rollouts of one check, on the stepper's lanes; a lane whose start is done takes the next start.
class CheckRollouts {
 public:
  CheckRollouts(BatchStepper& stepper, VelocityField& field, const Mat& starts, const Vec& attractor,
                const StabilityCheckConfig& cfg, const CheckPlan& plan, StabilityCheck& r)
      : stepper_(stepper),
        field_(field),
        starts_(starts),
        attractor_(attractor),
        cfg_(cfg),
        plan_(plan),
        r_(r),
        dc_(field.controlled_dim()),
        outcome_(cfg.starts),
        x_(field.state_dim(), std::max(1, std::min(stepper.lanes(), cfg.starts))),
        x_prev_(x_.rows(), x_.cols()),
        lane_(x_.cols()),
        ws_(field),
        xr_(field.state_dim()),
        e_(dc_) {}

  const std::vector<Outcome>& run() {
    const int lanes = static_cast<int>(x_.cols());
    int active = 0;
    while (active < lanes && load(active)) ++active;
    while (active > 0) {
      x_prev_.leftCols(active) = x_.leftCols(active);
      stepper_.step(x_, active, r_.dt);
      // Downwards, so that the lane moved into a retired one has already been stepped.
      for (int l = active - 1; l >= 0; --l) {
        if (!advance(l) || load(l)) continue;
        --active;
        if (l != active) {
          x_.col(l) = x_.col(active);
          lane_[l] = lane_[active];
        }
      }
    }
    return outcome_;
  }

 private:
  struct Lane {
    int start = 0;
    long long step = 0;
    double v = 0;
  };

  template <class State>
  double lyapunov(const State& s) {
    e_.noalias() = plan_.factor * (s.head(dc_) - attractor_);
    return e_.squaredNorm();
  }

  // Puts the next start that is not already done into lane l; false when none is left.
  bool load(int l) {
    while (next_start_ < cfg_.starts) {
      const int s = next_start_++;
      x_.col(l) = starts_.col(s);
      const double v = lyapunov(x_.col(l));
      if (std::sqrt(v) < plan_.stop_norm) {
        outcome_[s].distance = (x_.col(l).head(dc_) - attractor_).norm();
        continue;
      }
      lane_[l] = {s, 0, v};
      return true;
    }
    return false;
  }

  // Books the step lane l just took; true when its rollout is done.
  bool advance(int l) {
    Lane& ln = lane_[l];
    Outcome& out = outcome_[ln.start];
    ++ln.step;
    if (!x_.col(l).allFinite()) {
      out.finite = false;
      return true;
    }
    double v = lyapunov(x_.col(l));
    double rel = (v - ln.v) / std::max(ln.v, 1e-300);
    if (rel > r_.v_tolerance && !out.defect) {
      if (refine(l, v, rel))
        ++r_.refined_steps;
      else
        out.defect = true;
    }
    out.worst = std::max(out.worst, rel);
    ln.v = v;
    const bool done = std::sqrt(v) < plan_.stop_norm || ln.step >= plan_.steps;
    if (done) out.distance = (x_.col(l).head(dc_) - attractor_).norm();
    return done;
  }

  // Integrator or field? Subdivide lane l's last step: an integrator error shrinks with the substep, a field
  // that pushes V up does not. True (and the lane's state, v and rel replaced) when a subdivision is
  // within the tolerance.
  bool refine(int l, double& v, double& rel) {
    const double v_before = lane_[l].v;
    for (int m : kRefinementSubsteps) {
      xr_ = x_prev_.col(l);
      for (int j = 0; j < m && xr_.allFinite(); ++j)
        integrate_step(field_, cfg_.integrator, r_.dt / m, xr_, ws_);
      if (!xr_.allFinite()) continue;
      const double vr = lyapunov(xr_);
      rel = (vr - v_before) / std::max(v_before, 1e-300);
      if (rel <= r_.v_tolerance) {
        x_.col(l) = xr_;
        v = vr;
        return true;
      }
    }
    return false;
  }

  BatchStepper& stepper_;
  VelocityField& field_;
  const Mat& starts_;
  const Vec& attractor_;
  const StabilityCheckConfig& cfg_;
  const CheckPlan& plan_;
  StabilityCheck& r_;
  int dc_;
  std::vector<Outcome> outcome_;
  Mat x_, x_prev_;
  std::vector<Lane> lane_;
  RolloutWorkspace ws_;
  Vec xr_, e_;
  int next_start_ = 0;
};

void add_outcomes(const std::vector<Outcome>& outcome, StabilityCheck& r) {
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
}

}  // namespace

StabilityCheck check_stability(BatchStepper& stepper, VelocityField& field, const Mat& data,
                               const Vec& attractor, const StabilityCheckConfig& cfg,
                               const Mat& lyapunov_factor) {
  const auto t0 = std::chrono::steady_clock::now();
  StabilityCheck r;
  const CheckPlan plan = plan_check(field, data, attractor, cfg, lyapunov_factor, r);
  const Mat starts = sample_starts(data, cfg.box_scale, cfg.starts, cfg.seed);
  CheckRollouts rollouts(stepper, field, starts, attractor, cfg, plan, r);
  add_outcomes(rollouts.run(), r);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

StabilityCheck check_stability(VelocityField& field, const Mat& data, const Vec& attractor,
                               const StabilityCheckConfig& cfg, const Mat& lyapunov_factor) {
  validate(cfg);
  FieldStepper stepper(field, cfg.integrator);
  return check_stability(stepper, field, data, attractor, cfg, lyapunov_factor);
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

void validate(const StabilityCheckConfig& cfg) {
  if (cfg.starts < 1) throw std::invalid_argument("stability check: starts must be >= 1");
  if (!(cfg.box_scale > 0) || !std::isfinite(cfg.box_scale))
    throw std::invalid_argument("stability check: box_scale must be finite and > 0");
  if (!(cfg.converge_fraction > 0) || !(cfg.converge_fraction < 1))
    throw std::invalid_argument("stability check: converge_fraction must be in (0, 1)");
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

}  // namespace andp
