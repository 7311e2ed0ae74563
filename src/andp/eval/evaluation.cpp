#include "andp/eval/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "andp/eval/metrics.hpp"
#include "andp/eval/statistics.hpp"

namespace andp {

namespace {

// The converged radius: `fraction` of the diagonal of the demos' box (x_c).
double convergence_radius(const DemoSet& set, int dc, double fraction) {
  Vec lo = Vec::Constant(dc, std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& demo : set.demos) {
    lo = lo.cwiseMin(demo.x.topRows(dc).rowwise().minCoeff());
    hi = hi.cwiseMax(demo.x.topRows(dc).rowwise().maxCoeff());
  }
  return fraction * (hi - lo).norm();
}

// The velocity-field errors at the demo's samples whose velocity is non-zero (none: they stay 0).
void score_velocities(VelocityField& field, const Demonstration& demo, int dc, DemoScore& s) {
  std::vector<int> moving;
  for (int k = 0; k < demo.samples(); ++k)
    if (demo.xdot.col(k).norm() > 0) moving.push_back(k);
  if (moving.empty()) return;
  Vec out(dc);
  Mat v(dc, moving.size()), p(dc, moving.size());
  for (size_t k = 0; k < moving.size(); ++k) {
    field.evaluate(demo.x.col(moving[k]), out);
    v.col(k) = demo.xdot.col(moving[k]);
    p.col(k) = out;
  }
  s.seds_error = metrics::seds_error(v, p);
  s.velocity_rmse = metrics::lpvds_rmse(v, p);
  s.cosine_error = metrics::cosine_error(v, p);
}

// The rollout from the demo's first state and its errors against the demo.
// dc: the compared coordinates (x_c, or a LiftedField's demo coordinates).
void score_rollout(VelocityField& field, int dc, const Demonstration& demo, const Vec& attractor,
                   double radius, const EvaluationConfig& cfg, DemoScore& s) {
  std::vector<double> dts(demo.samples() - 1);
  for (int k = 0; k + 1 < demo.samples(); ++k) dts[k] = demo.t[k + 1] - demo.t[k];
  RolloutConfig rc;
  rc.dt = cfg.dt > 0 ? cfg.dt : percentile(dts, 50);
  const double duration = demo.t[demo.samples() - 1] - demo.t[0];
  rc.max_steps = std::max(demo.samples(), static_cast<int>(std::ceil(cfg.horizon_factor * duration / rc.dt)));
  rc.integrator = cfg.integrator;
  Rollout r = rollout(field, demo.x.col(0), rc);
  const Mat path = r.x.topRows(dc);
  const Mat demo_path = demo.x.topRows(dc);
  // Path metrics compare the rollout up to where it first enters the radius (the LPV-DS protocol stops
  // there), so a converged rollout is not charged for sitting at the attractor.
  int end = static_cast<int>(path.cols());
  for (int k = 0; k < path.cols(); ++k)
    if ((path.col(k) - attractor).norm() < radius) {
      end = k + 1;
      break;
    }
  end = std::max(end, 2);
  s.dtw_per_point = metrics::dtw_per_point(path.leftCols(end), demo_path);
  s.frechet =
      metrics::frechet_discrete(metrics::resample_by_arc_length(path.leftCols(end), cfg.frechet_points),
                                metrics::resample_by_arc_length(demo_path, cfg.frechet_points));
  s.swept_area = dc == 2 ? metrics::swept_error_area_resampled(path.leftCols(end), demo_path, demo.samples())
                         : std::numeric_limits<double>::quiet_NaN();
  s.final_distance = metrics::final_distance(path, attractor);
  s.time_to_converge = metrics::time_to_converge(r.t, path, attractor, radius);
  s.converged = s.final_distance < radius;
  s.rollout = r.x;
}

// The report's summary over its demos: means, and the median time to converge (it may be infinite).
void summarize(EvaluationReport& report) {
  const double n = static_cast<double>(report.demos.size());
  std::vector<double> times;
  for (const auto& s : report.demos) {
    report.seds_error += s.seds_error / n;
    report.velocity_rmse += s.velocity_rmse / n;
    report.cosine_error += s.cosine_error / n;
    report.dtw_per_point += s.dtw_per_point / n;
    report.frechet += s.frechet / n;
    report.swept_area += s.swept_area / n;
    report.final_distance += s.final_distance / n;
    report.converged += s.converged;
    times.push_back(s.time_to_converge);
  }
  report.time_to_converge = percentile(times, 50);
}

}  // namespace

EvaluationReport evaluate_on_demos(VelocityField& field, const DemoSet& set, const Vec& attractor,
                                   const EvaluationConfig& cfg) {
  // A LiftedField (a DMP) is compared on its demo coordinates, and has no velocity at a demo state.
  const bool lifted = dynamic_cast<const LiftedField*>(&field) != nullptr;
  const int d = demo_dim(field), dc = lifted ? d : field.controlled_dim();
  if (set.state_dim() != d)
    throw std::invalid_argument(set.source + ": the demos have " + std::to_string(set.state_dim()) +
                                " state columns but the model expects " + std::to_string(d));
  if (set.demos.empty()) throw std::invalid_argument(set.source + ": no demonstrations");
  EvaluationReport report;
  report.radius = convergence_radius(set, dc, cfg.converge_fraction);
  for (const auto& demo : set.demos) {
    if (demo.xdot.rows() != dc || demo.xdot.cols() != demo.samples())
      throw std::invalid_argument(set.source + ": velocities of demo " + std::to_string(demo.id) +
                                  " were not estimated for " + std::to_string(dc) + " controlled dimensions");
    DemoScore s;
    s.demo_id = demo.id;
    if (lifted)
      s.seds_error = s.velocity_rmse = s.cosine_error = std::numeric_limits<double>::quiet_NaN();
    else
      score_velocities(field, demo, dc, s);
    score_rollout(field, dc, demo, attractor, report.radius, cfg, s);
    report.demos.push_back(std::move(s));
  }
  summarize(report);
  return report;
}

nlohmann::json to_json(const EvaluationReport& r) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json per = nlohmann::json::array();
  for (const auto& s : r.demos)
    per.push_back({{"demo", s.demo_id},
                   {"seds_error", num(s.seds_error)},
                   {"velocity_rmse", num(s.velocity_rmse)},
                   {"cosine_error", num(s.cosine_error)},
                   {"dtw_per_point", num(s.dtw_per_point)},
                   {"frechet", num(s.frechet)},
                   {"swept_area", num(s.swept_area)},
                   {"final_distance", num(s.final_distance)},
                   {"time_to_converge", num(s.time_to_converge)},
                   {"converged", s.converged}});
  return {{"radius", r.radius},
          {"mean",
           {{"seds_error", num(r.seds_error)},
            {"velocity_rmse", num(r.velocity_rmse)},
            {"cosine_error", num(r.cosine_error)},
            {"dtw_per_point", num(r.dtw_per_point)},
            {"frechet", num(r.frechet)},
            {"swept_area", num(r.swept_area)},
            {"final_distance", num(r.final_distance)}}},
          {"median_time_to_converge", num(r.time_to_converge)},
          {"converged", r.converged},
          {"demos", per}};
}

