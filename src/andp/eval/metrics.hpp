#pragma once
// Trajectory and velocity-field metrics of the stable-DS literature (SEDS, LPV-DS, CLF-DM, ANDP), with the
// definitions their public evaluation code uses (RMSE, e-dot and DTWD as in LPV-DS's ds-opt scripts).
//
// Conventions:
// - Samples are COLUMNS: a trajectory (or a velocity field sampled along one) of T samples of dimension d
//   is a d x T matrix. Positions and velocities are in whatever units the caller uses (LASA: tablet units,
//   tablet units / s); every metric states the units of its result.
// - Velocity-field metrics compare v_demo(:, t) with the learned field's v_pred(:, t) = f(x_t) at the demo
//   states (no rollout). Rollout metrics compare two paths.
// - Validation: empty inputs, mismatched rows or sample counts, NaN or Inf entries and out-of-range
//   parameters throw std::invalid_argument whose message names the function and the problem, e.g.
//   "dtw: a has 2 rows, b has 3". Nothing is silently clipped or defaulted.
// - None of these is meant for the control loop: they may allocate (at most O(T) scratch).
#include <vector>

#include "andp/core/types.hpp"
#include "andp/data/orientation.hpp"

namespace andp::metrics {

// ---- Velocity-field metrics (evaluated at demo states) -----------------------------------------------

// SEDS error (Khansari-Zadeh & Billard 2011), dimensionless:
//   mean_t sqrt( r (1 - v.v^ / (|v||v^| + eps))^2 + q |v - v^|^2 / (|v|^2 + eps) ),  eps = 1e-20,
// with v = v_demo(:, t) and v^ = v_pred(:, t). |v| is the norm of the demo velocity (not of its x entry, as
// some public code has it). Taken literally: a sample where either velocity is zero contributes at least
// sqrt(r) (the cosine term sees v.v^ = 0), e.g. the zero end velocity of every LASA demo.
double seds_error(const Mat& v_demo, const Mat& v_pred, double r = 0.6, double q = 0.4);

// LPV-DS RMSE (Figueroa & Billard 2018), velocity units: mean_t sqrt( mean_d (v^_t - v_t)_d^2 ).
double lpvds_rmse(const Mat& v_demo, const Mat& v_pred);

// LPV-DS e-dot, dimensionless in [0, 2]: mean_t |1 - cos angle(v_t, v^_t)|. If either vector is exactly
// zero the angle is undefined; we take cos = 1 there, so that sample contributes 0 (it still counts in the
// mean).
double cosine_error(const Mat& v_demo, const Mat& v_pred);

// The RMSE of the ANDP paper's V_rmse, velocity units: sqrt( mean_t |v_t - v^_t|^2 ) over the samples with
// |x_t - x*| > radius, which leaves out the end of the demo where the field is pinned to zero. Throws if no
// sample qualifies.
double rmse_away_from_attractor(const Mat& x, const Mat& v_demo, const Mat& v_pred, const Vec& attractor,
                                double radius = 1e-3);

// ---- Path metrics (rollout vs demo) ------------------------------------------------------------------

// Unnormalised dynamic time warping (LPV-DS "DTWD"), position units x points: the sum of Euclidean costs
// |a_i - b_j| along the optimal warping path, steps (1,0), (0,1), (1,1), no window. It grows with the
// number of points, so only compare it at equal sampling. O(T_a T_b) time, O(T_b) memory.
double dtw(const Mat& a, const Mat& b);

struct DtwResult {
  double distance = 0.0;  // as dtw()
  int path_length = 0;    // number of (i, j) cells on the optimal path, in [max(T_a, T_b), T_a + T_b - 1]
};

// dtw() plus the length of the optimal warping path. Where several paths reach the minimal cost (exact
// ties), the shortest of them is the one counted.
DtwResult dtw_with_path_length(const Mat& a, const Mat& b);

// DTW / N in position units, where N is the length of the optimal warping path (not T_a or T_b): the mean
// matched distance, comparable across sampling rates.
double dtw_per_point(const Mat& a, const Mat& b);
// The angle [rad] of the rotation between a and b, and dtw_per_point of two sequences of rotations with that
// angle as the cost (the geodesic distance on SO(3)): a pose policy's orientation error in radians.
double rotation_angle(const Mat3& a, const Mat3& b);
double dtw_per_point_rotations(const std::vector<Mat3>& a, const std::vector<Mat3>& b);

// Open-begin (subsequence-start) DTW: the whole of `query` is matched against a suffix of `reference`
// starting at any column, both ending at their last columns. Equals min over j0 of
// dtw_with_path_length(query, reference.middleCols(j0, ...)) (cost first, then the shorter path). Used to ask
// whether the motion after an event (the sign switch) follows a demo from wherever it joins it.
DtwResult dtw_open_begin(const Mat& query, const Mat& reference);
double dtw_open_begin_per_point(const Mat& query, const Mat& reference);

// n >= 2 points equally spaced in arc length along the polyline through the columns of a, by linear
// interpolation. The first and last columns are kept exactly. Repeated consecutive points (zero-length
// segments) are skipped; if the whole curve has zero length (incl. a single column), the result is n
// copies of its point.
Mat resample_by_arc_length(const Mat& a, int n);

// Discrete Frechet distance (Eiter & Mannila 1994), position units: the coupling distance over monotone
// couplings of the two point sequences. Iterative DP, O(T_a T_b) time, O(T_b) memory. The literature
// resamples both curves by arc length first (resample_by_arc_length); this function does not.
double frechet_discrete(const Mat& a, const Mat& b);

// Swept error area (SEA), squared position units: sum over t of the area of the quadrilateral
// (b_t, b_t+1, a_t+1, a_t) between the time-aligned curves a (x, demo) and b (x^, reproduction).
// Variant: d = 2 uses the shoelace formula, |signed area|; where the two segments cross (a "bow tie") the
// two lobes partly cancel, unlike the convex-hull variant of some public code, which overestimates instead.
// d > 2 uses the sum of the triangle areas (b_t, b_t+1, a_t+1) + (b_t, a_t+1, a_t), which equals the
// shoelace value for a planar convex quadrilateral. Requires equal sample counts (throws otherwise) and
// d >= 2.
double swept_error_area(const Mat& a, const Mat& b);

// SEA after resampling both curves to n points by arc length: the variant for curves of unequal lengths.
double swept_error_area_resampled(const Mat& a, const Mat& b, int n);

// ---- Convergence -------------------------------------------------------------------------------------

// |x(:, T-1) - x*|, position units.
double final_distance(const Mat& x, const Vec& attractor);

// The earliest sample time t_k after which the trajectory stays within radius (|x_j - x*| <= radius for
// every j >= k) until its end, in the units of t. +infinity if the last sample is outside radius. Sample
// based: no interpolation between samples. t must be non-decreasing and have one entry per column.
double time_to_converge(const Vec& t, const Mat& x, const Vec& attractor, double radius);

// max_t V(x_t+1) - V(x_t) with V(x) = |x - x*|^2 (squared position units), over consecutive samples.
// <= 0 means V never increased: the discrete-time evidence of the quadratic Lyapunov certificate. Needs
// at least 2 samples.
double max_distance_increase(const Mat& x, const Vec& attractor);

// ---- Shape -------------------------------------------------------------------------------------------

// A dip of a path along one coordinate: a local minimum of x(row, :) at least `prominence` below the highest
// value before it and the highest value after it; minima with less than `prominence` of rise between them
// are one dip (the lowest). [lo, hi): the progress interval between the maxima that
// separate it from its neighbouring dips (-inf / +inf for the first's start and the last's end), where
// another path's dip is looked for.
struct Dip {
  Eigen::Index index = 0;  // column of the minimum
  double depth = 0;        // x(row, index)
  double lo = 0, hi = 0;   // progress window
};
// `progress` (one entry per column, e.g. the projection on the start-to-attractor line) orders samples along
// the motion; prominence > 0, in the units of x. Dips in path order.
std::vector<Dip> find_dips(const Mat& x, int row, const Eigen::RowVectorXd& progress, double prominence);

// The lowest path(row, k) over the samples k >= k0 whose progress lies in [dip.lo, dip.hi), minus dip.depth
// (positive: the path's dip is shallower); NaN if no such sample exists.
double dip_error(const Mat& path, int row, const Eigen::RowVectorXd& progress, const Dip& dip,
                 Eigen::Index k0 = 0);

// How far a path moves back against a reference path's heading after it joined it at sample k0 (e.g. the
// motion after a task switch against the new task's demo). The reference's heading u: from its point
// nearest x.col(k0), j0, to its first point `lookahead` further along its arc length. Window: the
// reference's own time from j0 until it first falls behind its j0 point along u ((ref_j - ref_j0) . u < 0),
// or its end; the path's samples from k0 within that time. Returns the largest -(x_k - x_k0) . u over the
// window, 0 if the path never moves behind where it was; 0 if the reference ends within `lookahead`.
// x: d x T with times t (T); ref: d x R with times t_ref (R), increasing; lookahead > 0.
double excursion_against_heading(const Vec& t, const Mat& x, Eigen::Index k0, const Vec& t_ref,
                                 const Mat& ref, double lookahead);

}  // namespace andp::metrics
