#include "andp/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace andp::metrics {
namespace {

constexpr double kSedsEps = 1e-20;
constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void fail(const char* fn, const std::string& problem) {
  throw std::invalid_argument(std::string(fn) + ": " + problem);
}

// Non-empty, finite entries.
void check_matrix(const char* fn, const char* name, const Mat& m) {
  if (m.rows() == 0 || m.cols() == 0) {
    fail(fn, std::string(name) + " is empty (" + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
                 ")");
  }
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(m(i, j))) {
        fail(fn, std::string(name) + "(" + std::to_string(i) + ", " + std::to_string(j) + ") is " +
                     (std::isnan(m(i, j)) ? "NaN" : "infinite"));
      }
    }
  }
}

void check_same_rows(const char* fn, const char* na, const Mat& a, const char* nb, const Mat& b) {
  if (a.rows() != b.rows()) {
    fail(fn, std::string(na) + " has " + std::to_string(a.rows()) + " rows, " + nb + " has " +
                 std::to_string(b.rows()));
  }
}

void check_same_cols(const char* fn, const char* na, const Mat& a, const char* nb, const Mat& b) {
  if (a.cols() != b.cols()) {
    fail(fn, std::string(na) + " has " + std::to_string(a.cols()) + " samples (columns), " + nb + " has " +
                 std::to_string(b.cols()));
  }
}

// Two non-empty finite fields of the same shape.
void check_pair(const char* fn, const char* na, const Mat& a, const char* nb, const Mat& b) {
  check_matrix(fn, na, a);
  check_matrix(fn, nb, b);
  check_same_rows(fn, na, a, nb, b);
  check_same_cols(fn, na, a, nb, b);
}

void check_attractor(const char* fn, const Mat& x, const Vec& attractor) {
  if (attractor.size() != x.rows()) {
    fail(fn, "attractor has " + std::to_string(attractor.size()) + " entries, x has " +
                 std::to_string(x.rows()) + " rows");
  }
  for (Eigen::Index i = 0; i < attractor.size(); ++i) {
    if (!std::isfinite(attractor(i))) fail(fn, "attractor(" + std::to_string(i) + ") is not finite");
  }
}

void check_finite_param(const char* fn, const char* name, double value, double min_value) {
  if (!std::isfinite(value) || value < min_value) {
    fail(fn, std::string(name) + " = " + std::to_string(value) +
                 " must be finite and >= " + std::to_string(min_value));
  }
}

// Area of the triangle (p, q, s) in any dimension: 0.5 sqrt(|u|^2 |v|^2 - (u.v)^2), u = q - p, v = s - p.
double triangle_area(const Vec& p, const Vec& q, const Vec& s) {
  const Vec u = q - p;
  const Vec v = s - p;
  const double uu = u.squaredNorm(), vv = v.squaredNorm(), uv = u.dot(v);
  return 0.5 * std::sqrt(std::max(0.0, uu * vv - uv * uv));
}

}  // namespace

double seds_error(const Mat& v_demo, const Mat& v_pred, double r, double q) {
  const char* fn = "seds_error";
  check_pair(fn, "v_demo", v_demo, "v_pred", v_pred);
  check_finite_param(fn, "r", r, 0.0);
  check_finite_param(fn, "q", q, 0.0);
  double sum = 0.0;
  for (Eigen::Index t = 0; t < v_demo.cols(); ++t) {
    const auto v = v_demo.col(t);
    const auto vh = v_pred.col(t);
    const double n = v.norm();
    const double cos_term = 1.0 - v.dot(vh) / (n * vh.norm() + kSedsEps);
    const double mag_term = (v - vh).squaredNorm() / (n * n + kSedsEps);
    sum += std::sqrt(r * cos_term * cos_term + q * mag_term);
  }
  return sum / static_cast<double>(v_demo.cols());
}

double lpvds_rmse(const Mat& v_demo, const Mat& v_pred) {
  check_pair("lpvds_rmse", "v_demo", v_demo, "v_pred", v_pred);
  const double d = static_cast<double>(v_demo.rows());
  double sum = 0.0;
  for (Eigen::Index t = 0; t < v_demo.cols(); ++t) {
    sum += std::sqrt((v_pred.col(t) - v_demo.col(t)).squaredNorm() / d);
  }
  return sum / static_cast<double>(v_demo.cols());
}

