#pragma once
// Publication figures drawn with OpenCV (the only drawing library in the stack): the learned field's
// streamlines with demonstrations and rollouts on a 2-D slice, and stacked time-series panels.
// Conventions: those of canvas.hpp; trajectories are d x T matrices (samples are columns).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "andp/core/velocity_field.hpp"
#include "andp/plot/canvas.hpp"

namespace andp::plot {

struct FieldPlotConfig {
  int width = 900, height = 800;  // px
  int dim_x = 0, dim_y = 1;       // state entries on the axes; both must be controlled
  int grid = 30;                  // streamline seeds per axis (0 = no streamlines)
  double margin_fraction = 0.15;  // of the data extent, added on each side
  std::string title;
  std::string x_label, y_label;  // empty: "x[dim_x]", "x[dim_y]"
  bool equal_aspect = true;      // same data units per pixel on both axes, as a phase portrait should be
};

// The axes plot_field draws on: bounds = union of the demos', rollouts' and attractor's extents on
// (dim_x, dim_y), plus margin_fraction on each side. Exposed so callers (and tests) can map data to pixels.
Axes field_plot_axes(const VelocityField& field, const std::vector<Mat>& demos,
                     const std::vector<Mat>& rollouts, const FieldPlotConfig& cfg);

// Streamlines of `field` on the slice through `slice_state` (zeros if null) spanned by dims dim_x and dim_y,
// demos (thin, kDemoColour), rollouts (thick, kRolloutColour), start points, the attractor (a star) and a
// legend. Each demo/rollout is state_dim x T. Throws std::invalid_argument naming the bad argument
// (dimensions, NaN/Inf, config), std::runtime_error if the field returns non-finite velocities.
cv::Mat plot_field(VelocityField& field, const std::vector<Mat>& demos, const std::vector<Mat>& rollouts,
                   const FieldPlotConfig& cfg, const Vec* slice_state = nullptr);

struct Series {
  Vec t;              // s, one entry per column of x
  Mat x;              // d x T
  std::string label;  // legend text; empty: not in the legend
  cv::Scalar colour;
  bool dashed = false;
};

struct TimeSeriesPlotConfig {
  int width = 1200, height = 800;      // px
  std::vector<std::string> dim_names;  // one per row of x, or empty for "x[i]"
  std::string title;
  std::string time_label = "time [s]";
};

// One stacked panel per dimension over a shared time axis, every series in every panel, legend (labelled
// series) in the header. All series must have the same number of rows. Throws std::invalid_argument naming
// the bad series.
cv::Mat plot_time_series(const std::vector<Series>& series, const TimeSeriesPlotConfig& cfg);

}  // namespace andp::plot
