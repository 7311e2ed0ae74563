#include "andp/plot/figures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace andp::plot {

// ---------------------------------------------------------------------------------------------------------
// Field plot.

namespace {

void check_trajectories(const std::vector<Mat>& trajs, const char* name, int rows, int dim_x, int dim_y) {
  for (size_t i = 0; i < trajs.size(); ++i) {
    const Mat& m = trajs[i];
    const std::string id = std::string("plot_field: ") + name + "[" + std::to_string(i) + "]";
    if (m.rows() != rows)
      throw std::invalid_argument(id + " has " + std::to_string(m.rows()) +
                                  " rows, field.state_dim() = " + std::to_string(rows));
    if (m.cols() < 1) throw std::invalid_argument(id + " has no samples");
    for (int c = 0; c < m.cols(); ++c)
      if (!std::isfinite(m(dim_x, c)) || !std::isfinite(m(dim_y, c)))
        throw std::invalid_argument(id + " column " + std::to_string(c) + " is not finite");
  }
}

struct FieldLayout {
  cv::Rect area;
};

FieldLayout field_layout(const FieldPlotConfig& cfg) {
  const int top = cfg.title.empty() ? 25 : 60;
  return {cv::Rect(95, top, cfg.width - 95 - 30, cfg.height - top - 75)};
}

void check_field_config(const VelocityField& field, const FieldPlotConfig& cfg) {
  check_image_size("plot_field", cfg.width, cfg.height);
  const int dc = field.controlled_dim();
  for (auto [name, dim] : {std::pair<const char*, int>{"dim_x", cfg.dim_x}, {"dim_y", cfg.dim_y}})
    if (dim < 0 || dim >= dc)
      throw std::invalid_argument(std::string("plot_field: FieldPlotConfig.") + name + " = " +
                                  std::to_string(dim) + " must be a controlled dimension in [0, " +
                                  std::to_string(dc) + ")");
  if (cfg.dim_x == cfg.dim_y) throw std::invalid_argument("plot_field: FieldPlotConfig.dim_x == dim_y");
  if (cfg.grid < 0 || cfg.grid > 500)
    throw std::invalid_argument("plot_field: FieldPlotConfig.grid = " + std::to_string(cfg.grid) +
                                " must be in [0, 500]");
  if (!(cfg.margin_fraction >= 0.0) || !(cfg.margin_fraction <= 10.0))
    throw std::invalid_argument("plot_field: FieldPlotConfig.margin_fraction = " +
                                std::to_string(cfg.margin_fraction) + " must be in [0, 10]");
}

std::vector<cv::Point2d> project(const Mat& m, int dim_x, int dim_y) {
  std::vector<cv::Point2d> pts(m.cols());
  for (int c = 0; c < m.cols(); ++c) pts[c] = {m(dim_x, c), m(dim_y, c)};
  return pts;
}

// The state the slice passes through: zeros, or `slice_state` checked against the field.
Vec slice_through(const VelocityField& field, const Vec* slice_state) {
  const int d = field.state_dim();
  if (!slice_state) return Vec::Zero(d);
  if (slice_state->size() != d)
    throw std::invalid_argument("plot_field: slice_state has " + std::to_string(slice_state->size()) +
                                " entries, field.state_dim() = " + std::to_string(d));
  if (!slice_state->allFinite()) throw std::invalid_argument("plot_field: slice_state is not finite");
  return *slice_state;
}

// Streamlines: from each seed, follow the field's direction for a fixed length in pixels, so that every
// streamline is equally visible whatever the local speed; an arrowhead shows the direction.
void draw_streamlines(cv::Mat& canvas, const Axes& axes, VelocityField& field, Vec state,
                      const FieldPlotConfig& cfg) {
  Vec v = Vec::Zero(field.controlled_dim());
  const double sx = axes.pixels_per_x(), sy = axes.pixels_per_y();
  const double cell_px = std::min(axes.area().width, axes.area().height) / static_cast<double>(cfg.grid);
  const double length_px = 0.8 * cell_px, h = 1.0;  // h: step in pixels
  const int steps = std::max(2, static_cast<int>(length_px / h));
  // Direction in pixel space at data point p; false where the field vanishes.
  const auto direction = [&](cv::Point2d p, cv::Point2d& dir) {
    state(cfg.dim_x) = p.x;
    state(cfg.dim_y) = p.y;
    field.evaluate(state, v);
    if (!std::isfinite(v(cfg.dim_x)) || !std::isfinite(v(cfg.dim_y)))
      throw std::runtime_error("plot_field: field velocity is not finite at (" + std::to_string(p.x) + ", " +
                               std::to_string(p.y) + ")");
    const cv::Point2d q(v(cfg.dim_x) * sx, -v(cfg.dim_y) * sy);
    const double n = std::hypot(q.x, q.y);
    if (!(n > 1e-300)) return false;
    dir = q * (1.0 / n);
    return true;
  };
  const double cx = (axes.x_hi() - axes.x_lo()) / cfg.grid, cy = (axes.y_hi() - axes.y_lo()) / cfg.grid;
  std::vector<cv::Point2d> line;
  for (int i = 0; i < cfg.grid; ++i)
    for (int j = 0; j < cfg.grid; ++j) {
      cv::Point2d p(axes.x_lo() + (i + 0.5) * cx, axes.y_lo() + (j + 0.5) * cy);
      line.assign(1, p);
      cv::Point2d prev_dir(0, 0), d1, d2;
      for (int k = 0; k < steps; ++k) {
        if (!direction(p, d1)) break;
        // Midpoint (RK2) step of h pixels, mapped back to data units.
        const cv::Point2d mid(p.x + 0.5 * h * d1.x / sx, p.y - 0.5 * h * d1.y / sy);
        if (!direction(mid, d2)) break;
        // The direction flips when a step crosses the attractor: stop there rather than jitter.
        if (k > 0 && d2.dot(prev_dir) < 0.0) break;
        prev_dir = d2;
        p = {p.x + h * d2.x / sx, p.y - h * d2.y / sy};
        line.push_back(p);
      }
      if (line.size() < 3) continue;
      axes.draw_polyline(canvas, line, kStreamColour, 1);
      axes.draw_arrowhead(canvas, line.back(), prev_dir, kStreamColour);  // at the tip, the last direction
    }
}

// Demos (thin) and rollouts (thick), their start points, and the attractor if the field has one on these
// axes (returns whether it has).
bool draw_trajectories(cv::Mat& canvas, const Axes& axes, const VelocityField& field,
                       const std::vector<Mat>& demos, const std::vector<Mat>& rollouts,
                       const FieldPlotConfig& cfg) {
  for (const Mat& m : demos) axes.draw_polyline(canvas, project(m, cfg.dim_x, cfg.dim_y), kDemoColour, 2);
  for (const Mat& m : rollouts)
    axes.draw_polyline(canvas, project(m, cfg.dim_x, cfg.dim_y), kRolloutColour, 3);
  // Demo starts last: a rollout started from a demo's start then shows the demo's marker, as in the legend.
  for (const Mat& m : rollouts)
    axes.draw_marker(canvas, {m(cfg.dim_x, 0), m(cfg.dim_y, 0)}, Marker::kOpenCircle, kRolloutColour, 5);
  for (const Mat& m : demos)
    axes.draw_marker(canvas, {m(cfg.dim_x, 0), m(cfg.dim_y, 0)}, Marker::kOpenCircle, kDemoColour, 5);
  const Vec a = field.attractor();
  const bool has_attractor = a.size() > std::max(cfg.dim_x, cfg.dim_y);
  if (has_attractor)
    axes.draw_marker(canvas, {a(cfg.dim_x), a(cfg.dim_y)}, Marker::kStar, kAttractorColour, 12);
  return has_attractor;
}

std::vector<LegendEntry> field_legend(const FieldPlotConfig& cfg, bool has_demos, bool has_rollouts,
                                      bool has_attractor) {
  std::vector<LegendEntry> legend;
  if (cfg.grid > 0) legend.push_back({"streamlines", kStreamColour, Marker::kLine, 1});
  if (has_demos) legend.push_back({"demonstrations", kDemoColour, Marker::kLine, 2});
  if (has_rollouts) legend.push_back({"rollouts", kRolloutColour, Marker::kLine, 3});
  if (has_demos || has_rollouts)
    legend.push_back({"start", has_demos ? kDemoColour : kRolloutColour, Marker::kOpenCircle});
  if (has_attractor) legend.push_back({"attractor", kAttractorColour, Marker::kStar});
  return legend;
}

}  // namespace