double cosine_error(const Mat& v_demo, const Mat& v_pred) {
  check_pair("cosine_error", "v_demo", v_demo, "v_pred", v_pred);
  double sum = 0.0;
  for (Eigen::Index t = 0; t < v_demo.cols(); ++t) {
    const double n = v_demo.col(t).norm() * v_pred.col(t).norm();
    // Zero vector: the angle is undefined; cos = 1 makes the sample contribute 0 (see header).
    const double c = n > 0.0 ? std::clamp(v_demo.col(t).dot(v_pred.col(t)) / n, -1.0, 1.0) : 1.0;
    sum += std::abs(1.0 - c);
  }
  return sum / static_cast<double>(v_demo.cols());
}

double rmse_away_from_attractor(const Mat& x, const Mat& v_demo, const Mat& v_pred, const Vec& attractor,
                                double radius) {
  const char* fn = "rmse_away_from_attractor";
  check_matrix(fn, "x", x);
  check_pair(fn, "v_demo", v_demo, "v_pred", v_pred);
  check_same_rows(fn, "x", x, "v_demo", v_demo);
  check_same_cols(fn, "x", x, "v_demo", v_demo);
  check_attractor(fn, x, attractor);
  check_finite_param(fn, "radius", radius, 0.0);
  double sum = 0.0;
  Eigen::Index count = 0;
  for (Eigen::Index t = 0; t < x.cols(); ++t) {
    if ((x.col(t) - attractor).norm() > radius) {
      sum += (v_demo.col(t) - v_pred.col(t)).squaredNorm();
      ++count;
    }
  }
  if (count == 0) fail(fn, "no sample is farther than radius = " + std::to_string(radius) + " from x*");
  return std::sqrt(sum / static_cast<double>(count));
}

namespace {

// The DTW recursion over n x m points with cost(i, j).
template <class Cost>
DtwResult dtw_core(Eigen::Index n, Eigen::Index m, bool open_begin, const Cost& point_cost) {
  // Two rows of (cost, path length), minimised lexicographically: least cost, then shortest path.
  std::vector<double> prev_c(m), cur_c(m);
  std::vector<int> prev_l(m), cur_l(m);
  auto better = [](double c1, int l1, double c2, int l2) { return c1 < c2 || (c1 == c2 && l1 < l2); };
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      const double cost = point_cost(i, j);
      double best_c;
      int best_l;
      if (i == 0 && (j == 0 || open_begin)) {  // open begin: a_0 may start the path at any b_j
        best_c = 0.0;
        best_l = 0;
      } else {
        best_c = kInf;
        best_l = 0;
        if (i > 0 && j > 0 && better(prev_c[j - 1], prev_l[j - 1], best_c, best_l)) {
          best_c = prev_c[j - 1];
          best_l = prev_l[j - 1];
        }
        if (i > 0 && better(prev_c[j], prev_l[j], best_c, best_l)) {
          best_c = prev_c[j];
          best_l = prev_l[j];
        }
        if (j > 0 && better(cur_c[j - 1], cur_l[j - 1], best_c, best_l)) {
          best_c = cur_c[j - 1];
          best_l = cur_l[j - 1];
        }
      }
      cur_c[j] = best_c + cost;
      cur_l[j] = best_l + 1;
    }
    std::swap(prev_c, cur_c);
    std::swap(prev_l, cur_l);
  }
  return {prev_c[m - 1], prev_l[m - 1]};
}

// dtw_with_path_length(), reporting errors as fn.
DtwResult dtw_impl(const char* fn, const Mat& a, const Mat& b, bool open_begin = false) {
  check_matrix(fn, "a", a);
  check_matrix(fn, "b", b);
  check_same_rows(fn, "a", a, "b", b);
  return dtw_core(a.cols(), b.cols(), open_begin,
                  [&](Eigen::Index i, Eigen::Index j) { return (a.col(i) - b.col(j)).norm(); });
}

}  // namespace

