#include "support/figure_data.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "common/run_info.hpp"

namespace andp::bench {
namespace {

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5g", v);
  return buf;
}

// Column indices 0, s, 2s, ... and the last, at most max_points of them.
std::vector<int> subsample(int n, int max_points) {
  std::vector<int> out;
  if (n <= 0) return out;
  const int step = (n + max_points - 2) / (max_points - 1);
  for (int k = 0; k < n - 1; k += std::max(step, 1)) out.push_back(k);
  out.push_back(n - 1);
  return out;
}

// Columns of the 2-D path (rows a, b of m) at about equal arc length, first and last kept, at most
// max_points + 1: a rollout spends most of its samples near the attractor, where equal time steps would leave
// its fast part as a few corners.
std::vector<int> subsample_path(const Mat& m, int a, int b, int max_points) {
  const int n = static_cast<int>(m.cols());
  std::vector<double> s(n, 0.0);
  for (int k = 1; k < n; ++k) s[k] = s[k - 1] + std::hypot(m(a, k) - m(a, k - 1), m(b, k) - m(b, k - 1));
  std::vector<int> out;
  if (n == 0) return out;
  const double step = s[n - 1] / (max_points - 1);
  double next = 0;
  for (int k = 0; k < n - 1; ++k)
    if (s[k] >= next) {
      out.push_back(k);
      next = s[k] + step;
    }
  out.push_back(n - 1);
  return out;
}

void check_name(const std::string& name, const char* what) {
  if (name.find_first_of(",\"\n\r") != std::string::npos)
    throw std::invalid_argument(std::string("figure data: ") + what + " '" + name +
                                "' holds a comma, quote or newline");
}

}  // namespace

std::string figure_data_path(const std::string& dir, const std::string& stem) {
  std::filesystem::create_directories(dir + "/figure_data");
  return dir + "/figure_data/" + stem + ".csv";
}

void write_field_csv(const std::string& path, VelocityField& field, const std::vector<Mat>& demos,
                     const std::vector<Mat>& rollouts, const plot::FieldPlotConfig& cfg, int grid,
                     int max_points) {
  if (grid < 2) throw std::invalid_argument("write_field_csv: grid must be >= 2");
  if (max_points < 2) throw std::invalid_argument("write_field_csv: max_points must be >= 2");
  const plot::Axes axes = plot::field_plot_axes(field, demos, rollouts, cfg);
  std::ostringstream os;
  os << "kind,index,x,y,u,v\n";
  // The slice plot_field draws: zeros outside the two plotted dimensions.
  Vec state = Vec::Zero(field.state_dim()), v(field.controlled_dim());
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j) {
      const double x = axes.x_lo() + (axes.x_hi() - axes.x_lo()) * j / (grid - 1);
      const double y = axes.y_lo() + (axes.y_hi() - axes.y_lo()) * i / (grid - 1);
      state(cfg.dim_x) = x;
      state(cfg.dim_y) = y;
      field.evaluate(state, v);
      os << "grid," << i * grid + j << "," << num(x) << "," << num(y) << "," << num(v(cfg.dim_x)) << ","
         << num(v(cfg.dim_y)) << "\n";
    }
  auto paths = [&](const std::vector<Mat>& ms, const char* kind) {
    for (size_t k = 0; k < ms.size(); ++k)
      for (const int c : subsample_path(ms[k], cfg.dim_x, cfg.dim_y, max_points))
        os << kind << "," << k << "," << num(ms[k](cfg.dim_x, c)) << "," << num(ms[k](cfg.dim_y, c))
           << ",,\n";
  };
  paths(demos, "demo");
  paths(rollouts, "rollout");
  const Vec a = field.attractor();
  if (a.size() > std::max(cfg.dim_x, cfg.dim_y))
    os << "attractor,0," << num(a(cfg.dim_x)) << "," << num(a(cfg.dim_y)) << ",,\n";
  write_file_atomic(path, os.str());
}

void write_time_series_csv(const std::string& path, const std::vector<plot::Series>& series,
                           const std::vector<std::string>& groups, const std::vector<std::string>& dim_names,
                           int max_points) {
  if (max_points < 2) throw std::invalid_argument("write_time_series_csv: max_points must be >= 2");
  if (groups.size() != series.size())
    throw std::invalid_argument("write_time_series_csv: " + std::to_string(groups.size()) + " groups for " +
                                std::to_string(series.size()) + " series");
  std::ostringstream os;
  os << "series,group,t";
  for (const auto& n : dim_names) {
    check_name(n, "dimension name");
    os << "," << n;
  }
  os << "\n";
  for (size_t s = 0; s < series.size(); ++s) {
    const plot::Series& se = series[s];
    check_name(groups[s], "group");
    if (se.x.rows() != static_cast<Eigen::Index>(dim_names.size()) || se.t.size() != se.x.cols())
      throw std::invalid_argument("write_time_series_csv: series " + std::to_string(s) + " is " +
                                  std::to_string(se.x.rows()) + " x " + std::to_string(se.x.cols()) +
                                  " with " + std::to_string(se.t.size()) + " times, expected " +
                                  std::to_string(dim_names.size()) + " rows");
    for (const int c : subsample(static_cast<int>(se.x.cols()), max_points)) {
      os << s << "," << groups[s] << "," << num(se.t[c]);
      for (int r = 0; r < se.x.rows(); ++r) os << "," << num(se.x(r, c));
      os << "\n";
    }
  }
  write_file_atomic(path, os.str());
}

}  // namespace andp::bench