Axes field_plot_axes(const VelocityField& field, const std::vector<Mat>& demos,
                     const std::vector<Mat>& rollouts, const FieldPlotConfig& cfg) {
  check_field_config(field, cfg);
  const int d = field.state_dim();
  check_trajectories(demos, "demos", d, cfg.dim_x, cfg.dim_y);
  check_trajectories(rollouts, "rollouts", d, cfg.dim_x, cfg.dim_y);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double x_lo = kInf, x_hi = -kInf, y_lo = kInf, y_hi = -kInf;
  const auto include = [&](double x, double y) {
    x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x), y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
  };
  for (const auto* set : {&demos, &rollouts})
    for (const Mat& m : *set) {
      include(m.row(cfg.dim_x).minCoeff(), m.row(cfg.dim_y).minCoeff());
      include(m.row(cfg.dim_x).maxCoeff(), m.row(cfg.dim_y).maxCoeff());
    }
  const Vec a = field.attractor();
  if (a.size() > std::max(cfg.dim_x, cfg.dim_y) && std::isfinite(a(cfg.dim_x)) && std::isfinite(a(cfg.dim_y)))
    include(a(cfg.dim_x), a(cfg.dim_y));
  if (!std::isfinite(x_lo)) x_lo = -1, x_hi = 1, y_lo = -1, y_hi = 1;  // nothing to show: the unit square
  pad_range(x_lo, x_hi, cfg.margin_fraction);
  pad_range(y_lo, y_hi, cfg.margin_fraction);
  const cv::Rect area = field_layout(cfg).area;
  if (cfg.equal_aspect) {
    // Widen the tighter axis so one data unit is the same number of pixels on both.
    const double upp = std::max((x_hi - x_lo) / area.width, (y_hi - y_lo) / area.height);
    const double xm = 0.5 * (x_lo + x_hi), ym = 0.5 * (y_lo + y_hi);
    x_lo = xm - 0.5 * upp * area.width, x_hi = xm + 0.5 * upp * area.width;
    y_lo = ym - 0.5 * upp * area.height, y_hi = ym + 0.5 * upp * area.height;
  }
  return Axes(area, x_lo, x_hi, y_lo, y_hi, 9, 9);
}