DtwResult dtw_with_path_length(const Mat& a, const Mat& b) { return dtw_impl("dtw_with_path_length", a, b); }

double dtw(const Mat& a, const Mat& b) { return dtw_impl("dtw", a, b).distance; }

double dtw_per_point(const Mat& a, const Mat& b) {
  const DtwResult r = dtw_impl("dtw_per_point", a, b);
  return r.distance / static_cast<double>(r.path_length);
}

double dtw_per_point_rotations(const std::vector<Mat3>& a, const std::vector<Mat3>& b) {
  if (a.empty() || b.empty()) fail("dtw_per_point_rotations", "an empty sequence of rotations");
  const DtwResult r =
      dtw_core(static_cast<Eigen::Index>(a.size()), static_cast<Eigen::Index>(b.size()), false,
               [&](Eigen::Index i, Eigen::Index j) { return rotation_angle(a[i], b[j]); });
  return r.distance / static_cast<double>(r.path_length);
}

double rotation_angle(const Mat3& a, const Mat3& b) {
  // acos of (trace(a^T b) - 1) / 2, clamped; accurate enough for an error metric in degrees.
  const double c = std::clamp(0.5 * ((a.transpose() * b).trace() - 1), -1.0, 1.0);
  return std::acos(c);
}

DtwResult dtw_open_begin(const Mat& query, const Mat& reference) {
  return dtw_impl("dtw_open_begin", query, reference, true);
}

double dtw_open_begin_per_point(const Mat& query, const Mat& reference) {
  const DtwResult r = dtw_impl("dtw_open_begin_per_point", query, reference, true);
  return r.distance / static_cast<double>(r.path_length);
}

Mat resample_by_arc_length(const Mat& a, int n) {
  const char* fn = "resample_by_arc_length";
  check_matrix(fn, "a", a);
  if (n < 2) fail(fn, "n = " + std::to_string(n) + " must be >= 2");
  const Eigen::Index T = a.cols();
  std::vector<double> s(T, 0.0);  // cumulative arc length at each column
  for (Eigen::Index t = 1; t < T; ++t) s[t] = s[t - 1] + (a.col(t) - a.col(t - 1)).norm();
  const double total = s[T - 1];
  Mat out(a.rows(), n);
  if (total == 0.0) {
    out.colwise() = a.col(0);
    return out;
  }
  out.col(0) = a.col(0);
  out.col(n - 1) = a.col(T - 1);
  Eigen::Index seg = 1;  // current segment is [seg - 1, seg]
  for (int k = 1; k < n - 1; ++k) {
    const double target = total * static_cast<double>(k) / static_cast<double>(n - 1);
    // Advance to the first segment whose end reaches target; zero-length segments are passed over because
    // their end equals their start.
    while (seg < T - 1 && s[seg] < target) ++seg;
    const double len = s[seg] - s[seg - 1];
    const double u = len > 0.0 ? std::clamp((target - s[seg - 1]) / len, 0.0, 1.0) : 1.0;
    out.col(k) = (1.0 - u) * a.col(seg - 1) + u * a.col(seg);
  }
  return out;
}

double frechet_discrete(const Mat& a, const Mat& b) {
  const char* fn = "frechet_discrete";
  check_matrix(fn, "a", a);
  check_matrix(fn, "b", b);
  check_same_rows(fn, "a", a, "b", b);
  const Eigen::Index n = a.cols(), m = b.cols();
  std::vector<double> prev(m), cur(m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      const double d = (a.col(i) - b.col(j)).norm();
      double reach;  // least coupling distance to arrive at (i, j)
      if (i == 0 && j == 0) {
        reach = 0.0;
      } else if (i == 0) {
        reach = cur[j - 1];
      } else if (j == 0) {
        reach = prev[0];
      } else {
        reach = std::min({prev[j], prev[j - 1], cur[j - 1]});
      }
      cur[j] = std::max(reach, d);
    }
    std::swap(prev, cur);
  }
  return prev[m - 1];
}