std::string to_text(const EvaluationReport& r) {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "demo   SEDS-err  vel-RMSE  cos-err   DTW/N     Frechet   SEA        final-dist  t-conv[s]\n";
  auto row = [&](const std::string& name, double a, double b, double c, double dd, double e, double f,
                 double g, double h) {
    os << std::left << std::setw(6) << name << std::right << " " << std::setw(9) << a << " " << std::setw(9)
       << b << " " << std::setw(9) << c << " " << std::setw(9) << dd << " " << std::setw(9) << e << " "
       << std::setw(10) << f << " " << std::setw(11) << g << " " << std::setw(9) << h << "\n";
  };
  for (const auto& s : r.demos)
    row(std::to_string(s.demo_id), s.seds_error, s.velocity_rmse, s.cosine_error, s.dtw_per_point, s.frechet,
        s.swept_area, s.final_distance, s.time_to_converge);
  row("mean", r.seds_error, r.velocity_rmse, r.cosine_error, r.dtw_per_point, r.frechet, r.swept_area,
      r.final_distance, r.time_to_converge);
  os << "converged (final distance < " << r.radius << "): " << r.converged << "/" << r.demos.size() << "\n";
  if (!r.demos.empty() && std::isnan(r.velocity_rmse))
    os << "velocity errors: nan for a time-indexed policy (a DMP), which has no velocity at a state\n";
  if (!r.demos.empty() && std::isnan(r.swept_area))
    os << "SEA (swept error area) is defined for planar motions only: nan for d_c != 2\n";
  return os.str();
}

}  // namespace andp