cv::Mat plot_field(VelocityField& field, const std::vector<Mat>& demos, const std::vector<Mat>& rollouts,
                   const FieldPlotConfig& cfg, const Vec* slice_state) {
  const Axes axes = field_plot_axes(field, demos, rollouts, cfg);
  const Vec state = slice_through(field, slice_state);
  cv::Mat canvas(cfg.height, cfg.width, CV_8UC3, kWhite);
  axes.draw_grid(canvas);
  if (cfg.grid > 0) draw_streamlines(canvas, axes, field, state, cfg);
  const bool has_attractor = draw_trajectories(canvas, axes, field, demos, rollouts, cfg);
  axes.draw_frame(canvas);
  axes.draw_x_label(canvas, cfg.x_label.empty() ? "x[" + std::to_string(cfg.dim_x) + "]" : cfg.x_label);
  axes.draw_y_label(canvas, cfg.y_label.empty() ? "x[" + std::to_string(cfg.dim_y) + "]" : cfg.y_label);
  axes.draw_legend(canvas, field_legend(cfg, !demos.empty(), !rollouts.empty(), has_attractor));
  draw_title(canvas, cfg.title);
  return canvas;
}

// ---------------------------------------------------------------------------------------------------------
// Time series.

namespace {

// Checks the series against each other and the config; returns their number of rows (one panel each).
int check_series(const std::vector<Series>& series, const TimeSeriesPlotConfig& cfg) {
  check_image_size("plot_time_series", cfg.width, cfg.height);
  if (series.empty()) throw std::invalid_argument("plot_time_series: no series");
  const int dims = static_cast<int>(series[0].x.rows());
  if (dims < 1) throw std::invalid_argument("plot_time_series: series[0] has no rows");
  for (size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    const std::string id = "plot_time_series: series[" + std::to_string(i) + "] '" + s.label + "'";
    if (s.x.rows() != dims)
      throw std::invalid_argument(id + " has " + std::to_string(s.x.rows()) + " rows, series[0] has " +
                                  std::to_string(dims));
    if (s.t.size() != s.x.cols() || s.t.size() < 1)
      throw std::invalid_argument(id + ": t has " + std::to_string(s.t.size()) + " entries, x has " +
                                  std::to_string(s.x.cols()) + " columns (need equal and >= 1)");
    for (int c = 0; c < s.x.cols(); ++c)
      if (!std::isfinite(s.t(c)) || !s.x.col(c).allFinite())
        throw std::invalid_argument(id + " column " + std::to_string(c) + " is not finite");
  }
  if (!cfg.dim_names.empty() && static_cast<int>(cfg.dim_names.size()) != dims)
    throw std::invalid_argument("plot_time_series: TimeSeriesPlotConfig.dim_names has " +
                                std::to_string(cfg.dim_names.size()) + " names for " + std::to_string(dims) +
                                " dimensions");
  return dims;
}

}  // namespace