double swept_error_area(const Mat& a, const Mat& b) {
  const char* fn = "swept_error_area";
  check_matrix(fn, "a", a);
  check_matrix(fn, "b", b);
  check_same_rows(fn, "a", a, "b", b);
  check_same_cols(fn, "a", a, "b", b);
  if (a.rows() < 2) fail(fn, "needs d >= 2, got " + std::to_string(a.rows()) + " rows");
  double area = 0.0;
  for (Eigen::Index t = 0; t + 1 < a.cols(); ++t) {
    if (a.rows() == 2) {
      // Shoelace over (b_t, b_t+1, a_t+1, a_t).
      const double px[4] = {b(0, t), b(0, t + 1), a(0, t + 1), a(0, t)};
      const double py[4] = {b(1, t), b(1, t + 1), a(1, t + 1), a(1, t)};
      double twice = 0.0;
      for (int k = 0; k < 4; ++k) twice += px[k] * py[(k + 1) % 4] - px[(k + 1) % 4] * py[k];
      area += 0.5 * std::abs(twice);
    } else {
      const Vec p0 = b.col(t), p1 = b.col(t + 1), p2 = a.col(t + 1), p3 = a.col(t);
      area += triangle_area(p0, p1, p2) + triangle_area(p0, p2, p3);
    }
  }
  return area;
}

double swept_error_area_resampled(const Mat& a, const Mat& b, int n) {
  return swept_error_area(resample_by_arc_length(a, n), resample_by_arc_length(b, n));
}

double final_distance(const Mat& x, const Vec& attractor) {
  check_matrix("final_distance", "x", x);
  check_attractor("final_distance", x, attractor);
  return (x.col(x.cols() - 1) - attractor).norm();
}

double time_to_converge(const Vec& t, const Mat& x, const Vec& attractor, double radius) {
  const char* fn = "time_to_converge";
  check_matrix(fn, "x", x);
  check_attractor(fn, x, attractor);
  check_finite_param(fn, "radius", radius, 0.0);
  if (t.size() != x.cols()) {
    fail(fn, "t has " + std::to_string(t.size()) + " entries, x has " + std::to_string(x.cols()) +
                 " samples (columns)");
  }
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t(k))) fail(fn, "t(" + std::to_string(k) + ") is not finite");
    if (k > 0 && t(k) < t(k - 1)) fail(fn, "t decreases at entry " + std::to_string(k));
  }
  // Walk back from the end while inside the ball.
  Eigen::Index k = x.cols();
  while (k > 0 && (x.col(k - 1) - attractor).norm() <= radius) --k;
  return k == x.cols() ? kInf : t(k);
}

double max_distance_increase(const Mat& x, const Vec& attractor) {
  const char* fn = "max_distance_increase";
  check_matrix(fn, "x", x);
  check_attractor(fn, x, attractor);
  if (x.cols() < 2) fail(fn, "needs at least 2 samples, x has " + std::to_string(x.cols()));
  double best = -kInf;
  double v_prev = (x.col(0) - attractor).squaredNorm();
  for (Eigen::Index t = 1; t < x.cols(); ++t) {
    const double v = (x.col(t) - attractor).squaredNorm();
    best = std::max(best, v - v_prev);
    v_prev = v;
  }
  return best;
}

namespace {
void check_row_and_progress(const char* fn, const Mat& x, int row, const Eigen::RowVectorXd& progress) {
  check_matrix(fn, "x", x);
  if (row < 0 || row >= x.rows())
    fail(fn, "row " + std::to_string(row) + " is outside the path's " + std::to_string(x.rows()) + " rows");
  if (progress.size() != x.cols())
    fail(fn, "progress has " + std::to_string(progress.size()) + " entries, the path " +
                 std::to_string(x.cols()) + " samples");
  if (!progress.allFinite()) fail(fn, "progress contains NaN or Inf");
}
}  // namespace

