#include "multitask/multitask.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <sstream>

#include "andp/eval/metrics.hpp"
#include "common/run_info.hpp"

namespace andp::bench::multitask {
namespace {

Mat every(const Mat& a, int k) {
  Mat out(a.rows(), (a.cols() + k - 1) / k);
  for (int j = 0; j < out.cols(); ++j) out.col(j) = a.col(j * k);
  return out;
}

// Distance of each point of `p` to the polyline vertices of `path` (dense 100 Hz: vertex distance suffices).
Vec distance_to_path(const Mat& p, const Mat& path) {
  Vec d(p.cols());
  for (int k = 0; k < p.cols(); ++k) d[k] = (path.colwise() - p.col(k)).colwise().norm().minCoeff();
  return d;
}

// Samples of a demo until it first comes within `radius` of the attractor: its motion, without the rest.
int motion_end(const Mat& demo, const Vec& attractor, double radius) {
  int k = 0;
  while (k < demo.cols() && (demo.col(k) - attractor).norm() > radius) ++k;
  return std::max(2, std::min<int>(k + 1, static_cast<int>(demo.cols())));
}

// Progress of points toward the attractor along the demo's start-to-attractor line: 0 at the start, 1 there.
Eigen::RowVectorXd progress(const Mat& p, const Vec& start, const Vec& attractor) {
  const Vec dir = attractor - start;
  return (dir.transpose() * (p.colwise() - start)) / dir.squaredNorm();
}

constexpr double kDipProminence = 0.02;       // m: a dip of the demo's z is at least this deep on both sides
constexpr double kExcursionLookahead = 0.02;  // m of the demo's arc that give its heading at the switch

// Run's z at each of the shown demo's dips minus the demo's (positive: the run's dip is too shallow), over
// the run's samples from `k0` on; with k0 > 0 only the dips whose stretch lies wholly ahead of the run at k0.
json dip_errors(const Data& data, const RunResult& r, int shown, double radius, int k0) {
  const Mat& demo = data.demo_paths[shown];
  const Mat motion = demo.leftCols(motion_end(demo, data.attractor, radius));
  const Vec start = motion.col(0);
  const Eigen::RowVectorXd u_run = progress(r.p, start, data.attractor);
  json out = json::array();
  if (k0 >= r.p.cols()) return out;
  for (const auto& d :
       andp::metrics::find_dips(motion, 2, progress(motion, start, data.attractor), kDipProminence)) {
    if (k0 > 0 && u_run[k0] >= d.lo) continue;
    const double e = andp::metrics::dip_error(r.p, 2, u_run, d, k0);
    out.push_back(std::isfinite(e) ? json(e) : json(nullptr));  // null: never in the dip's stretch
  }
  return out;
}

}  // namespace

json run_metrics(const Config& cfg, const Data& data, const RunResult& r, int shown) {
  json m;
  const double inf = std::numeric_limits<double>::infinity();
  m["finite"] = r.finite;
  m["final_distance"] = (r.p.col(r.p.cols() - 1) - data.attractor).norm();
  m["time_to_converge"] = andp::metrics::time_to_converge(r.t, r.p, data.attractor, cfg.goal_radius);
  std::vector<double> dtw;
  for (const auto& demo : data.demo_paths)
    dtw.push_back(andp::metrics::dtw_per_point(every(r.p, 2), every(demo, 2)));
  m["dtw_per_point"] = dtw[shown];
  m["dtw_all"] = dtw;
  m["identified"] = std::min_element(dtw.begin(), dtw.end()) - dtw.begin() == shown;
  // Shape over the demo's motion: the run until the time the demo arrives against the demo until then.
  const Mat& demo = data.demo_paths[shown];
  const int demo_end = motion_end(demo, data.attractor, cfg.goal_radius);
  const double t_end = data.demo_times[shown][demo_end - 1];
  int run_end = 0;
  while (run_end < r.t.size() && r.t[run_end] <= t_end + 1e-9) ++run_end;
  m["motion_dtw_per_point"] = andp::metrics::dtw_per_point(every(r.p.leftCols(std::max(run_end, 2)), 2),
                                                           every(demo.leftCols(demo_end), 2));
  m["dip_errors"] = dip_errors(data, r, shown, cfg.goal_radius, 0);
  if (!std::isfinite(m["time_to_converge"].get<double>())) m["time_to_converge"] = inf;
  return m;
}

// The switch: does the motion after the new sign appears follow the new sign's demo? The part of the run
// from switch_time on is matched by open-begin DTW/N against each demo (it may join a demo anywhere, both
// end at the attractor); identified = the new sign's demo is the closest.
void add_after_switch_metrics(const Config& cfg, const Data& data, const RunResult& r, int shown, json& m) {
  int k0 = 0;
  while (k0 < r.t.size() && r.t[k0] < cfg.switch_time - 1e-9) ++k0;
  const Mat after = every(r.p.rightCols(r.p.cols() - k0), 2);
  std::vector<double> dtw;
  for (const auto& demo : data.demo_paths)
    dtw.push_back(andp::metrics::dtw_open_begin_per_point(after, every(demo, 2)));
  m["whole_run_identified"] = m["identified"];
  m["after_switch_dtw_all"] = dtw;
  m["dtw_per_point"] = dtw[shown];
  m["identified"] = std::min_element(dtw.begin(), dtw.end()) - dtw.begin() == shown;
  m["dip_errors"] = dip_errors(data, r, shown, cfg.goal_radius, std::max(k0, 1));  // the dips ahead
  // Moving back against the new demo's heading after the switch (e.g. rising while its dip descends).
  if (k0 < r.p.cols())
    m["after_switch_excursion"] = andp::metrics::excursion_against_heading(
        r.t, r.p, k0, data.demo_times[shown], data.demo_paths[shown], kExcursionLookahead);
}

json push_metrics(const Config& cfg, const RunResult& pushed, const RunResult& nominal,
                  const std::vector<sim::Push>& pushes) {
  const Vec dev = distance_to_path(pushed.p, nominal.p);
  json out = json::array();
  for (size_t j = 0; j < pushes.size(); ++j) {
    const double t0 = pushes[j].start, t1 = pushes[j].end;
    const double t_next = j + 1 < pushes.size() ? pushes[j + 1].start : 1e9;
    double peak = 0, recovered_at = -1;
    for (int k = 0; k < dev.size(); ++k) {
      const double t = pushed.t[k];
      if (t < t0 || t >= t_next) continue;
      peak = std::max(peak, dev[k]);
      if (t >= t1 && recovered_at < 0 && dev[k] < cfg.recover_radius) recovered_at = t;
      if (recovered_at >= 0 && dev[k] >= cfg.recover_radius) recovered_at = -1;  // must stay recovered
    }
    out.push_back({{"start", t0},
                   {"force", {pushes[j].force.x(), pushes[j].force.y(), pushes[j].force.z()}},
                   {"peak_deviation", peak},
                   {"recovered", recovered_at >= 0},
                   {"recovery_time", recovered_at >= 0 ? std::max(0.0, recovered_at - t1)
                                                       : std::numeric_limits<double>::infinity()}});
  }
  return out;
}

json trajectory_json(const RunResult& r) {
  const Mat p = every(r.p, 5);
  std::vector<double> t, x, y, z;
  for (int k = 0; k < p.cols(); ++k) {
    t.push_back(r.t[k * 5]);
    x.push_back(p(0, k));
    y.push_back(p(1, k));
    z.push_back(p(2, k));
  }
  return {{"t", t}, {"x", x}, {"y", y}, {"z", z}};
}

// --verbose 2: every run's TCP path as CSV (t, x, y, z) for diagnosis; not part of the results.
void dump_trajectory(const std::string& dir, const std::string& name, const RunResult& r) {
  std::filesystem::create_directories(dir);
  std::ostringstream os;
  os << "t,x,y,z,q1,q2,q3,q4,q5,q6,q7,s_min\n";
  for (int k = 0; k < r.t.size(); k += 5) {
    os << r.t[k] << "," << r.p(0, k) << "," << r.p(1, k) << "," << r.p(2, k);
    for (int j = 0; j < 7; ++j) os << "," << r.q(j, k);
    os << "," << r.s_min[k] << "\n";
  }
  std::string file = name;
  std::replace(file.begin(), file.end(), ' ', '_');
  andp::write_file_atomic(dir + "/" + file + ".csv", os.str());
}

}  // namespace andp::bench::multitask