cv::Mat plot_time_series(const std::vector<Series>& series, const TimeSeriesPlotConfig& cfg) {
  const int dims = check_series(series, cfg);
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  for (const Series& s : series) t_lo = std::min(t_lo, s.t.minCoeff()), t_hi = std::max(t_hi, s.t.maxCoeff());
  if (!(t_hi > t_lo)) pad_range(t_lo, t_hi, 0.0);

  std::vector<LegendEntry> legend;
  for (const Series& s : series)
    if (!s.label.empty()) legend.push_back({s.label, s.colour, Marker::kLine, 2, s.dashed});
  // The legend sits in the header, right-aligned, so that it never hides data in the short panels; on the
  // title's row if both fit, else on a row of its own below it.
  const int bottom = 70, left = 110, right = 30, gap = 16;
  int top = cfg.title.empty() ? 20 : 55;
  double legend_y = 30.0;
  if (!legend.empty()) {
    const int title_w = title_width(cfg.title);
    const bool share_row =
        cfg.title.empty() || cfg.width / 2 + title_w / 2 + 30 < cfg.width - right - legend_row_width(legend);
    if (cfg.title.empty()) {
      top = 45;
      legend_y = 22.0;
    } else if (!share_row) {
      legend_y = top + 2.0;
      top += 26;
    }
  }
  const int panel_h = (cfg.height - top - bottom - gap * (dims - 1)) / dims;
  if (panel_h < 40)
    throw std::invalid_argument("plot_time_series: " + std::to_string(dims) +
                                " panels do not fit in height " + std::to_string(cfg.height) + " px");
  const int y_ticks = panel_h >= 160 ? 6 : (panel_h >= 90 ? 4 : 3);

  cv::Mat canvas(cfg.height, cfg.width, CV_8UC3, kWhite);

  std::vector<cv::Point2d> pts;
  for (int dim = 0; dim < dims; ++dim) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Series& s : series)
      lo = std::min(lo, s.x.row(dim).minCoeff()), hi = std::max(hi, s.x.row(dim).maxCoeff());
    pad_range(lo, hi, 0.08);
    const cv::Rect area(left, top + dim * (panel_h + gap), cfg.width - left - right, panel_h);
    const Axes axes(area, t_lo, t_hi, lo, hi, 11, y_ticks);
    axes.draw_grid(canvas);
    for (const Series& s : series) {
      pts.resize(s.t.size());
      for (int c = 0; c < s.t.size(); ++c) pts[c] = {s.t(c), s.x(dim, c)};
      axes.draw_polyline(canvas, pts, s.colour, 2, s.dashed);
    }
    const bool last = dim == dims - 1;
    axes.draw_frame(canvas, last, true);
    axes.draw_y_label(canvas, cfg.dim_names.empty() ? "x[" + std::to_string(dim) + "]" : cfg.dim_names[dim]);
    if (last) axes.draw_x_label(canvas, cfg.time_label);
  }
  draw_legend_row(canvas, legend, {double(cfg.width - right), legend_y});
  draw_title(canvas, cfg.title);
  return canvas;
}

}  // namespace andp::plot