std::vector<Dip> find_dips(const Mat& x, int row, const Eigen::RowVectorXd& progress, double prominence) {
  const char* fn = "find_dips";
  check_row_and_progress(fn, x, row, progress);
  if (!(prominence > 0) || !std::isfinite(prominence)) fail(fn, "prominence must be positive and finite");
  const Eigen::Index n = x.cols();
  const auto z = x.row(row);
  auto peak_between = [&](Eigen::Index a, Eigen::Index b) {
    Eigen::Index best = a;
    for (Eigen::Index k = a; k <= b; ++k)
      if (z[k] > z[best]) best = k;
    return best;
  };
  std::vector<Eigen::Index> dips;
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    if (!(z[k] < z[k - 1] && z[k] <= z[k + 1])) continue;
    if (z.head(k).maxCoeff() - z[k] < prominence || z.tail(n - k).maxCoeff() - z[k] < prominence) continue;
    // Two minima with less than `prominence` of rise between them are one dip (a bump at its bottom): keep
    // the lower.
    if (!dips.empty() && z[peak_between(dips.back(), k)] - std::max(z[dips.back()], z[k]) < prominence) {
      if (z[k] < z[dips.back()]) dips.back() = k;
      continue;
    }
    dips.push_back(k);
  }
  std::vector<Dip> out;
  for (size_t i = 0; i < dips.size(); ++i) {
    Dip d;
    d.index = dips[i];
    d.depth = z[dips[i]];
    d.lo = i > 0 ? progress[peak_between(dips[i - 1], dips[i])] : -kInf;
    d.hi = i + 1 < dips.size() ? progress[peak_between(dips[i], dips[i + 1])] : kInf;
    out.push_back(d);
  }
  return out;
}

double dip_error(const Mat& path, int row, const Eigen::RowVectorXd& progress, const Dip& dip,
                 Eigen::Index k0) {
  const char* fn = "dip_error";
  check_row_and_progress(fn, path, row, progress);
  if (k0 < 0) fail(fn, "k0 must be >= 0");
  double lowest = kInf;
  for (Eigen::Index k = k0; k < path.cols(); ++k)
    if (progress[k] >= dip.lo && progress[k] < dip.hi) lowest = std::min(lowest, path(row, k));
  return std::isfinite(lowest) ? lowest - dip.depth : std::numeric_limits<double>::quiet_NaN();
}

double excursion_against_heading(const Vec& t, const Mat& x, Eigen::Index k0, const Vec& t_ref,
                                 const Mat& ref, double lookahead) {
  if (t.size() != x.cols() || t_ref.size() != ref.cols() || x.rows() != ref.rows() || ref.cols() < 1)
    throw std::invalid_argument("excursion_against_heading: x is " + std::to_string(x.rows()) + "x" +
                                std::to_string(x.cols()) + " with " + std::to_string(t.size()) +
                                " times, ref is " + std::to_string(ref.rows()) + "x" +
                                std::to_string(ref.cols()) + " with " + std::to_string(t_ref.size()) +
                                " times (need matching rows, one time per column, ref non-empty)");
  if (k0 < 0 || k0 >= x.cols())
    throw std::invalid_argument("excursion_against_heading: k0 = " + std::to_string(k0) + " outside [0, " +
                                std::to_string(x.cols()) + ")");
  if (!(lookahead > 0)) throw std::invalid_argument("excursion_against_heading: lookahead must be > 0");
  const Vec p0 = x.col(k0);
  Eigen::Index j0 = 0;
  (ref.colwise() - p0).colwise().squaredNorm().minCoeff(&j0);
  Eigen::Index j1 = j0;
  double arc = 0;
  while (j1 + 1 < ref.cols() && arc < lookahead) {
    arc += (ref.col(j1 + 1) - ref.col(j1)).norm();
    ++j1;
  }
  if (arc < lookahead) return 0;  // the reference ends here: no heading left to go against
  const Vec u = (ref.col(j1) - ref.col(j0)).normalized();
  Eigen::Index j_end = j1;
  while (j_end + 1 < ref.cols() && (ref.col(j_end + 1) - ref.col(j0)).dot(u) >= 0) ++j_end;
  const double window = t_ref[j_end] - t_ref[j0];
  double worst = 0;
  for (Eigen::Index k = k0; k < x.cols() && t[k] - t[k0] <= window + 1e-12; ++k)
    worst = std::max(worst, -(x.col(k) - p0).dot(u));
  return worst;
}

}  // namespace andp::metrics
