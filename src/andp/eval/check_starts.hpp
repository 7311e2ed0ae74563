#pragma once
// Where the stability check and the convergence times start their rollouts, and when they call a start
// converged: a box around the data and a radius relative to its extent.
#include <cstdint>

#include "andp/core/types.hpp"

namespace andp {

// The starts of the checks: column k holds start k, entries uniform in box_scale x the bounding box of
// `data` (d x M) about its centre, drawn in order from mt19937_64(seed) (a degenerate extent gets a
// small box). Exposed so that tests can reproduce them.
Mat sample_starts(const Mat& data, double box_scale, int count, uint64_t seed);
// The radius of the checks: converge_fraction x |extent of data's first controlled_dim rows|.
double convergence_radius(const Mat& data, int controlled_dim, double converge_fraction);
// R0: the largest |x_c - attractor| over the corners of box_scale x the data's bounding box.
double farthest_start(const Mat& data, const Vec& attractor, double box_scale);

}  // namespace andp
