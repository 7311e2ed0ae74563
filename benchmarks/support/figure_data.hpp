#pragma once
// The data behind the drivers' figures as small CSVs in <results>/figure_data/, from which the matplotlib
// module (python/andp_figures) draws the paper's vector figures without any compiled code. Trajectories are
// subsampled (committed results stay small); numbers have 5 significant digits.
#include <string>
#include <vector>

#include "andp/core/velocity_field.hpp"
#include "andp/plot/plot.hpp"

namespace andp::bench {

// <dir>/figure_data/<stem>.csv, the folder created.
std::string figure_data_path(const std::string& dir, const std::string& stem);

// A 2-D field figure: columns kind,index,x,y,u,v. kind "grid": an n x n grid of the field's velocity (u, v)
// over the axes plot::plot_field draws (plot::field_plot_axes), row by row; "demo" / "rollout": the points of
// demo / rollout `index` (about max_points each, equally spaced along the path, first and last kept; u, v
// empty); "attractor": the field's attractor, if it has one. Throws std::invalid_argument for n < 2 or
// max_points < 2.
void write_field_csv(const std::string& path, VelocityField& field, const std::vector<Mat>& demos,
                     const std::vector<Mat>& rollouts, const plot::FieldPlotConfig& cfg, int grid = 16,
                     int max_points = 60);

// A time-series figure: columns series,group,t,<dim_names...>; one group name per series (the legend entry,
// e.g. "ANDP"; series of one group are drawn alike). At most max_points samples per series, first and last
// kept. Throws std::invalid_argument for mismatched sizes or a name holding a comma, quote or newline.
void write_time_series_csv(const std::string& path, const std::vector<plot::Series>& series,
                           const std::vector<std::string>& groups, const std::vector<std::string>& dim_names,
                           int max_points = 200);

}  // namespace andp::bench
